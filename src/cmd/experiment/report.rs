//! An experiment's table and plots, from its `games.csv` alone.
//!
//! `write(DIR)` reads the CSV, writes `DIR/report.md` and the kind's PNGs next to it,
//! and returns the markdown. Means come with 95% intervals (Student's t on the games at
//! a point; none from a single game).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use plotters::prelude::*;

/// The CSV, as text cells by column name.
pub struct Table {
    cols: BTreeMap<String, usize>,
    rows: Vec<Vec<String>>,
}

impl Table {
    pub fn parse(text: &str, origin: &str) -> Result<Table> {
        let mut lines = text.lines();
        let head = lines
            .next()
            .ok_or_else(|| anyhow!("{origin}: empty (no header)"))?;
        let cols: BTreeMap<String, usize> = head
            .split(',')
            .enumerate()
            .map(|(i, c)| (c.to_string(), i))
            .collect();
        for need in [
            "kind",
            "point",
            "left_setup",
            "right_setup",
            "l_goals",
            "r_goals",
        ] {
            if !cols.contains_key(need) {
                bail!("{origin}:1: no {need:?} column");
            }
        }
        let mut rows = Vec::new();
        for (k, line) in lines.enumerate() {
            let cells: Vec<String> = line.split(',').map(str::to_string).collect();
            if cells.len() != cols.len() {
                bail!(
                    "{origin}:{}: {} cells, the header has {}",
                    k + 2,
                    cells.len(),
                    cols.len()
                );
            }
            rows.push(cells);
        }
        Ok(Table { cols, rows })
    }

    fn get<'a>(&'a self, row: &'a [String], col: &str) -> &'a str {
        self.cols.get(col).map_or("", |&i| row[i].as_str())
    }

    fn num(&self, row: &[String], col: &str) -> Option<f64> {
        self.get(row, col).parse().ok()
    }
}

/// Mean and the half-width of its 95% interval (Student's t; 0 for one value).
pub fn mean_ci(v: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (f64::NAN, 0.0);
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, t95(n - 1) * (var / n as f64).sqrt())
}

/// The two-sided 95% quantile of Student's t with `df` degrees of freedom.
fn t95(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        d if d <= 30 => T[d - 1],
        d if d <= 60 => 2.000,
        _ => 1.960,
    }
}

fn pm(v: &[f64], digits: usize) -> String {
    let (m, h) = mean_ci(v);
    if m.is_nan() {
        return "–".into();
    }
    if h == 0.0 {
        format!("{m:.digits$}")
    } else {
        format!("{m:.digits$} ± {h:.digits$}")
    }
}

/// One team's view of one game: its columns' prefix.
#[derive(Clone, Copy)]
struct View<'a> {
    row: &'a [String],
    me: &'static str,
    them: &'static str,
}

impl View<'_> {
    fn n(&self, t: &Table, col: &str) -> Option<f64> {
        t.num(self.row, &format!("{}_{col}", self.me))
    }
    fn them(&self, t: &Table, col: &str) -> Option<f64> {
        t.num(self.row, &format!("{}_{col}", self.them))
    }
}

fn view<'a>(row: &'a [String], left: bool) -> View<'a> {
    if left {
        View {
            row,
            me: "l",
            them: "r",
        }
    } else {
        View {
            row,
            me: "r",
            them: "l",
        }
    }
}

/// The per-team summary cells over some games.
struct Summary {
    games: usize,
    wins: usize,
    draws: usize,
    losses: usize,
    gf: Vec<f64>,
    ga: Vec<f64>,
    own_half: Vec<f64>,
    possession: Vec<f64>,
    shots: Vec<f64>,
    pass_pct: Vec<f64>,
    belief: Vec<f64>,
    coverage: Vec<f64>,
    switch_cycles: Vec<f64>,
    unconverged: f64,
    delivered: Vec<f64>,
    dropped: Vec<f64>,
    timeouts: f64,
}

fn summarize(t: &Table, views: &[View]) -> Summary {
    let mut s = Summary {
        games: views.len(),
        wins: 0,
        draws: 0,
        losses: 0,
        gf: vec![],
        ga: vec![],
        own_half: vec![],
        possession: vec![],
        shots: vec![],
        pass_pct: vec![],
        belief: vec![],
        coverage: vec![],
        switch_cycles: vec![],
        unconverged: 0.0,
        delivered: vec![],
        dropped: vec![],
        timeouts: 0.0,
    };
    for v in views {
        let (f, a) = (
            v.n(t, "goals").unwrap_or(0.0),
            v.them(t, "goals").unwrap_or(0.0),
        );
        match f.partial_cmp(&a) {
            Some(std::cmp::Ordering::Greater) => s.wins += 1,
            Some(std::cmp::Ordering::Less) => s.losses += 1,
            _ => s.draws += 1,
        }
        s.gf.push(f);
        s.ga.push(a);
        s.own_half.extend(v.n(t, "ball_own_half"));
        s.possession.extend(v.n(t, "possession"));
        s.shots.extend(v.n(t, "shots"));
        if let (Some(p), Some(c)) = (v.n(t, "passes"), v.n(t, "passes_completed"))
            && p > 0.0
        {
            s.pass_pct.push(100.0 * c / p);
        }
        s.belief.extend(v.n(t, "belief_consistency"));
        s.coverage.extend(v.n(t, "role_coverage"));
        s.switch_cycles.extend(v.n(t, "switch_cycles_mean"));
        s.unconverged += v.n(t, "switches_unconverged").unwrap_or(0.0);
        s.timeouts += v.n(t, "lockstep_timeouts").unwrap_or(0.0);
        let (mut d, mut x) = (0.0, 0.0);
        for k in super::measure::BUS_KINDS {
            d += v
                .n(t, &format!("bus_{}_delivered", k.as_str()))
                .unwrap_or(0.0);
            x += v
                .n(t, &format!("bus_{}_dropped", k.as_str()))
                .unwrap_or(0.0);
        }
        s.delivered.push(d);
        s.dropped.push(x);
    }
    s
}

/// Reads `dir/games.csv`, writes `dir/report.md` and the PNGs; returns the markdown.
pub fn write(dir: &Path) -> Result<String> {
    let csv = dir.join("games.csv");
    let text =
        std::fs::read_to_string(&csv).with_context(|| format!("reading {}", csv.display()))?;
    let t = Table::parse(&text, &csv.display().to_string())?;
    let Some(first) = t.rows.first() else {
        bail!("{}: no games yet", csv.display());
    };
    let kind = t.get(first, "kind").to_string();
    let md = match kind.as_str() {
        "comms-loss" => comms_loss(&t, dir)?,
        "flexible-vs-rigid" => flexible_vs_rigid(&t, dir)?,
        "formations" => formations(&t, dir)?,
        "versus" => versus(&t, dir)?,
        other => bail!("{}: unknown experiment kind {other:?}", csv.display()),
    };
    let out = dir.join("report.md");
    std::fs::write(&out, &md).with_context(|| format!("writing {}", out.display()))?;
    Ok(md)
}

/// The points in the order they first appear.
fn points(t: &Table) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in &t.rows {
        let p = t.get(r, "point").to_string();
        if !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

fn comms_loss(t: &Table, dir: &Path) -> Result<String> {
    let mut md = String::from(
        "| q | games | W-D-L | goals for | goals against | ball in own half % | possession % | shots | pass completion % | belief consistency % | role coverage % | switch adoption (cycles) | messages delivered | messages dropped |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut series: Vec<(f64, Summary)> = Vec::new();
    for p in points(t) {
        let views: Vec<View> = t
            .rows
            .iter()
            .filter(|r| t.get(r, "point") == p)
            .map(|r| view(r, true))
            .collect();
        let s = summarize(t, &views);
        let q: f64 = p
            .strip_prefix("q=")
            .and_then(|q| q.parse().ok())
            .ok_or_else(|| anyhow!("comms-loss point {p:?} is not q=..."))?;
        md.push_str(&format!(
            "| {q} | {} | {}-{}-{} | {} | {} | {} | {} | {} | {} | {} | {} | {}{} | {} | {} |\n",
            s.games,
            s.wins,
            s.draws,
            s.losses,
            pm(&s.gf, 2),
            pm(&s.ga, 2),
            pm(&s.own_half, 1),
            pm(&s.possession, 1),
            pm(&s.shots, 1),
            pm(&s.pass_pct, 1),
            pm(&s.belief, 1),
            pm(&s.coverage, 1),
            pm(&s.switch_cycles, 1),
            if s.unconverged > 0.0 {
                format!(" ({} never)", s.unconverged)
            } else {
                String::new()
            },
            pm(&s.delivered, 0),
            pm(&s.dropped, 0),
        ));
        series.push((q, s));
    }
    let timeouts: f64 = series.iter().map(|(_, s)| s.timeouts).sum();
    md.push_str(&format!(
        "\nThe lossy team's measures (the opponent: `{}`), 95% intervals over the games at each q. Lockstep rounds that timed out: {timeouts}.\n",
        t.rows.first().map_or("", |r| t.get(r, "right_setup"))
    ));
    let png = dir.join("comms-loss.png");
    plot_vs_q(&png, &series)?;
    md.push_str("\n![comms-loss](comms-loss.png)\n");
    Ok(md)
}

type Pick = fn(&Summary) -> &Vec<f64>;

fn plot_vs_q(path: &Path, series: &[(f64, Summary)]) -> Result<()> {
    super::super::learn::plot::load_font()?;
    let panels: [(&str, Pick); 4] = [
        ("goal difference", |s| &s.gf),
        ("pass completion %", |s| &s.pass_pct),
        ("formation-belief consistency %", |s| &s.belief),
        ("messages delivered per game", |s| &s.delivered),
    ];
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(path, (1100, 800)).into_drawing_area();
        root.fill(&WHITE)?;
        let areas = root.split_evenly((2, 2));
        for (k, (title, pick)) in panels.iter().enumerate() {
            let pts: Vec<(f64, f64, f64)> = series
                .iter()
                .map(|(q, s)| {
                    let v: Vec<f64> = if k == 0 {
                        s.gf.iter().zip(&s.ga).map(|(f, a)| f - a).collect()
                    } else {
                        pick(s).clone()
                    };
                    let (m, h) = mean_ci(&v);
                    (*q, m, h)
                })
                .filter(|p| p.1.is_finite())
                .collect();
            let lo = pts.iter().map(|p| p.1 - p.2).fold(f64::INFINITY, f64::min);
            let hi = pts
                .iter()
                .map(|p| p.1 + p.2)
                .fold(f64::NEG_INFINITY, f64::max);
            let (lo, hi) = if lo.is_finite() && hi > lo {
                (lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo))
            } else {
                (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0)
            };
            let mut chart = ChartBuilder::on(&areas[k])
                .caption(*title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(-0.05f64..1.05f64, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc("arrival probability q")
                .label_style(("sans-serif", 14))
                .draw()?;
            chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), &BLUE))?;
            chart.draw_series(pts.iter().map(|p| {
                ErrorBar::new_vertical(p.0, p.1 - p.2, p.1, p.1 + p.2, BLUE.filled(), 8)
            }))?;
            chart.draw_series(
                pts.iter()
                    .map(|p| Circle::new((p.0, p.1), 4, BLUE.filled())),
            )?;
        }
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| anyhow!("drawing {}: {e}", path.display()))
}

fn flexible_vs_rigid(t: &Table, dir: &Path) -> Result<String> {
    let mut flex = Vec::new();
    let mut rigid = Vec::new();
    for r in &t.rows {
        let left_flexible = t.get(r, "left_setup").starts_with("flexible");
        flex.push(view(r, left_flexible));
        rigid.push(view(r, !left_flexible));
    }
    let f = summarize(t, &flex);
    let g = summarize(t, &rigid);
    let n = f.games.max(1) as f64;
    let (gf, ga): (f64, f64) = (f.gf.iter().sum(), f.ga.iter().sum());
    let mut md = String::from(
        "| | games | wins | losses | draws | goals for | goals against | per game | ball in own half % (flexible / rigid) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    md.push_str(&format!(
        "| lockerroom, flexible vs rigid | {} | {} | {} | {} | {gf} | {ga} | {:.2} – {:.2} | {} / {} |\n",
        f.games,
        f.wins,
        f.losses,
        f.draws,
        gf / n,
        ga / n,
        pm(&f.own_half, 1),
        pm(&g.own_half, 1)
    ));
    md.push_str(
        "| the paper (Table 5) | 38 | 34 | 1 | 3 | 223 | 82 | 5.87 – 2.16 | 43.8 / 56.2 |\n",
    );
    md.push_str(&format!(
        "\nGoal difference per game: {}. Possession: flexible {} %, rigid {} %. Pass completion: flexible {} %, rigid {} %. Shots: flexible {}, rigid {}.\n",
        pm(&f.gf.iter().zip(&f.ga).map(|(a, b)| a - b).collect::<Vec<_>>(), 2),
        pm(&f.possession, 1),
        pm(&g.possession, 1),
        pm(&f.pass_pct, 1),
        pm(&g.pass_pct, 1),
        pm(&f.shots, 1),
        pm(&g.shots, 1),
    ));
    let png = dir.join("flexible-vs-rigid.png");
    plot_bars(
        &png,
        "flexible vs rigid",
        &[
            ("goals / game", f.gf.clone(), g.gf.clone()),
            (
                "ball in own half % / 10",
                scale(&f.own_half, 0.1),
                scale(&g.own_half, 0.1),
            ),
            ("shots / game", f.shots.clone(), g.shots.clone()),
        ],
        ("flexible", "rigid"),
    )?;
    md.push_str("\n![flexible-vs-rigid](flexible-vs-rigid.png)\n");
    Ok(md)
}

fn scale(v: &[f64], k: f64) -> Vec<f64> {
    v.iter().map(|x| x * k).collect()
}

fn plot_bars(
    path: &Path,
    title: &str,
    groups: &[(&str, Vec<f64>, Vec<f64>)],
    names: (&str, &str),
) -> Result<()> {
    super::super::learn::plot::load_font()?;
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
        root.fill(&WHITE)?;
        let hi = groups
            .iter()
            .flat_map(|(_, a, b)| [mean_ci(a), mean_ci(b)])
            .map(|(m, h)| m + h)
            .filter(|x| x.is_finite())
            .fold(1.0f64, f64::max)
            * 1.15;
        let n = groups.len() as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..n, 0f64..hi)?;
        let labels: Vec<String> = groups.iter().map(|g| g.0.to_string()).collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(groups.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 0.26 {
                    labels.get(i).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 15))
            .draw()?;
        for (i, (_, a, b)) in groups.iter().enumerate() {
            for (j, (v, colour)) in [(a, BLUE), (b, RED)].into_iter().enumerate() {
                let (m, h) = mean_ci(v);
                if !m.is_finite() {
                    continue;
                }
                let x0 = i as f64 + 0.15 + 0.35 * j as f64;
                let bar = chart.draw_series(std::iter::once(Rectangle::new(
                    [(x0, 0.0), (x0 + 0.3, m)],
                    colour.mix(0.7).filled(),
                )))?;
                if i == 0 {
                    let name = if j == 0 { names.0 } else { names.1 };
                    bar.label(name).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour.filled())
                    });
                }
                chart.draw_series(std::iter::once(ErrorBar::new_vertical(
                    x0 + 0.15,
                    m - h,
                    m,
                    m + h,
                    BLACK.filled(),
                    8,
                )))?;
            }
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .label_font(("sans-serif", 15))
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| anyhow!("drawing {}: {e}", path.display()))
}

fn formations(t: &Table, dir: &Path) -> Result<String> {
    let name = |s: &str| s.strip_prefix("formation:").unwrap_or(s).to_string();
    let mut names: Vec<String> = Vec::new();
    for r in &t.rows {
        for c in ["left_setup", "right_setup"] {
            let n = name(t.get(r, c));
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    // Keep the agreement's order where it is known (most defensive first).
    let order = [
        "8-2-0", "5-3-2", "4-4-2", "4-3-3", "3-5-2", "3-4-3", "2-4-4",
    ];
    names.sort_by_key(|n| order.iter().position(|o| o == n).unwrap_or(order.len()));
    let k = names.len();
    let idx = |n: &str| names.iter().position(|x| x == n);
    // cell[a][b]: a's results against b, both sides.
    let mut wdl = vec![vec![(0u32, 0u32, 0u32); k]; k];
    let mut goals = vec![vec![(0.0f64, 0.0f64, 0u32); k]; k];
    for r in &t.rows {
        let (Some(a), Some(b)) = (
            idx(&name(t.get(r, "left_setup"))),
            idx(&name(t.get(r, "right_setup"))),
        ) else {
            continue;
        };
        let (ga, gb) = (
            t.num(r, "l_goals").unwrap_or(0.0),
            t.num(r, "r_goals").unwrap_or(0.0),
        );
        for (x, y, fx, fy) in [(a, b, ga, gb), (b, a, gb, ga)] {
            let c = &mut wdl[x][y];
            match fx.partial_cmp(&fy) {
                Some(std::cmp::Ordering::Greater) => c.0 += 1,
                Some(std::cmp::Ordering::Less) => c.2 += 1,
                _ => c.1 += 1,
            }
            let g = &mut goals[x][y];
            g.0 += fx;
            g.1 += fy;
            g.2 += 1;
        }
    }
    let mut md =
        String::from("Win-draw-loss of the row's formation against the column's (both sides):\n\n");
    md.push_str(&matrix(&names, |a, b| {
        let (w, d, l) = wdl[a][b];
        format!("{w}-{d}-{l}")
    }));
    md.push_str("\nGoals for–against of the row's formation:\n\n");
    md.push_str(&matrix(&names, |a, b| {
        let (f, g, _) = goals[a][b];
        format!("{f}–{g}")
    }));
    md.push_str("\n| formation | games | W | D | L | goals for / game | goals against / game | points (3-1-0) |\n|---|---|---|---|---|---|---|---|\n");
    let mut per: Vec<(String, u32, f64, f64)> = Vec::new();
    for a in 0..k {
        let (mut w, mut d, mut l, mut f, mut g, mut n) = (0, 0, 0, 0.0, 0.0, 0u32);
        for b in 0..k {
            if a == b {
                continue;
            }
            w += wdl[a][b].0;
            d += wdl[a][b].1;
            l += wdl[a][b].2;
            f += goals[a][b].0;
            g += goals[a][b].1;
            n += goals[a][b].2;
        }
        let nn = f64::from(n.max(1));
        md.push_str(&format!(
            "| {} | {n} | {w} | {d} | {l} | {:.2} | {:.2} | {} |\n",
            names[a],
            f / nn,
            g / nn,
            3 * w + d
        ));
        per.push((names[a].clone(), n, f / nn, g / nn));
    }
    // The switch rule's premise: an attacking formation scores more (worth it when
    // behind late), a defensive one concedes less (worth it when ahead late).
    let get = |n: &str| per.iter().find(|p| p.0 == n);
    if let (Some(base), Some(att), Some(def)) = (get("4-4-2"), get("2-4-4"), get("8-2-0")) {
        md.push_str(&format!(
            "\nThe switch rule's premise against the default 4-4-2 ({:.2} for, {:.2} against a game): 2-4-4 (attack when behind late) scores {:.2} and concedes {:.2}; 8-2-0 (defend when ahead late) scores {:.2} and concedes {:.2}. Attacking {} more goals; defending {} fewer.\n",
            base.2,
            base.3,
            att.2,
            att.3,
            def.2,
            def.3,
            if att.2 > base.2 { "does give" } else { "does not give" },
            if def.3 < base.3 { "does give" } else { "does not give" },
        ));
    }
    let png = dir.join("formations.png");
    heat_map(&png, &names, &goals)?;
    md.push_str("\n![formations](formations.png)\n");
    Ok(md)
}

/// A markdown matrix of `cell(row, column)` over `names`, `–` on the diagonal.
fn matrix(names: &[String], cell: impl Fn(usize, usize) -> String) -> String {
    let k = names.len();
    let mut md = format!("| | {} |\n|---|{}\n", names.join(" | "), "---|".repeat(k));
    for (a, name) in names.iter().enumerate() {
        md.push_str(&format!("| **{name}** |"));
        for b in 0..k {
            if a == b {
                md.push_str(" – |");
            } else {
                md.push_str(&format!(" {} |", cell(a, b)));
            }
        }
        md.push('\n');
    }
    md
}

fn heat_map(path: &Path, names: &[String], goals: &[Vec<(f64, f64, u32)>]) -> Result<()> {
    super::super::learn::plot::load_font()?;
    let k = names.len();
    let diff = |a: usize, b: usize| {
        let (f, g, n) = goals[a][b];
        if n == 0 { 0.0 } else { (f - g) / f64::from(n) }
    };
    let max = (0..k)
        .flat_map(|a| (0..k).map(move |b| (a, b)))
        .map(|(a, b)| diff(a, b).abs())
        .fold(0.5f64, f64::max);
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(path, (760, 700)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "goal difference per game, row against column",
                ("sans-serif", 20),
            )
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0i32..k as i32, 0i32..k as i32)?;
        let lx: Vec<String> = names.to_vec();
        let ly = lx.clone();
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(k)
            .y_labels(k)
            .x_label_formatter(&|x| lx.get(*x as usize).cloned().unwrap_or_default())
            .y_label_formatter(&|y| ly.get(k - 1 - *y as usize).cloned().unwrap_or_default())
            .label_style(("sans-serif", 15))
            .draw()?;
        for a in 0..k {
            for b in 0..k {
                let y = (k - 1 - a) as i32;
                let x = b as i32;
                let colour = if a == b {
                    RGBColor(230, 230, 230)
                } else {
                    let v = (diff(a, b) / max).clamp(-1.0, 1.0);
                    let s = (255.0 * (1.0 - v.abs())) as u8;
                    if v >= 0.0 {
                        RGBColor(s, s, 255)
                    } else {
                        RGBColor(255, s, s)
                    }
                };
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x, y), (x + 1, y + 1)],
                    colour.filled(),
                )))?;
                if a != b {
                    chart.draw_series(std::iter::once(Text::new(
                        format!("{:+.1}", diff(a, b)),
                        (x, y + 1),
                        ("sans-serif", 16),
                    )))?;
                }
            }
        }
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| anyhow!("drawing {}: {e}", path.display()))
}

/// `experiment versus`: our team against a base team, one row per server (the points),
/// with the opponent's figures beside ours, and the `VERSUS` line for each server.
fn versus(t: &Table, dir: &Path) -> Result<String> {
    let why = super::versus::read_why(dir)?;
    let why_col = |name: &str| {
        super::versus::WHY_HEADER
            .split(',')
            .position(|c| c == name)
            .unwrap_or(0)
    };
    let mut md = String::from(
        "| server | games | wins | draws | losses | goals for – against | difference per game | ball in our half % | possession % | shots, ours / theirs | pass completion %, ours / theirs | goals against from the box / outside | nearer the ball % | kickable cycles, ours / theirs |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut lines = String::new();
    for point in points(t) {
        let rows: Vec<&Vec<String>> = t
            .rows
            .iter()
            .filter(|r| t.get(r, "point") == point)
            .collect();
        let ours: Vec<View> = rows
            .iter()
            .map(|r| view(r, t.get(r, "left_setup") == "lockerroom"))
            .collect();
        let theirs: Vec<View> = rows
            .iter()
            .map(|r| view(r, t.get(r, "left_setup") != "lockerroom"))
            .collect();
        let opponent = rows
            .first()
            .map(|r| {
                let left = t.get(r, "left_setup") == "lockerroom";
                t.get(r, if left { "right" } else { "left" }).to_string()
            })
            .unwrap_or_default();
        let s = summarize(t, &ours);
        let o = summarize(t, &theirs);
        let (gf, ga): (f64, f64) = (s.gf.iter().sum(), s.ga.iter().sum());
        let diff: Vec<f64> = s.gf.iter().zip(&s.ga).map(|(a, b)| a - b).collect();
        let mut from = (0.0, 0.0);
        let mut nearer = Vec::new();
        let mut kick = (Vec::new(), Vec::new());
        for r in &rows {
            let Some(w) = t
                .get(r, "id")
                .parse::<usize>()
                .ok()
                .and_then(|id| why.get(&id))
            else {
                continue;
            };
            let n = |c: &str| w[why_col(c)].parse::<f64>().unwrap_or(f64::NAN);
            from.0 += n("conceded_box");
            from.1 += n("conceded_outside");
            nearer.push(n("nearer_ours"));
            kick.0.push(n("kickable_ours"));
            kick.1.push(n("kickable_theirs"));
        }
        md.push_str(&format!(
            "| {point} | {} | {} | {} | {} | {gf} – {ga} | {} | {} | {} | {} / {} | {} / {} | {} / {} | {} | {} / {} |\n",
            s.games,
            s.wins,
            s.draws,
            s.losses,
            pm(&diff, 2),
            pm(&s.own_half, 1),
            pm(&s.possession, 1),
            pm(&s.shots, 1),
            pm(&o.shots, 1),
            pm(&s.pass_pct, 1),
            pm(&o.pass_pct, 1),
            from.0,
            from.1,
            pm(&nearer, 1),
            pm(&kick.0, 0),
            pm(&kick.1, 0),
        ));
        lines.push_str(&format!(
            "VERSUS opponent={opponent} server={point} games={} wins={} draws={} losses={} goals_for={gf} goals_against={ga}\n",
            s.games, s.wins, s.draws, s.losses
        ));
        let png = dir.join(format!("versus-{point}.png"));
        plot_bars(
            &png,
            &format!("lockerroom vs {opponent} on {point}"),
            &[
                ("goals / game", s.gf.clone(), s.ga.clone()),
                (
                    "ball in own half % / 10",
                    scale(&s.own_half, 0.1),
                    scale(&o.own_half, 0.1),
                ),
                ("shots / game", s.shots.clone(), o.shots.clone()),
            ],
            ("lockerroom", &opponent),
        )?;
    }
    md.push('\n');
    md.push_str(&lines);
    for point in points(t) {
        md.push_str(&format!("\n![versus on {point}](versus-{point}.png)\n"));
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_use_student_t() {
        let (m, h) = mean_ci(&[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-12);
        // sd 1, n 3: 4.303 / sqrt(3).
        assert!((h - 4.303 / 3f64.sqrt()).abs() < 1e-9, "{h}");
        assert_eq!(mean_ci(&[5.0]), (5.0, 0.0));
        assert!(mean_ci(&[]).0.is_nan());
    }

    #[test]
    fn a_bad_csv_names_the_line() {
        let e = Table::parse(
            "kind,point,left_setup,right_setup,l_goals,r_goals\na,b\n",
            "g.csv",
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.starts_with("g.csv:2:"), "{e}");
        let e = Table::parse("kind,point\n", "g.csv")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("left_setup"), "{e}");
    }
}
