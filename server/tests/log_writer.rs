//! The game and text logs our server writes: they decode with our `.rcg` decoder, have
//! the fixture logs' line kinds and header keys, follow rcssserver's file names, and a
//! gzip log decompresses to the same text as the plain one.

use std::io::Read;
use std::path::{Path, PathBuf};

use bridge::coach::{MoveObject, TrainerMove};
use bridge::params::PlayerParams;
use bridge::rcg::{self, Record};
use bridge::types::PlayMode;
use bridge::{PlayerCommand, ServerParams, TrainerCommand};
use rand_chacha::rand_core::SeedableRng;
use server::log::text::Sender;
use server::log::{Recorder, game};
use server::sim::{Params, SimRng, World};

fn fixture(rel: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/fixtures")
        .join(rel);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

struct TempDir(PathBuf);
impl TempDir {
    fn new(tag: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("lockerroom-log-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        TempDir(p)
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn world(sp: ServerParams) -> (World, SimRng) {
    let pp = PlayerParams {
        random_seed: 19,
        ..PlayerParams::default()
    };
    let mut rng = SimRng::seed_from_u64(7);
    let w = World::new(Params::new(sp, pp).unwrap(), &mut rng);
    (w, rng)
}

/// A short game: two players, a kick-off, some dashes, a trainer goal for Beta.
fn play(w: &mut World, rng: &mut SimRng, recs: &mut [&mut Recorder]) {
    for r in recs.iter_mut() {
        r.start(w);
    }
    let a = w.add_player("Alpha", 19.0, true).unwrap();
    let b = w.add_player("Beta", 19.0, false).unwrap();
    for r in recs.iter_mut() {
        r.received(
            w,
            Sender::Player {
                team: "Alpha",
                unum: 1,
            },
            b"(init Alpha (version 19) (goalie))\0",
        );
        r.received(
            w,
            Sender::Player {
                team: "Beta",
                unum: 1,
            },
            b"(init Beta (version 19))\0",
        );
    }
    for t in 0..40 {
        if t == 3 {
            w.apply_trainer_command(&TrainerCommand::Start);
            for r in recs.iter_mut() {
                r.received(w, Sender::Trainer, b"(start)\0");
            }
        }
        if t == 20 {
            w.apply_trainer_command(&TrainerCommand::Move(TrainerMove {
                object: MoveObject::Ball,
                x: -53.0,
                y: 0.0,
                dir: None,
                vel: None,
            }));
        }
        let dash = PlayerCommand::Dash {
            power: 60.0,
            dir: None,
        };
        w.apply_player_command(a, &dash, rng);
        w.apply_player_command(b, &dash, rng);
        let events = w.step(rng);
        for r in recs.iter_mut() {
            for e in &events {
                if let server::sim::Event::Referee { msg, .. } = e {
                    r.referee(w, msg);
                }
            }
            r.cycle(w);
        }
    }
}

fn header_keys(rec: &Record) -> Vec<String> {
    let mut out = Vec::new();
    rec.encode(&mut out);
    let text = String::from_utf8_lossy(&out).into_owned();
    text.split('(')
        .skip(2)
        .filter_map(|s| s.split(' ').next().map(str::to_string))
        .collect()
}

fn kinds(recs: &[Record]) -> std::collections::BTreeSet<&'static str> {
    recs.iter().map(Record::kind).collect()
}

fn only_file(dir: &Path, suffix: &str) -> PathBuf {
    let found: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(suffix))
        .collect();
    assert_eq!(
        found.len(),
        1,
        "{suffix} files in {}: {found:?}",
        dir.display()
    );
    found[0].clone()
}

#[test]
fn our_logs_decode_like_the_fixtures() {
    let plain = TempDir::new("plain");
    let gz = TempDir::new("gz");
    let dir = |d: &TempDir| format!("{}/", d.0.display());
    let sp = |d: &TempDir, comp: i32| ServerParams {
        coach_w_referee: true,
        game_log_dir: dir(d),
        text_log_dir: dir(d),
        game_log_compression: comp,
        text_log_compression: comp,
        ..ServerParams::default()
    };
    let (mut w, mut rng) = world(sp(&plain, 0));
    let mut r_plain = Recorder::open(&sp(&plain, 0), None);
    let mut r_gz = Recorder::open(&sp(&gz, 9), None);
    assert!(
        r_plain
            .game_log_path()
            .unwrap()
            .to_string_lossy()
            .ends_with(".rcg")
    );
    assert!(
        r_gz.game_log_path()
            .unwrap()
            .to_string_lossy()
            .ends_with(".rcg.gz")
    );
    play(&mut w, &mut rng, &mut [&mut r_plain, &mut r_gz]);
    assert_eq!(
        (w.score(bridge::Side::Left), w.score(bridge::Side::Right)),
        (0, 1)
    );
    let done_plain = r_plain.finish(&w);
    let done_gz = r_gz.finish(&w);

    // rcssserver's names: DATE + LEFT_N-vs-RIGHT_M, dated by log_date_format.
    let game_path = done_plain.game.unwrap();
    let name = game_path
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    assert!(name.ends_with("-Alpha_0-vs-Beta_1.rcg"), "{name}");
    assert_eq!(
        name.len(),
        "YYYYmmddHHMMSS-".len() + "Alpha_0-vs-Beta_1.rcg".len()
    );
    assert!(name[..14].bytes().all(|b| b.is_ascii_digit()), "{name}");
    assert_eq!(game_path, only_file(&plain.0, ".rcg"));
    let text_path = done_plain.text.unwrap();
    assert!(
        text_path
            .to_string_lossy()
            .ends_with("-Alpha_0-vs-Beta_1.rcl")
    );
    let gz_path = done_gz.game.unwrap();
    assert!(
        gz_path
            .to_string_lossy()
            .ends_with("-Alpha_0-vs-Beta_1.rcg.gz")
    );

    // Decodes with no error; the fixture's line kinds and header keys.
    let text = std::fs::read(&game_path).unwrap();
    let ours = rcg::decode(&text);
    assert!(ours.errors.is_empty(), "{:?}", ours.errors.first());
    assert_eq!(rcg::encode(&ours.records), text, "re-encodes byte for byte");
    let theirs = rcg::decode(&fixture("rcssserver/goalie.rcg"));
    assert_eq!(kinds(&ours.records), kinds(&theirs.records));
    for k in 1..=3 {
        assert_eq!(
            header_keys(&ours.records[k]),
            header_keys(&theirs.records[k]),
            "line {}",
            k + 1
        );
    }
    let n_types = |p: &rcg::Parsed| {
        p.records
            .iter()
            .filter(|r| r.kind() == "player_type")
            .count()
    };
    assert_eq!(n_types(&ours), n_types(&theirs));
    // No shows before kick-off; 22 slots each; the goal and the result at the end.
    let shows: Vec<&rcg::Show> = ours
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Show(s) => Some(&**s),
            _ => None,
        })
        .collect();
    assert!(shows.len() >= 30 && shows.iter().all(|s| s.time >= 1 && s.players.len() == 22));
    assert!(
        ours.records.contains(&Record::PlayMode {
            time: shows
                .iter()
                .find(|s| s.ball.x < -52.5)
                .map(|s| s.time)
                .unwrap(),
            mode: PlayMode::AfterGoalR
        })
    );
    let tail: Vec<&Record> = ours.records.iter().rev().take(2).collect();
    assert!(matches!(tail[0], Record::Team { team, .. } if team.score_r == 1));
    assert!(
        matches!(tail[1], Record::Msg { board: 1, text, .. } if text.starts_with("(result ") && text.ends_with(" Alpha_0-vs-Beta_1)"))
    );

    // The gzip log decompresses to the same text.
    let mut inflated = Vec::new();
    flate2_read(&std::fs::read(&gz_path).unwrap(), &mut inflated);
    assert_eq!(inflated, text);
    assert_eq!(
        rcg::decode_file_bytes(&std::fs::read(&gz_path).unwrap()).records,
        ours.records
    );

    // The text log: rcssserver's `TIME,STOPPAGE<TAB>` lines.
    let rcl = std::fs::read_to_string(&text_path).unwrap();
    let lines: Vec<&str> = rcl.lines().collect();
    assert_eq!(
        lines[0],
        "0,0\tRecv Alpha_1: (init Alpha (version 19) (goalie))"
    );
    assert_eq!(lines[1], "0,0\tRecv Beta_1: (init Beta (version 19))");
    assert!(lines.iter().any(|l| l.ends_with("\tRecv Coach: (start)")));
    assert!(lines.iter().any(|l| l.ends_with("\t(referee kick_off_l)")));
    assert!(lines.iter().any(|l| l.ends_with("\t(referee goal_r_1)")));
    let fixture_rcl = String::from_utf8(fixture("rcssserver/goalie.rcl")).unwrap();
    let shape = |l: &str| {
        let (head, rest) = l.split_once('\t').unwrap();
        let (t, s) = head.split_once(',').unwrap();
        t.parse::<u32>().is_ok()
            && s.parse::<u32>().is_ok()
            && (rest.starts_with("Recv ") || rest.starts_with("(referee "))
    };
    assert!(fixture_rcl.lines().all(shape) && lines.iter().all(|l| shape(l)));
}

fn flate2_read(gz: &[u8], out: &mut Vec<u8>) {
    flate2::read::GzDecoder::new(gz).read_to_end(out).unwrap();
}

#[test]
fn fixed_names_and_no_logging() {
    let d = TempDir::new("fixed");
    let sp = ServerParams {
        game_log_dir: format!("{}/sub/", d.0.display()),
        text_log_dir: format!("{}/sub/", d.0.display()),
        game_log_fixed: true,
        game_log_fixed_name: "game".into(),
        text_logging: false,
        ..ServerParams::default()
    };
    let (w, _) = world(sp.clone());
    let mut r = Recorder::open(&sp, None);
    r.start(&w);
    r.cycle(&w);
    let done = r.finish(&w);
    assert_eq!(done.game.unwrap(), d.0.join("sub/game.rcg"));
    assert_eq!(done.text, None);
    let p = rcg::decode(&std::fs::read(d.0.join("sub/game.rcg")).unwrap());
    assert!(p.errors.is_empty());
    // Before kick-off nothing but the header and the closing lines.
    assert_eq!(p.records.iter().filter(|r| r.kind() == "show").count(), 0);
    assert!(matches!(p.records.last(), Some(Record::Team { team, .. }) if team.left.is_none()));
    let Some(Record::Msg { text, .. }) = p.records.iter().rev().nth(1) else {
        panic!()
    };
    assert!(text.ends_with(" null-vs-null)"), "{text}");

    let off = ServerParams {
        game_logging: false,
        text_logging: false,
        game_log_dir: format!("{}/off/", d.0.display()),
        ..ServerParams::default()
    };
    let mut r = Recorder::open(&off, None);
    r.start(&w);
    assert_eq!(r.finish(&w), server::log::Finished::default());
    assert!(!d.0.join("off").exists());
}

#[test]
fn frames_reach_the_sink_every_cycle_and_monitor_lines_carry_pm_tm() {
    use std::sync::{Arc, Mutex};
    let got: Arc<Mutex<Vec<rcg::Frame>>> = Arc::default();
    let g = got.clone();
    let mut r = Recorder::sink_only(server::log::FrameSink::new(move |f: &rcg::Frame| {
        g.lock().unwrap().push(f.clone())
    }));
    let (mut w, mut rng) = world(ServerParams::default());
    play(&mut w, &mut rng, &mut [&mut r]);
    let frames = got.lock().unwrap();
    assert_eq!(frames.len(), 40, "one frame per step, before kick-off too");
    assert_eq!(frames[0].play_mode, PlayMode::BeforeKickOff);
    assert!(
        frames
            .iter()
            .any(|f| f.msgs.iter().any(|m| m == "(referee kick_off_l)"))
    );
    let last = frames.last().unwrap();
    assert_eq!(last.team.score_r, 1);
    assert_eq!(last.show.players.iter().filter(|p| p.enabled()).count(), 2);
    assert_eq!(
        last.show.play_mode,
        Some(rcg::play_mode_number(last.play_mode))
    );

    let mut v = server::log::monitor::MonitorView::default();
    let mut lines = Vec::new();
    v.cycle_lines(&w, &mut lines);
    assert_eq!(lines.len(), 3, "playmode, team, show on the first cycle");
    lines.clear();
    v.cycle_lines(&w, &mut lines);
    assert_eq!(lines.len(), 1, "then only the show");
    let show = rcg::decode_line(&lines[0]).unwrap().unwrap();
    let Record::Show(s) = show else { panic!() };
    assert!(s.team.is_some() && s.play_mode.is_some());
    let enc = |s: &rcg::Show| {
        let mut v = Vec::new();
        s.encode(&mut v);
        v
    };
    let mut log_show = game::show(&w);
    log_show.play_mode = s.play_mode;
    log_show.team = s.team.clone();
    assert_eq!(enc(&log_show), enc(&s));
    let init = server::log::monitor::MonitorView::init_lines(&w);
    assert!(init[0].starts_with(b"(server_param (audio_cut_dist 50)"));
    assert_eq!(init.len(), 2 + w.player_types().len());
}
