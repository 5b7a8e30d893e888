//! Plays a plan of games, `jobs` at a time, and writes one CSV row per game.
//!
//! Each game is a `lockerroom match` child (its own embedded server, routers and 22
//! player processes, dying with this process: `PR_SET_PDEATHSIG`). Its row is appended
//! to `games.csv` as soon as it ends, so a run stopped at any point keeps every finished
//! game, and `--resume DIR` plays only the missing ones. When the plan is complete the
//! CSV is rewritten in plan order, so a resumed run and an uninterrupted one give the
//! same file (the games are reproducible from their seeds). Wall times go to
//! `timings.csv`, not into the results.

use std::collections::{BTreeMap, VecDeque};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};

use super::measure::{self, BUS_KINDS, GameMeasures, TeamMeasures};

/// One team's set-up for one game.
#[derive(Debug, Clone, PartialEq)]
pub struct Team {
    /// The team name on the server.
    pub name: String,
    /// What it is, for the CSV and the report: `flexible`, `rigid`, `formation:4-4-2`
    /// (with `/` and its shaping, when shaped).
    pub setup: String,
    /// Its `lockerroom match` flags, `{side}` standing for `left` or `right`.
    flags: Vec<String>,
}

impl Team {
    pub fn flexible(name: &str) -> Team {
        Team {
            name: name.into(),
            setup: "flexible".into(),
            flags: Vec::new(),
        }
    }

    pub fn rigid(name: &str) -> Team {
        Team {
            name: name.into(),
            setup: "rigid".into(),
            flags: vec!["--{side}".into(), "rigid".into()],
        }
    }

    /// A team that is not a `lockerroom match` side: our `lockerroom team`, or the
    /// opponent of `experiment versus`.
    pub fn named(name: &str, setup: &str) -> Team {
        Team {
            name: name.into(),
            setup: setup.into(),
            flags: Vec::new(),
        }
    }

    pub fn formation(formation: &str, agreement: &Path) -> Team {
        Team {
            name: format!("F{}", formation.replace('-', "")),
            setup: format!("formation:{formation}"),
            flags: vec!["--{side}".into(), agreement.display().to_string()],
        }
    }

    /// The team with its own in-play shaping (`matchup::parse_side_shaping`'s form).
    pub fn shaped(mut self, spec: &str) -> Team {
        self.setup = format!("{}/{}", self.setup, spec.replace(',', ";"));
        self.flags
            .extend(["--{side}-shaping".to_string(), spec.to_string()]);
        self
    }

    fn flags_for(&self, side: &str) -> Vec<String> {
        let mut v: Vec<String> = self
            .flags
            .iter()
            .map(|f| f.replace("{side}", side))
            .collect();
        v.extend([format!("--{side}-name"), self.name.clone()]);
        v
    }
}

/// One game of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct GameSpec {
    /// Its place in the plan (the CSV's `id`).
    pub id: usize,
    pub kind: String,
    /// The point of the experiment it belongs to (`q=0.5`, `4-4-2 vs 4-3-3`).
    pub point: String,
    /// Its number at that point, from 1.
    pub game: u32,
    pub seed: u64,
    pub left: Team,
    pub right: Team,
    /// The `lockerroom match` flags shared by the run.
    pub shared: Vec<String>,
    /// Set for `experiment versus`: the game is played against another team's
    /// `start.sh`, not by a `lockerroom match` child.
    pub versus: Option<super::versus::VersusGame>,
}

impl GameSpec {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        id: usize,
        kind: &str,
        point: String,
        game: u32,
        seed: u64,
        left: Team,
        right: Team,
        shared: Vec<String>,
    ) -> GameSpec {
        GameSpec {
            id,
            kind: kind.into(),
            point,
            game,
            seed,
            left,
            right,
            shared,
            versus: None,
        }
    }

    pub fn against(mut self, g: super::versus::VersusGame) -> GameSpec {
        self.versus = Some(g);
        self
    }

    /// The command that plays this game again (the CSV's `command` column).
    pub fn replay_command(&self) -> String {
        match &self.versus {
            None => format!("lockerroom match {}", self.match_args().join(" ")),
            Some(g) => format!(
                "lockerroom experiment versus --opponent {} --server {} --games 1 --seed {} --half-time {}",
                g.opponent.display(),
                g.server.spec(),
                self.seed,
                g.half_time
            ),
        }
    }

    /// The `lockerroom match` arguments that play (and replay) this game.
    pub fn match_args(&self) -> Vec<String> {
        let mut v = self.shared.clone();
        v.extend(self.left.flags_for("left"));
        v.extend(self.right.flags_for("right"));
        v.extend(["--seed".into(), self.seed.to_string()]);
        v
    }
}

/// The CSV's columns: the game, then each team's measures (`l_`, `r_`).
pub fn header() -> String {
    let mut cols: Vec<String> = [
        "id",
        "kind",
        "point",
        "game",
        "seed",
        "left",
        "right",
        "left_setup",
        "right_setup",
        "cycles",
        "play_on_cycles",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for s in ["l", "r"] {
        for c in TEAM_COLUMNS {
            cols.push(format!("{s}_{c}"));
        }
        for k in BUS_KINDS {
            for what in ["sent", "delivered", "dropped"] {
                cols.push(format!("{s}_bus_{}_{what}", k.as_str()));
            }
        }
    }
    cols.push("command".into());
    cols.join(",")
}

const TEAM_COLUMNS: [&str; 12] = [
    "goals",
    "ball_own_half",
    "possession",
    "shots",
    "passes",
    "passes_completed",
    "belief_consistency",
    "role_coverage",
    "switches",
    "switch_cycles_mean",
    "switches_unconverged",
    "lockstep_timeouts",
];

fn team_cells(t: &TeamMeasures) -> Vec<String> {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.2}"));
    let done: Vec<u32> = t.switches.iter().flatten().copied().collect();
    let mean = (!done.is_empty()).then(|| f64::from(done.iter().sum::<u32>()) / done.len() as f64);
    let mut v = vec![
        t.goals.to_string(),
        format!("{:.2}", t.ball_own_half),
        format!("{:.2}", t.possession),
        t.shots.to_string(),
        t.passes.to_string(),
        t.passes_completed.to_string(),
        opt(t.belief_consistency),
        opt(t.role_coverage),
        t.switches.len().to_string(),
        opt(mean),
        (t.switches.len() - done.len()).to_string(),
        t.lockstep_timeouts.to_string(),
    ];
    for (s, d, x) in t.bus {
        v.extend([s.to_string(), d.to_string(), x.to_string()]);
    }
    v
}

/// One game's row.
pub fn row(spec: &GameSpec, cycles: u32, m: &GameMeasures) -> String {
    let mut cells = vec![
        spec.id.to_string(),
        spec.kind.clone(),
        spec.point.clone(),
        spec.game.to_string(),
        spec.seed.to_string(),
        spec.left.name.clone(),
        spec.right.name.clone(),
        spec.left.setup.clone(),
        spec.right.setup.clone(),
        cycles.to_string(),
        m.play_on_cycles.to_string(),
    ];
    cells.extend(team_cells(&m.left));
    cells.extend(team_cells(&m.right));
    // The replay command, without the run's folders.
    cells.push(spec.replay_command());
    cells
        .into_iter()
        .map(|c| c.replace(',', ";"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The run's saved arguments (for `--resume`).
pub fn save_argv(dir: &Path, argv: &[String]) -> Result<()> {
    let p = dir.join("run.json");
    let text = serde_json::to_string_pretty(&serde_json::json!({ "argv": argv }))?;
    std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))
}

pub fn read_argv(dir: &Path) -> Result<Vec<String>> {
    let p = dir.join("run.json");
    let text = std::fs::read_to_string(&p)
        .with_context(|| format!("--resume {}: reading {}", dir.display(), p.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", p.display()))?;
    let argv = v
        .get("argv")
        .and_then(|a| a.as_array())
        .ok_or_else(|| anyhow!("{}: no \"argv\" list", p.display()))?;
    let mut out: Vec<String> = Vec::new();
    for (i, a) in argv.iter().enumerate() {
        let s = a
            .as_str()
            .ok_or_else(|| anyhow!("{}: argv[{i}] is not a string", p.display()))?;
        out.push(s.to_owned());
    }
    // A resumed run must not resume itself again from its own saved flag.
    let mut clean = Vec::new();
    let mut it = out.into_iter();
    while let Some(a) = it.next() {
        if a == "--resume" {
            it.next();
        } else if !a.starts_with("--resume=") {
            clean.push(a);
        }
    }
    Ok(clean)
}

/// The rows already in `games.csv`, by id. A row that is not complete (a run killed
/// while writing it) is dropped, and its game played again.
fn read_done(path: &Path) -> Result<BTreeMap<usize, String>> {
    let mut done = BTreeMap::new();
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(done);
    };
    let mut lines = text.lines();
    let head = header();
    match lines.next() {
        None => return Ok(done),
        Some(h) if h == head => {}
        Some(_) => bail!(
            "{}: its header is not this version's; start a new run (or move it away)",
            path.display()
        ),
    }
    let ncols = head.split(',').count();
    for (k, line) in lines.enumerate() {
        if line.split(',').count() != ncols || !text.contains(&format!("{line}\n")) {
            tracing::warn!(
                line = k + 2,
                "an incomplete row in {}, played again",
                path.display()
            );
            continue;
        }
        if let Some(id) = line.split(',').next().and_then(|s| s.parse::<usize>().ok()) {
            done.insert(id, line.to_owned());
        }
    }
    Ok(done)
}

/// Plays the games of `plan` that `dir/games.csv` lacks.
pub fn play(dir: &Path, plan: &[GameSpec], jobs: usize, quiet: bool) -> Result<()> {
    let csv = dir.join("games.csv");
    let done = read_done(&csv)?;
    // Keep what is there, whole rows only (or start with the header alone).
    write_csv(&csv, done.values())?;
    let todo: VecDeque<GameSpec> = plan
        .iter()
        .filter(|g| !done.contains_key(&g.id))
        .cloned()
        .collect();
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(plan.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "[{elapsed_precise}] {bar:30} {pos}/{len} games, ETA {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position((plan.len() - todo.len()) as u64);
    // The ETA from this run's games only.
    bar.reset_eta();
    let exe = std::env::current_exe().context("finding the lockerroom executable")?;
    let queue = Arc::new(Mutex::new(todo));
    let (tx, rx) = mpsc::channel::<(GameSpec, Result<(String, f64)>)>();
    let mut workers = Vec::new();
    for _ in 0..jobs {
        let (queue, tx, exe, dir) = (queue.clone(), tx.clone(), exe.clone(), dir.to_path_buf());
        workers.push(std::thread::spawn(move || {
            loop {
                let next = queue.lock().ok().and_then(|mut q| q.pop_front());
                let Some(spec) = next else { return };
                let started = Instant::now();
                let r =
                    play_one(&exe, &dir, &spec).map(|line| (line, started.elapsed().as_secs_f64()));
                if tx.send((spec, r)).is_err() {
                    return;
                }
            }
        }));
    }
    drop(tx);
    let mut out = std::fs::OpenOptions::new()
        .append(true)
        .open(&csv)
        .with_context(|| format!("opening {}", csv.display()))?;
    let timings = dir.join("timings.csv");
    let new_timings = !timings.exists();
    let mut tfile = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&timings)
        .with_context(|| format!("opening {}", timings.display()))?;
    if new_timings {
        writeln!(tfile, "id,point,game,jobs,wall_s")?;
    }
    let mut failures = Vec::new();
    for (spec, r) in rx {
        match r {
            Ok((line, wall)) => {
                // One write per row, so a row is whole or absent.
                out.write_all(format!("{line}\n").as_bytes())?;
                out.flush()?;
                writeln!(
                    tfile,
                    "{},{},{},{jobs},{wall:.2}",
                    spec.id, spec.point, spec.game
                )?;
                bar.set_message(format!("{} game {}: {:.0} s", spec.point, spec.game, wall));
            }
            Err(e) => {
                bar.println(format!(
                    "{} game {} (seed {}): {e:#}",
                    spec.point, spec.game, spec.seed
                ));
                failures.push(format!(
                    "{} game {} (seed {}): {e:#}",
                    spec.point, spec.game, spec.seed
                ));
            }
        }
        bar.inc(1);
    }
    for w in workers {
        let _ = w.join();
    }
    bar.finish_and_clear();
    if !failures.is_empty() {
        bail!(
            "{} game(s) failed (the others are in {}; --resume {} plays them again):\n{}",
            failures.len(),
            csv.display(),
            dir.display(),
            failures.join("\n")
        );
    }
    // Complete: the rows in plan order.
    let done = read_done(&csv)?;
    write_csv(&csv, plan.iter().filter_map(|g| done.get(&g.id)))
}

/// Writes the header and `rows`, each a whole line.
fn write_csv<'a>(path: &Path, rows: impl Iterator<Item = &'a String>) -> Result<()> {
    let mut text = header() + "\n";
    for line in rows {
        text.push_str(line);
        text.push('\n');
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

/// One game: the match child, then its measures, as a CSV row.
fn play_one(exe: &Path, dir: &Path, spec: &GameSpec) -> Result<String> {
    let gdir = dir.join("games").join(format!("{:04}", spec.id));
    // A half-played game from a stopped run is played again from scratch.
    let _ = std::fs::remove_dir_all(&gdir);
    let players = gdir.join("players");
    std::fs::create_dir_all(&players).with_context(|| format!("creating {}", players.display()))?;
    if let Some(g) = &spec.versus {
        super::versus::play(exe, &gdir, g)?;
        let (frames, logs) = read_game(&gdir, &players)?;
        let cycles = frames.last().map_or(0, |f| f.show.time);
        let m = measure::measure(&frames, &logs);
        let ours = if g.ours_left {
            bridge::Side::Left
        } else {
            bridge::Side::Right
        };
        let why = super::versus::why(&frames, ours);
        super::versus::append_why(dir, spec.id, g.server.name(), ours, &why)?;
        remove_text_log(&gdir);
        return Ok(row(spec, cycles, &m));
    }
    let mut cmd = Command::new(exe);
    cmd.arg("match")
        .args(spec.match_args())
        .arg("--quiet")
        .arg("--logs")
        .arg(&gdir)
        .arg("--match-logs")
        .arg(&players)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    super::super::supervise::die_with_parent(&mut cmd);
    let child = cmd.spawn().context("starting lockerroom match")?;
    let output = child
        .wait_with_output()
        .context("waiting for lockerroom match")?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(5).collect();
        bail!(
            "lockerroom match failed ({}): {}",
            output.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        );
    }
    let cycles = stdout
        .lines()
        .find_map(|l| l.strip_prefix("RESULT "))
        .and_then(|l| l.split_whitespace().find_map(|w| w.strip_prefix("cycles=")))
        .and_then(|c| c.parse::<u32>().ok())
        .ok_or_else(|| anyhow!("lockerroom match printed no RESULT line"))?;
    let (frames, logs) = read_game(&gdir, &players)?;
    let m = measure::measure(&frames, &logs);
    remove_text_log(&gdir);
    Ok(row(spec, cycles, &m))
}

/// A played game's frames (from its `.rcg`) and its players' match logs.
fn read_game(
    gdir: &Path,
    players: &Path,
) -> Result<(Vec<bridge::rcg::Frame>, Vec<agents::match_log::PlayerLog>)> {
    let rcg =
        find_with_ext(gdir, "rcg")?.ok_or_else(|| anyhow!("no .rcg in {}", gdir.display()))?;
    let bytes = std::fs::read(&rcg).with_context(|| format!("reading {}", rcg.display()))?;
    let parsed = bridge::rcg::decode_file_bytes(&bytes);
    if let Some(e) = parsed.errors.first() {
        tracing::warn!(file = %rcg.display(), "game log: {e}");
    }
    let frames = bridge::rcg::frames(&parsed.records);
    let mut logs = Vec::new();
    for e in std::fs::read_dir(players).with_context(|| format!("reading {}", players.display()))? {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "json") {
            logs.push(agents::match_log::PlayerLog::read(&p).map_err(|e| anyhow!("{e}"))?);
        }
    }
    Ok((frames, logs))
}

/// The text log is large and not needed to replay: the game log and the seed are.
fn remove_text_log(gdir: &Path) {
    if let Ok(Some(rcl)) = find_with_ext(gdir, "rcl") {
        let _ = std::fs::remove_file(rcl);
    }
}

fn find_with_ext(dir: &Path, ext: &str) -> Result<Option<PathBuf>> {
    for e in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == ext) {
            return Ok(Some(p));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_has_every_column_and_the_replay_command() {
        let spec = GameSpec::new(
            3,
            "comms-loss",
            "q=0.5".into(),
            2,
            9,
            Team::flexible("Lossy").shaped("lossy,q=0.5,rate=2/3"),
            Team::rigid("Fixed"),
            vec!["--half-time".into(), "100".into()],
        );
        let r = row(&spec, 200, &GameMeasures::default());
        assert_eq!(r.split(',').count(), header().split(',').count());
        assert!(r.contains("flexible/lossy;q=0.5;rate=2/3"), "{r}");
        let args = spec.match_args();
        let s = args.join(" ");
        assert!(s.contains("--left-shaping lossy,q=0.5,rate=2/3"), "{s}");
        assert!(s.contains("--right rigid --right-name Fixed"), "{s}");
        assert!(s.ends_with("--seed 9"), "{s}");
    }

    #[test]
    fn resume_reads_whole_rows_and_drops_a_torn_one() {
        let dir = std::env::temp_dir().join(format!("harness-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("games.csv");
        let spec = GameSpec::new(
            0,
            "k",
            "p".into(),
            1,
            1,
            Team::flexible("A"),
            Team::rigid("B"),
            vec![],
        );
        let good = row(&spec, 10, &GameMeasures::default());
        let torn = &good[..good.len() / 2];
        std::fs::write(&p, format!("{}\n{good}\n{torn}", header())).unwrap();
        let done = read_done(&p).unwrap();
        assert_eq!(done.len(), 1);
        assert_eq!(done.get(&0), Some(&good));
        std::fs::write(&p, "id,other\n").unwrap();
        assert!(read_done(&p).is_err(), "another version's CSV is refused");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn saved_arguments_drop_resume() {
        let dir = std::env::temp_dir().join(format!("harness-argv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let argv: Vec<String> = ["comms-loss", "--q", "0,1", "--resume", "x", "--games", "2"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        save_argv(&dir, &argv).unwrap();
        assert_eq!(
            read_argv(&dir).unwrap(),
            vec!["comms-loss", "--q", "0,1", "--games", "2"]
        );
        std::fs::write(dir.join("run.json"), "{\"argv\": [1]}").unwrap();
        let e = read_argv(&dir).unwrap_err().to_string();
        assert!(e.contains("argv[0] is not a string"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
