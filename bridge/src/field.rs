//! The field's landmarks: flags, goals and lines, with their positions.
//!
//! Names and positions follow rcssserver's `field.cpp` (flags 5 m outside the pitch on
//! the touch and goal lines every 10 m, the penalty-area corners at x = ±36, y = ±20.16,
//! the goal posts at y = ±goal_width/2 = ±7.01 with the default `goal_width` 14.02).
//! rcssserver's frame: x to the right goal, y downward on the monitor; the left team's
//! own goal is at x = -52.5. The order is the one rcssserver's see messages use.

use std::sync::OnceLock;

macro_rules! landmarks {
    ($( $var:ident => $name:literal, ($x:expr, $y:expr); )*) => {
        /// A flag or goal a player can see.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
        #[repr(u8)]
        pub enum Landmark { $( $var ),* }

        impl Landmark {
            /// Every landmark in rcssserver's see order.
            pub const ALL: &'static [Landmark] = &[ $( Landmark::$var ),* ];

            /// The name inside the parentheses, e.g. `f t r 10`.
            pub fn name(self) -> &'static str {
                match self { $( Landmark::$var => $name ),* }
            }

            /// Position in rcssserver's field coordinates (metres).
            pub fn position(self) -> (f64, f64) {
                match self { $( Landmark::$var => ($x, $y) ),* }
            }
        }
    };
}

include!("landmarks_table.rs");

/// Pack up to 8 name bytes into an integer key.
#[inline]
fn pack(name: &[u8]) -> Option<u64> {
    if name.len() > 8 {
        return None;
    }
    let mut k = 0u64;
    for (i, &b) in name.iter().enumerate() {
        k |= u64::from(b) << (8 * i);
    }
    Some(k)
}

fn table() -> &'static Vec<(u64, Landmark)> {
    static TABLE: OnceLock<Vec<(u64, Landmark)>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t: Vec<(u64, Landmark)> = Landmark::ALL
            .iter()
            .filter_map(|&l| pack(l.name().as_bytes()).map(|k| (k, l)))
            .collect();
        t.sort_unstable_by_key(|e| e.0);
        t
    })
}

impl Landmark {
    /// Look a landmark up by the bytes between its parentheses (single spaces, as
    /// rcssserver writes them).
    #[inline]
    pub fn from_name(name: &[u8]) -> Option<Landmark> {
        let k = pack(name)?;
        let t = table();
        t.binary_search_by_key(&k, |e| e.0).ok().map(|i| t[i].1)
    }

    pub fn is_goal(self) -> bool {
        matches!(self, Landmark::GoalL | Landmark::GoalR)
    }
}

/// A field line: `(l l)`, `(l r)`, `(l t)`, `(l b)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Line {
    Left,
    Right,
    Top,
    Bottom,
}

impl Line {
    pub const ALL: [Line; 4] = [Line::Left, Line::Right, Line::Top, Line::Bottom];

    pub fn letter(self) -> u8 {
        match self {
            Line::Left => b'l',
            Line::Right => b'r',
            Line::Top => b't',
            Line::Bottom => b'b',
        }
    }

    pub fn from_letter(b: u8) -> Option<Line> {
        match b {
            b'l' => Some(Line::Left),
            b'r' => Some(Line::Right),
            b't' => Some(Line::Top),
            b'b' => Some(Line::Bottom),
            _ => None,
        }
    }
}

/// Pitch dimensions (rcssserver `ServerParam::PITCH_LENGTH` 105, `PITCH_WIDTH` 68).
pub const PITCH_HALF_LENGTH: f64 = 52.5;
pub const PITCH_HALF_WIDTH: f64 = 34.0;
/// Penalty area: 16.5 m deep, 40.32 m wide (`PENALTY_AREA_LENGTH`/`_WIDTH`).
pub const PENALTY_AREA_LENGTH: f64 = 16.5;
pub const PENALTY_AREA_HALF_WIDTH: f64 = 20.16;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_landmark_round_trips_by_name() {
        assert_eq!(Landmark::ALL.len(), 55);
        for &l in Landmark::ALL {
            assert_eq!(Landmark::from_name(l.name().as_bytes()), Some(l));
        }
        assert_eq!(Landmark::from_name(b"f x"), None);
        assert_eq!(Landmark::from_name(b"f t r 100"), None);
    }
}
