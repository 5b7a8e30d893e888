//! An ASCII sketch of a formation on the pitch, for `lockerroom agreement show` and logs.
//!
//! The pitch is drawn in rcssserver's frame as the monitor shows it: our goal on the left
//! (x = -52.5), y growing downwards. One column is 1.25 m and one row 2.43 m, about the
//! shape of a terminal cell, so the pitch keeps its proportions.

use std::fmt::Write as _;

use crate::formation::Formation;
use crate::pitch::{
    GOAL_AREA_LENGTH, GOAL_AREA_WIDTH, HALF_LENGTH, HALF_WIDTH, PENALTY_AREA_LENGTH,
    PENALTY_AREA_WIDTH, PITCH_LENGTH, PITCH_WIDTH, Point,
};

/// Columns of the sketch, goal line to goal line.
pub const COLS: usize = 85;
/// Rows of the sketch, touchline to touchline.
pub const ROWS: usize = 29;

/// rcssserver's `goal_width` default (14.02 m); the goal mouth is drawn with `#`.
const GOAL_WIDTH: f64 = 14.02;

/// The column of x (clamped to the pitch).
pub fn col(x: f64) -> usize {
    let c = ((x.clamp(-HALF_LENGTH, HALF_LENGTH) + HALF_LENGTH) / PITCH_LENGTH * (COLS - 1) as f64)
        .round();
    (c as usize).min(COLS - 1)
}

/// The row of y (clamped to the pitch).
pub fn row(y: f64) -> usize {
    let r =
        ((y.clamp(-HALF_WIDTH, HALF_WIDTH) + HALF_WIDTH) / PITCH_WIDTH * (ROWS - 1) as f64).round();
    (r as usize).min(ROWS - 1)
}

struct Canvas(Vec<Vec<char>>);

impl Canvas {
    fn put(&mut self, c: usize, r: usize, ch: char) {
        if let Some(cell) = self.0.get_mut(r).and_then(|row| row.get_mut(c)) {
            *cell = ch;
        }
    }

    fn put_if_blank(&mut self, c: usize, r: usize, ch: char) {
        if self.0.get(r).and_then(|row| row.get(c)) == Some(&' ') {
            self.put(c, r, ch);
        }
    }

    /// A rectangle outline from (c0, r0) to (c1, r1).
    fn frame(&mut self, c0: usize, r0: usize, c1: usize, r1: usize) {
        for c in c0..=c1 {
            self.put(c, r0, '-');
            self.put(c, r1, '-');
        }
        for r in r0..=r1 {
            self.put(c0, r, '|');
            self.put(c1, r, '|');
        }
        for (c, r) in [(c0, r0), (c1, r0), (c0, r1), (c1, r1)] {
            self.put(c, r, '+');
        }
    }
}

/// The pitch with centre line, centre circle, penalty boxes and goal areas, and each
/// position's number at its home point.
pub fn sketch(formation: &Formation) -> String {
    let mut cv = Canvas(vec![vec![' '; COLS]; ROWS]);
    let (top, bottom) = (0, ROWS - 1);
    for (depth, width) in [
        (PENALTY_AREA_LENGTH, PENALTY_AREA_WIDTH),
        (GOAL_AREA_LENGTH, GOAL_AREA_WIDTH),
    ] {
        let (r0, r1) = (row(-width / 2.0), row(width / 2.0));
        cv.frame(0, r0, col(-HALF_LENGTH + depth), r1);
        cv.frame(col(HALF_LENGTH - depth), r0, COLS - 1, r1);
    }
    for r in top..=bottom {
        cv.put(col(0.0), r, '|');
    }
    for step in 0..72 {
        let a = f64::from(step) * std::f64::consts::TAU / 72.0;
        let p = Point::new(
            crate::pitch::CENTRE_CIRCLE_RADIUS * a.cos(),
            crate::pitch::CENTRE_CIRCLE_RADIUS * a.sin(),
        );
        cv.put_if_blank(col(p.x), row(p.y), '.');
    }
    cv.frame(0, top, COLS - 1, bottom);
    for r in row(-GOAL_WIDTH / 2.0)..=row(GOAL_WIDTH / 2.0) {
        cv.put(0, r, '#');
        cv.put(COLS - 1, r, '#');
    }
    for (n, p) in formation.numbered() {
        let label = n.to_string();
        let c = col(p.home.x).min(COLS - label.len());
        for (i, ch) in label.chars().enumerate() {
            cv.put(c + i, row(p.home.y), ch);
        }
    }
    let mut out = String::new();
    for line in cv.0 {
        let s: String = line.into_iter().collect();
        out.push_str(s.trim_end());
        out.push('\n');
    }
    out
}

/// One line a position: number, role, home, home range, max range, ball reaction, marking,
/// in aligned columns.
pub fn legend(formation: &Formation) -> String {
    let rows: Vec<[String; 5]> = formation
        .numbered()
        .map(|(n, p)| {
            [
                format!("{n:>2}"),
                p.role.clone(),
                format!("home {}", p.home),
                format!("home range {}", p.home_range),
                format!("max range {}", p.max_range),
            ]
        })
        .collect();
    let mut widths = [0; 5];
    for r in &rows {
        for (w, cell) in widths.iter_mut().zip(r) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let mut out = String::new();
    for (r, (_, p)) in rows.iter().zip(formation.numbered()) {
        for (cell, w) in r.iter().zip(widths) {
            let _ = write!(out, "{cell:<w$}  ");
        }
        let _ = writeln!(out, "ball {}, marking {}", p.ball_reaction, p.marking);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Agreement;

    #[test]
    fn the_frame_maps_the_pitch_corners_and_centre() {
        assert_eq!((col(-52.5), col(0.0), col(52.5)), (0, 42, 84));
        assert_eq!((row(-34.0), row(0.0), row(34.0)), (0, 14, 28));
        assert_eq!(col(100.0), COLS - 1);
    }

    #[test]
    fn every_number_is_drawn_at_its_home() {
        let a = Agreement::default_shipped();
        let f = a.formation("4-4-2").expect("shipped 4-4-2");
        let s = sketch(f);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines.len(), ROWS);
        assert!(lines[0].starts_with('+') && lines[0].ends_with('+'));
        for (n, p) in f.numbered() {
            let line = lines[row(p.home.y)];
            let label = n.to_string();
            let c = col(p.home.x).min(COLS - label.len());
            assert_eq!(
                line.get(c..c + label.len()),
                Some(label.as_str()),
                "{n} at {}",
                p.home
            );
        }
        // The goalie is inside our goal area, drawn left of the penalty box line.
        assert!(col(-50.0) < col(-HALF_LENGTH + GOAL_AREA_LENGTH));
        let l = legend(f);
        assert_eq!(l.lines().count(), 11);
        assert!(
            l.lines()
                .next()
                .is_some_and(|x| x.contains("goalie") && x.contains("(-50.0, 0.0)")),
            "{l}"
        );
    }
}
