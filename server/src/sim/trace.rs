//! Replaying rcssserver traces against the core (`lockerroom trace-check`, the
//! physics replay test).
//!
//! A trace is a transcript of one rcssserver run (`<dir> <port> <cycle> <payload>`
//! lines; see `shared/fixtures/rcssserver-physics/README.txt`) with a player (6000)
//! and a trainer (6001), optional companion transcripts of further players
//! (`STEM.NAME.txt`, e.g. `collision.alpha2.txt`) and the server's game log
//! (`STEM.rcg.txt`). The replay builds a world with the run's own `server_param` and
//! `player_param` messages, adds the players in their join order, and walks the main
//! transcript: each player `sense_body` marks a simulation step (the step runs before
//! it); trainer and player commands are applied in the recorded order; companion
//! players' commands of the same cycle follow the main file's. Then every observation
//! is compared with the world:
//!
//! * `see_global` / `ok look`: ball and player positions and velocities to the 6
//!   significant digits printed (half a unit in the 6th digit; values printed below
//!   1e-9 are floating-point residue and compared to within 1e-9), body and neck angles
//!   to the whole degree printed (0.5), the `k`/`t`/`f` flags;
//! * `sense_body` (every player): stamina, effort, capacity to 6 significant digits,
//!   the command counters and the collision flags;
//! * the game log's show lines: body and neck angles to 0.0005 degree (plus the
//!   printed digits), stamina, effort, recovery and capacity, the state bits;
//! * the referee's announcements (`hear referee`) of each cycle, in order.
//!
//! Each compared object (one ball, one player in one message) is one sample; it is
//! outside tolerance if any of its values is.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use bridge::see::{GlobalObject, SeeGlobal};
use bridge::server_msg::{Heard, OkReply};
use bridge::transcript::{self, Direction, TranscriptLine};
use bridge::types::{RefereeMsg, Side};
use bridge::{PlayerCommand, ServerMessage, TrainerCommand};
use rand_chacha::rand_core::SeedableRng;

use super::geom::RAD2DEG;
use super::object::PlayerId;
use super::{Event, Params, SimRng, World};

/// Why a trace could not be replayed.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Format {
        path: PathBuf,
        source: transcript::TranscriptError,
    },
    #[error("{path}: {why}")]
    Content { path: PathBuf, why: String },
}

/// One value outside tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    pub file: String,
    pub line: usize,
    pub time: u32,
    pub what: String,
    pub ours: f64,
    pub theirs: f64,
    pub tolerance: f64,
}

impl Mismatch {
    fn badness(&self) -> f64 {
        let e = (self.ours - self.theirs).abs();
        if e.is_nan() {
            f64::INFINITY
        } else {
            e / self.tolerance.max(1e-300)
        }
    }
}

/// The result of replaying one trace (or several, summed).
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub name: String,
    pub samples: usize,
    pub outside: usize,
    pub max_pos_err: f64,
    pub max_vel_err: f64,
    /// (samples, outside) per kind of sample.
    pub kinds: BTreeMap<&'static str, (usize, usize)>,
    /// The worst values, worst first (at most [`Report::WORST`]).
    pub worst: Vec<Mismatch>,
    /// Values compared against 6-significant-digit prints, and how many of ours print
    /// to exactly the same digits.
    pub printed: usize,
    pub printed_identical: usize,
    pub notes: Vec<String>,
}

impl Report {
    pub const WORST: usize = 20;

    fn add_worst(&mut self, m: Mismatch) {
        self.worst.push(m);
        self.worst
            .sort_by(|a, b| b.badness().total_cmp(&a.badness()));
        self.worst.truncate(Self::WORST);
    }

    /// Add another report's numbers into this one.
    pub fn merge(&mut self, o: &Report) {
        self.samples += o.samples;
        self.outside += o.outside;
        self.max_pos_err = self.max_pos_err.max(o.max_pos_err);
        self.max_vel_err = self.max_vel_err.max(o.max_vel_err);
        self.printed += o.printed;
        self.printed_identical += o.printed_identical;
        for (k, (n, bad)) in &o.kinds {
            let e = self.kinds.entry(k).or_default();
            e.0 += n;
            e.1 += bad;
        }
        for m in &o.worst {
            self.add_worst(m.clone());
        }
        self.notes.extend(o.notes.iter().cloned());
    }

    /// The fraction of samples outside tolerance.
    pub fn outside_fraction(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            self.outside as f64 / self.samples as f64
        }
    }

    /// The final line of `lockerroom trace-check`.
    pub fn summary_line(&self) -> String {
        format!(
            "checked {} samples, {} outside tolerance, max position error {} m, max velocity error {} m/s",
            self.samples,
            self.outside,
            fmt_err(self.max_pos_err),
            fmt_err(self.max_vel_err)
        )
    }

    /// A per-file summary (one line per kind).
    pub fn describe(&self, out: &mut String) {
        let _ = writeln!(
            out,
            "{}: {} samples, {} outside tolerance, max position error {} m, max velocity error {} m/s",
            self.name,
            self.samples,
            self.outside,
            fmt_err(self.max_pos_err),
            fmt_err(self.max_vel_err)
        );
        for (k, (n, bad)) in &self.kinds {
            let _ = writeln!(out, "  {k:<12} {n:>6} samples, {bad:>4} outside");
        }
        let _ = writeln!(
            out,
            "  {} of {} values print to the same 6 significant digits as rcssserver's",
            self.printed_identical, self.printed
        );
        for n in &self.notes {
            let _ = writeln!(out, "  note: {n}");
        }
    }

    /// The worst samples, one per line.
    pub fn describe_worst(&self, out: &mut String) {
        for m in &self.worst {
            let _ = writeln!(
                out,
                "  {}:{} t={} {}: ours {} theirs {} (error {:.3e}, tolerance {:.3e})",
                m.file,
                m.line,
                m.time,
                m.what,
                m.ours,
                m.theirs,
                (m.ours - m.theirs).abs(),
                m.tolerance
            );
        }
    }
}

fn fmt_err(e: f64) -> String {
    if e == 0.0 {
        "0".to_string()
    } else {
        format!("{e:.3e}")
    }
}

/// Half a unit in the 6th significant digit of a printed value (C++ default stream
/// precision); values printed below 1e-9 get 1e-9.
pub fn six_digit_tolerance(printed: f64) -> f64 {
    let a = printed.abs();
    if a < 1e-9 {
        return 1e-9;
    }
    let e = a.log10().floor();
    (0.5 * 10f64.powf(e - 5.0)).max(1e-9) * (1.0 + 1e-9)
}

/// One sample being compared.
struct Sample<'a> {
    report: &'a mut Report,
    file: &'a str,
    line: usize,
    time: u32,
    bad: bool,
}

impl Sample<'_> {
    fn value(&mut self, what: &str, ours: f64, theirs: f64, tol: f64) -> f64 {
        let err = (ours - theirs).abs();
        if err.is_nan() || err > tol {
            self.bad = true;
            self.report.add_worst(Mismatch {
                file: self.file.to_string(),
                line: self.line,
                time: self.time,
                what: what.to_string(),
                ours,
                theirs,
                tolerance: tol,
            });
        }
        if err.is_nan() { f64::INFINITY } else { err }
    }
    fn six(&mut self, what: &str, ours: f64, theirs: f64) -> f64 {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        bridge::num::write_g6(&mut a, ours);
        bridge::num::write_g6(&mut b, theirs);
        self.report.printed += 1;
        if a == b {
            self.report.printed_identical += 1;
        }
        self.value(what, ours, theirs, six_digit_tolerance(theirs))
    }
    fn pos(&mut self, what: &str, ours: f64, theirs: f64) {
        let e = self.six(what, ours, theirs);
        self.report.max_pos_err = self.report.max_pos_err.max(e);
    }
    fn vel(&mut self, what: &str, ours: f64, theirs: f64) {
        let e = self.six(what, ours, theirs);
        self.report.max_vel_err = self.report.max_vel_err.max(e);
    }
    fn exact(&mut self, what: &str, ours: f64, theirs: f64) {
        self.value(what, ours, theirs, 0.0);
    }
    fn finish(self, kind: &'static str) {
        self.report.samples += 1;
        let e = self.report.kinds.entry(kind).or_default();
        e.0 += 1;
        if self.bad {
            self.report.outside += 1;
            e.1 += 1;
        }
    }
}

/// A show line of the game log: the players' entries (side, unum, fields).
#[derive(Debug, Clone)]
struct Show {
    time: u32,
    line: usize,
    players: Vec<(Side, u8, Vec<String>)>,
}

fn parse_show(line_no: usize, text: &str) -> Option<Show> {
    let rest = text.strip_prefix("(show ")?;
    let time: u32 = rest.split_whitespace().next()?.parse().ok()?;
    let mut players = Vec::new();
    let mut idx = 0;
    while let Some(off) = rest[idx..].find("((") {
        let start = idx + off;
        // the entry runs to the parenthesis that closes `((`
        let bytes = rest.as_bytes();
        let mut depth = 0i32;
        let mut end = start;
        for (i, &b) in bytes.iter().enumerate().skip(start) {
            if b == b'(' {
                depth += 1;
            } else if b == b')' {
                depth -= 1;
                if depth == 0 {
                    end = i;
                    break;
                }
            }
        }
        if end <= start {
            break;
        }
        let entry = &rest[start..end];
        let tokens: Vec<String> = entry
            .replace(['(', ')'], " ")
            .split_whitespace()
            .map(str::to_string)
            .collect();
        if tokens.len() > 2 && (tokens[0] == "l" || tokens[0] == "r") {
            let side = if tokens[0] == "l" {
                Side::Left
            } else {
                Side::Right
            };
            if let Ok(unum) = tokens[1].parse::<u8>() {
                players.push((side, unum, tokens[2..].to_vec()));
            }
        }
        idx = end + 1;
    }
    Some(Show {
        time,
        line: line_no,
        players,
    })
}

/// One client's transcript, split into blocks that each begin with its `sense_body`.
struct ClientFile {
    name: String,
    lines: Vec<TranscriptLine>,
    /// Indices into `lines` where blocks start (each a player sense_body).
    blocks: Vec<(BlockKey, usize, usize)>,
    team: String,
    version: f64,
    goalie: bool,
    unum: Option<u8>,
    /// The side of rcssserver's init reply.
    side: Option<Side>,
}

/// A block's key: the cycle label of its sense_body and its ordinal among the blocks of
/// that cycle (counted from the end for cycle 0, whose start the clients saw at
/// different times).
type BlockKey = (u32, i64);

fn is_player_sense_body(l: &TranscriptLine) -> bool {
    l.direction == Direction::FromServer && l.port == 6000 && l.payload.starts_with(b"(sense_body ")
}

fn is_player_hear(l: &TranscriptLine) -> bool {
    l.direction == Direction::FromServer && l.port == 6000 && l.payload.starts_with(b"(hear ")
}

fn load_client(path: &Path) -> Result<ClientFile, TraceError> {
    let text = std::fs::read(path).map_err(|source| TraceError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let lines = transcript::parse(&text).map_err(|source| TraceError::Format {
        path: path.to_path_buf(),
        source,
    })?;
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let mut team = None;
    let mut version = 3.0;
    let mut goalie = false;
    let mut unum = None;
    let mut side = None;
    for l in &lines {
        if l.port != 6000 {
            continue;
        }
        match l.direction {
            Direction::ToServer if team.is_none() => {
                if let Ok(d) = PlayerCommand::decode_all(&l.payload)
                    && let Some(PlayerCommand::Init {
                        team: t,
                        version: v,
                        goalie: g,
                    }) = d.message.first()
                {
                    team = Some(t.to_string());
                    version = v.unwrap_or(3.0);
                    goalie = *g;
                }
            }
            Direction::FromServer if unum.is_none() => {
                if let Ok(d) = ServerMessage::decode(&l.payload)
                    && let ServerMessage::InitPlayer {
                        unum: u, side: s, ..
                    } = d.message
                {
                    unum = Some(u);
                    side = Some(s);
                }
            }
            _ => {}
        }
        if team.is_some() && unum.is_some() {
            break;
        }
    }
    let team = team.ok_or_else(|| TraceError::Content {
        path: path.to_path_buf(),
        why: "no (init ...) of a player".into(),
    })?;
    // blocks
    // A block starts at a sense_body, or at the referee announcements of the step that
    // rcssserver sent just before it.
    let starts: Vec<usize> = (0..lines.len())
        .filter(|&i| is_player_sense_body(&lines[i]))
        .map(|mut i| {
            while i > 0 && is_player_hear(&lines[i - 1]) {
                i -= 1;
            }
            i
        })
        .collect();
    let mut blocks = Vec::new();
    let n0 = (0..lines.len())
        .filter(|&i| is_player_sense_body(&lines[i]) && lines[i].cycle == 0)
        .count() as i64;
    let mut ord: BTreeMap<u32, i64> = BTreeMap::new();
    for (k, &s) in starts.iter().enumerate() {
        let end = starts.get(k + 1).copied().unwrap_or(lines.len());
        let c = lines[s..end]
            .iter()
            .find(|l| is_player_sense_body(l))
            .map_or(lines[s].cycle, |l| l.cycle);
        let o = ord.entry(c).or_insert(0);
        let key = if c == 0 { (0, *o - n0) } else { (c, *o) };
        *o += 1;
        blocks.push((key, s, end));
    }
    Ok(ClientFile {
        name,
        lines,
        blocks,
        team,
        version,
        goalie,
        unum,
        side,
    })
}

fn first_params(file: &ClientFile, path: &Path) -> Result<Params, TraceError> {
    let mut server = None;
    let mut player = None;
    for l in &file.lines {
        if l.direction != Direction::FromServer {
            continue;
        }
        if l.payload.starts_with(b"(server_param ") && server.is_none() {
            if let Ok(d) = ServerMessage::decode(&l.payload)
                && let ServerMessage::ServerParam(p) = d.message
            {
                server = Some(*p);
            }
        } else if l.payload.starts_with(b"(player_param ")
            && player.is_none()
            && let Ok(d) = ServerMessage::decode(&l.payload)
            && let ServerMessage::PlayerParam(p) = d.message
        {
            player = Some(*p);
        }
        if server.is_some() && player.is_some() {
            break;
        }
    }
    let (Some(server), Some(player)) = (server, player) else {
        return Err(TraceError::Content {
            path: path.to_path_buf(),
            why: "no server_param / player_param message".into(),
        });
    };
    Params::new(server, player).map_err(|e| TraceError::Content {
        path: path.to_path_buf(),
        why: e.to_string(),
    })
}

/// The files that belong to a main trace: companions `STEM.*.txt` (not `.rcg.txt`) and
/// the game log `STEM.rcg.txt`.
fn companions(main: &Path) -> (Vec<PathBuf>, Option<PathBuf>) {
    let Some(dir) = main.parent() else {
        return (Vec::new(), None);
    };
    let Some(stem) = main
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_suffix(".txt"))
    else {
        return (Vec::new(), None);
    };
    let rcg = dir.join(format!("{stem}.rcg.txt"));
    let rcg = rcg.exists().then_some(rcg);
    let mut comp = Vec::new();
    if let Ok(rd) = std::fs::read_dir(if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    }) {
        for e in rd.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if let Some(mid) = n
                .strip_prefix(&format!("{stem}."))
                .and_then(|r| r.strip_suffix(".txt"))
                && mid != "rcg"
                && !mid.is_empty()
            {
                comp.push(dir.join(&n));
            }
        }
    }
    comp.sort();
    (comp, rcg)
}

/// If `path` is a companion (`STEM.X.txt` with a `STEM.txt` next to it), the main trace.
pub fn main_trace_of(path: &Path) -> PathBuf {
    if let (Some(dir), Some(name)) = (path.parent(), path.file_name().and_then(|n| n.to_str()))
        && let Some(base) = name.strip_suffix(".txt")
        && let Some((stem, _)) = base.split_once('.')
    {
        let main = dir.join(format!("{stem}.txt"));
        if main.exists() {
            return main;
        }
    }
    path.to_path_buf()
}

/// Replay the given files (companions and game logs are found next to their main trace;
/// giving one of them replays its main trace once). One report per main trace.
pub fn check_files(paths: &[PathBuf]) -> Result<Vec<Report>, TraceError> {
    let mut mains: Vec<PathBuf> = Vec::new();
    for p in paths {
        let m = main_trace_of(p);
        if !mains.contains(&m) {
            mains.push(m);
        }
    }
    let mut reports = Vec::with_capacity(mains.len());
    for m in &mains {
        match replay(m) {
            Ok(r) => reports.push(r),
            // Not a transcript at all (a README, say): skipped, with a note.
            Err(TraceError::Format { path, source }) if source.line == 1 => reports.push(Report {
                name: path.display().to_string(),
                notes: vec![format!("not a transcript ({source}); skipped")],
                ..Report::default()
            }),
            Err(e) => return Err(e),
        }
    }
    Ok(reports)
}

fn referee_text(msg: &RefereeMsg) -> String {
    let mut v = Vec::new();
    msg.write(&mut v);
    String::from_utf8_lossy(&v).into_owned()
}

/// Replay one main trace with its companions and game log.
pub fn replay(main_path: &Path) -> Result<Report, TraceError> {
    let main = load_client(main_path)?;
    let (comp_paths, rcg_path) = companions(main_path);
    let comps: Vec<ClientFile> = comp_paths
        .iter()
        .map(|p| load_client(p))
        .collect::<Result<_, _>>()?;
    let params = first_params(&main, main_path)?;
    let mut rng = SimRng::seed_from_u64(0);
    let mut world = World::new(params, &mut rng);
    let mut report = Report {
        name: main.name.clone(),
        ..Report::default()
    };

    // The heterogeneous types must be rcssserver's for the same seed.
    check_player_types(&main, &world, &mut report);

    // Players join so that each gets rcssserver's side and number: the left team first
    // (the first team name plays left), each team in unum order.
    let clients: Vec<&ClientFile> = std::iter::once(&main).chain(comps.iter()).collect();
    let mut order: Vec<usize> = (0..clients.len()).collect();
    order.sort_by_key(|&i| {
        let c = clients[i];
        (c.side == Some(Side::Right), c.unum.unwrap_or(u8::MAX), i)
    });
    let mut ids = vec![PlayerId(0); clients.len()];
    for &i in &order {
        let f = clients[i];
        let id = world
            .add_player(&f.team, f.version, f.goalie)
            .map_err(|e| TraceError::Content {
                path: main_path.to_path_buf(),
                why: format!("{}: cannot join: {e}", f.name),
            })?;
        let unum = world.players()[id.index()].unum;
        if f.unum.is_some_and(|u| u != unum) {
            report.notes.push(format!(
                "{}: joined as {unum}, rcssserver said {:?}",
                f.name, f.unum
            ));
        }
        if f.side
            .is_some_and(|s| s != world.players()[id.index()].side)
        {
            report.notes.push(format!(
                "{}: joined on the other side than rcssserver's",
                f.name
            ));
        }
        ids[i] = id;
    }
    world.drain_events();

    let shows: Vec<Show> = match &rcg_path {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|source| TraceError::Io {
                path: p.clone(),
                source,
            })?;
            text.lines()
                .enumerate()
                .filter_map(|(i, l)| parse_show(i + 1, l))
                .collect()
        }
        None => Vec::new(),
    };
    let rcg_name = rcg_path
        .as_ref()
        .and_then(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut next_show = 0usize;

    // companion blocks by key
    let comp_blocks: Vec<BTreeMap<BlockKey, (usize, usize)>> = comps
        .iter()
        .map(|c| c.blocks.iter().map(|&(k, s, e)| (k, (s, e))).collect())
        .collect();

    // Lines before the first block (connection, parameters) carry no commands that
    // matter, except for the trainer's, which are applied.
    let first = main.blocks.first().map_or(main.lines.len(), |b| b.1);
    let mut pending: Vec<(u32, String)> = Vec::new();
    for l in &main.lines[..first] {
        apply_line(
            &mut world,
            ids[0],
            l,
            &mut rng,
            &mut pending,
            &mut report,
            &main.name,
        );
    }
    pending.clear();
    world.drain_events();

    for &(key, start, end) in &main.blocks {
        // the step before this block's sense_body
        let events = world.step(&mut rng);
        let mut ours: Vec<(u32, String)> = referee_events(&events);
        // the game log's show line of this step
        if world.time() > 0 {
            while next_show < shows.len() && shows[next_show].time < world.time() {
                report.notes.push(format!(
                    "{}:{}: show {} has no step of ours",
                    rcg_name, shows[next_show].line, shows[next_show].time
                ));
                next_show += 1;
            }
            if next_show < shows.len() && shows[next_show].time == world.time() {
                compare_show(&world, &shows[next_show], &rcg_name, &mut report);
                next_show += 1;
            }
        }
        // companions' observations of this step
        for (ci, c) in comps.iter().enumerate() {
            if let Some(&(s, e)) = comp_blocks[ci].get(&key) {
                for l in &c.lines[s..e] {
                    if l.direction == Direction::FromServer && is_player_sense_body(l) {
                        compare_sense_body(&world, ids[ci + 1], l, &c.name, &mut report);
                    }
                }
            }
        }
        // the main file's lines
        let mut expected: Vec<(u32, String)> = Vec::new();
        for l in &main.lines[start..end] {
            if l.direction == Direction::FromServer {
                if l.port == 6000 {
                    if is_player_sense_body(l) {
                        compare_sense_body(&world, ids[0], l, &main.name, &mut report);
                    } else if l.payload.starts_with(b"(hear ")
                        && let Ok(d) = ServerMessage::decode(&l.payload)
                        && let ServerMessage::Hear {
                            time,
                            heard: Heard::Referee(msg),
                        } = d.message
                    {
                        expected.push((time, referee_text(&msg)));
                    }
                } else if l.port == 6001
                    && let Ok(d) = ServerMessage::decode(&l.payload)
                {
                    match d.message {
                        ServerMessage::SeeGlobal(g) | ServerMessage::Ok(OkReply::Look(g)) => {
                            compare_global(&world, &g, l.line, &main.name, &mut report)
                        }
                        _ => {}
                    }
                }
            } else {
                apply_line(
                    &mut world,
                    ids[0],
                    l,
                    &mut rng,
                    &mut ours,
                    &mut report,
                    &main.name,
                );
            }
        }
        // companions' commands of this cycle
        for (ci, c) in comps.iter().enumerate() {
            if let Some(&(s, e)) = comp_blocks[ci].get(&key) {
                for l in &c.lines[s..e] {
                    if l.direction == Direction::ToServer {
                        apply_line(
                            &mut world,
                            ids[ci + 1],
                            l,
                            &mut rng,
                            &mut ours,
                            &mut report,
                            &c.name,
                        );
                    }
                }
            }
        }
        ours.extend(referee_events(&world.drain_events()));
        if !expected.is_empty() || !ours.is_empty() {
            let line = main.lines[start].line;
            let mut s = Sample {
                report: &mut report,
                file: &main.name,
                line,
                time: world.time(),
                bad: false,
            };
            if expected != ours {
                s.bad = true;
                let exp: Vec<String> = expected.iter().map(|(t, m)| format!("{t}:{m}")).collect();
                let got: Vec<String> = ours.iter().map(|(t, m)| format!("{t}:{m}")).collect();
                s.report.notes.push(format!(
                    "{}:{}: referee said [{}], rcssserver [{}]",
                    main.name,
                    line,
                    got.join(" "),
                    exp.join(" ")
                ));
            }
            s.finish("referee");
        }
    }
    Ok(report)
}

fn referee_events(events: &[Event]) -> Vec<(u32, String)> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Referee { time, msg } => Some((*time, referee_text(msg))),
            _ => None,
        })
        .collect()
}

/// Apply a client's command line (trainer on 6001, the player `id` on 6000).
fn apply_line(
    world: &mut World,
    id: PlayerId,
    l: &TranscriptLine,
    rng: &mut SimRng,
    ours: &mut Vec<(u32, String)>,
    report: &mut Report,
    file: &str,
) {
    if l.direction != Direction::ToServer {
        return;
    }
    match l.port {
        6001 => match TrainerCommand::decode_all(&l.payload) {
            Ok(d) => {
                for c in &d.message {
                    world.apply_trainer_command(c);
                }
            }
            Err(_) => report
                .notes
                .push(format!("{file}:{}: trainer command not understood", l.line)),
        },
        6000 => match PlayerCommand::decode_all(&l.payload) {
            Ok(d) => {
                for c in &d.message {
                    world.apply_player_command(id, c, rng);
                }
            }
            Err(_) => {
                // rcssserver answers (error illegal_command_form) and does nothing.
            }
        },
        _ => {}
    }
    ours.extend(referee_events(&world.drain_events()));
}

fn check_player_types(main: &ClientFile, world: &World, report: &mut Report) {
    let mut n = 0;
    let mut bad = 0;
    for l in &main.lines {
        if l.direction != Direction::FromServer || !l.payload.starts_with(b"(player_type ") {
            continue;
        }
        let Ok(d) = ServerMessage::decode(&l.payload) else {
            continue;
        };
        let ServerMessage::PlayerType(t) = d.message else {
            continue;
        };
        n += 1;
        let Some(ours) = usize::try_from(t.id)
            .ok()
            .and_then(|i| world.player_types().get(i))
        else {
            bad += 1;
            continue;
        };
        // the message prints 6 significant digits
        let mut a = Vec::new();
        let mut b = Vec::new();
        ours.traits.write_fields(&mut a, 19);
        t.traits.write_fields(&mut b, 19);
        if a != b {
            bad += 1;
            report.notes.push(format!(
                "{}:{}: player_type {} differs: ours {}",
                main.name,
                l.line,
                t.id,
                String::from_utf8_lossy(&a)
            ));
        }
        if n >= world.player_types().len() {
            break;
        }
    }
    if n > 0 {
        let e = report.kinds.entry("player_type").or_default();
        e.0 += n;
        e.1 += bad;
        report.samples += n;
        report.outside += bad;
    }
}

fn compare_global(world: &World, g: &SeeGlobal, line: usize, file: &str, report: &mut Report) {
    {
        let mut s = Sample {
            report,
            file,
            line,
            time: g.time,
            bad: false,
        };
        s.exact("time", f64::from(world.time()), f64::from(g.time));
        s.finish("time");
    }
    for o in &g.objects {
        match o {
            GlobalObject::Goal { .. } => {}
            GlobalObject::Ball { pos, vel } => {
                let b = world.ball();
                let mut s = Sample {
                    report,
                    file,
                    line,
                    time: g.time,
                    bad: false,
                };
                s.pos("ball x", b.pos().x, pos.0);
                s.pos("ball y", b.pos().y, pos.1);
                s.vel("ball vx", b.vel().x, vel.0);
                s.vel("ball vy", b.vel().y, vel.1);
                s.finish("ball");
            }
            GlobalObject::Player(gp) => {
                let side = if world.team_name(Side::Left) == Some(gp.team.as_str()) {
                    Side::Left
                } else {
                    Side::Right
                };
                let Some(id) = world.find_player(side, gp.unum) else {
                    continue;
                };
                let p = &world.players()[id.index()];
                let mut s = Sample {
                    report,
                    file,
                    line,
                    time: g.time,
                    bad: false,
                };
                let tag = format!("{} {}", gp.team, gp.unum);
                s.pos(&format!("{tag} x"), p.pos().x, gp.pos.0);
                s.pos(&format!("{tag} y"), p.pos().y, gp.pos.1);
                s.vel(&format!("{tag} vx"), p.vel().x, gp.vel.0);
                s.vel(&format!("{tag} vy"), p.vel().y, gp.vel.1);
                s.value(
                    &format!("{tag} body"),
                    p.body * RAD2DEG,
                    gp.body,
                    0.5 + 1e-6,
                );
                s.value(
                    &format!("{tag} neck"),
                    p.neck * RAD2DEG,
                    gp.neck,
                    0.5 + 1e-6,
                );
                let f = p.flags();
                s.exact(
                    &format!("{tag} kick flag"),
                    f64::from(u8::from(f.kick)),
                    f64::from(u8::from(gp.flags.kick)),
                );
                s.exact(
                    &format!("{tag} tackle flag"),
                    f64::from(u8::from(f.tackle)),
                    f64::from(u8::from(gp.flags.tackle)),
                );
                s.exact(
                    &format!("{tag} foul flag"),
                    f64::from(u8::from(f.foul)),
                    f64::from(u8::from(gp.flags.foul)),
                );
                s.finish("player");
            }
        }
    }
}

fn compare_sense_body(
    world: &World,
    id: PlayerId,
    l: &TranscriptLine,
    file: &str,
    report: &mut Report,
) {
    let Ok(d) = ServerMessage::decode(&l.payload) else {
        return;
    };
    let ServerMessage::SenseBody(sb) = d.message else {
        return;
    };
    let p = &world.players()[id.index()];
    let mut s = Sample {
        report,
        file,
        line: l.line,
        time: sb.time,
        bad: false,
    };
    s.six("stamina", p.stamina, sb.stamina);
    s.six("effort", p.effort, sb.effort);
    s.six("capacity", p.capacity, sb.capacity);
    let c = &p.counters;
    for (what, ours, theirs) in [
        ("kick count", c.kick, sb.kick),
        ("dash count", c.dash, sb.dash),
        ("turn count", c.turn, sb.turn),
        ("turn_neck count", c.turn_neck, sb.turn_neck),
        ("catch count", c.catch, sb.catch),
        ("move count", c.r#move, sb.r#move),
        ("tackle count", c.tackle, sb.tackle.count),
    ] {
        s.exact(what, f64::from(ours), f64::from(theirs));
    }
    let col = p.sensed_collision;
    s.exact(
        "ball collision",
        f64::from(u8::from(col.ball)),
        f64::from(u8::from(sb.collision.ball)),
    );
    s.exact(
        "player collision",
        f64::from(u8::from(col.player)),
        f64::from(u8::from(sb.collision.player)),
    );
    s.exact(
        "post collision",
        f64::from(u8::from(col.post)),
        f64::from(u8::from(sb.collision.post)),
    );
    s.finish("sense_body");
}

fn compare_show(world: &World, show: &Show, file: &str, report: &mut Report) {
    for (side, unum, f) in &show.players {
        let Some(id) = world.find_player(*side, *unum) else {
            continue;
        };
        let p = &world.players()[id.index()];
        let num = |i: usize| {
            f.get(i)
                .and_then(|t| t.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let mut s = Sample {
            report,
            file,
            line: show.line,
            time: show.time,
            bad: false,
        };
        let state = f
            .get(1)
            .and_then(|t| t.strip_prefix("0x"))
            .and_then(|h| u32::from_str_radix(h, 16).ok());
        s.exact(
            "state",
            f64::from(p.state),
            state.map_or(f64::NAN, f64::from),
        );
        // type state x y vx vy body neck
        let body = num(6);
        let neck = num(7);
        s.value(
            "body",
            p.body * RAD2DEG,
            body,
            0.0005 + six_digit_tolerance(body),
        );
        s.value(
            "neck",
            p.neck * RAD2DEG,
            neck,
            0.0005 + six_digit_tolerance(neck),
        );
        if let Some(si) = f.iter().position(|t| t == "s") {
            s.six("stamina", p.stamina, num(si + 1));
            s.six("effort", p.effort, num(si + 2));
            s.six("recovery", p.recovery, num(si + 3));
            s.six("capacity", p.capacity, num(si + 4));
        }
        s.finish("show");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_digit_tolerances() {
        assert!((six_digit_tolerance(13.3333) - 5e-5).abs() < 1e-12);
        assert!((six_digit_tolerance(0.336) - 5e-7).abs() < 1e-15);
        assert!((six_digit_tolerance(-44.4) - 5e-5).abs() < 1e-12);
        assert_eq!(six_digit_tolerance(0.0), 1e-9);
    }

    #[test]
    fn show_lines_parse() {
        let s = parse_show(
            3,
            "(show 389 ((b) 50 30 0 0) ((l 1) 0 0x1 0.45 0 0.18 0 28.648 0 (v h 120) (fp 0 0) (s 7970 1 1 130555) (c 0 331 0 0 0 0 0 0 0 0 0 0)))",
        )
        .unwrap();
        assert_eq!(s.time, 389);
        assert_eq!(s.players.len(), 1);
        let (side, unum, f) = &s.players[0];
        assert_eq!((*side, *unum), (Side::Left, 1));
        assert_eq!(f[6], "28.648");
        let si = f.iter().position(|t| t == "s").unwrap();
        assert_eq!(f[si + 1], "7970");
    }
}
