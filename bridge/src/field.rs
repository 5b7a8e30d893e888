//! The field's landmarks: flags, goals and lines, with their positions.
//!
//! Names and positions follow rcssserver's `field.cpp` (flags 5 m outside the pitch on
//! the touch and goal lines every 10 m, the penalty-area corners at x = ±36, y = ±20.16,
//! the goal posts at y = ±goal_width/2 = ±7.01 with the default `goal_width` 14.02).
//! rcssserver's frame: x to the right goal, y downward on the monitor; the left team's
//! own goal is at x = -52.5. The order is the one rcssserver's see messages use.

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
            pub const fn name(self) -> &'static str {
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

/// Pack up to 8 name bytes into an integer key (little endian, zero padded).
const fn pack(name: &[u8]) -> u64 {
    let mut k = 0u64;
    let mut i = 0;
    while i < name.len() && i < 8 {
        k |= (name[i] as u64) << (8 * i);
        i += 1;
    }
    k
}

/// Every landmark's packed name, sorted, for a binary search. Built at compile time.
static TABLE: [(u64, Landmark); 55] = {
    let mut t = [(0u64, Landmark::FC); 55];
    let mut i = 0;
    while i < 55 {
        let l = Landmark::ALL[i];
        t[i] = (pack(l.name().as_bytes()), l);
        i += 1;
    }
    // Insertion sort (const context).
    let mut j = 1;
    while j < 55 {
        let mut k = j;
        while k > 0 && t[k - 1].0 > t[k].0 {
            let tmp = t[k - 1];
            t[k - 1] = t[k];
            t[k] = tmp;
            k -= 1;
        }
        j += 1;
    }
    t
};

impl Landmark {
    /// Look a landmark up by the bytes between its parentheses (single spaces, as
    /// rcssserver writes them).
    #[inline]
    pub fn from_name(name: &[u8]) -> Option<Landmark> {
        if name.len() > 8 || name.is_empty() {
            return None;
        }
        let mut buf = [0u8; 8];
        buf[..name.len()].copy_from_slice(name);
        let k = u64::from_le_bytes(buf);
        TABLE
            .binary_search_by_key(&k, |e| e.0)
            .ok()
            .map(|i| TABLE[i].1)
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
