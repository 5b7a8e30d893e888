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

/// The multiplier of the landmark hash: `(key * LANDMARK_MAGIC) >> 57` gives each of
/// the 55 packed names its own slot of 128 (found by a search offline; the table below
/// fails to compile if it ever stops being collision free). A see names up to ~40
/// landmarks, so one multiply and one compare each beats a six-step binary search.
const LANDMARK_MAGIC: u64 = 0xf14a_f9e7_f757_1035;

#[inline(always)]
const fn slot(key: u64) -> usize {
    (key.wrapping_mul(LANDMARK_MAGIC) >> 57) as usize
}

/// One slot: the packed name, its length (0 marks an empty slot; the length also tells
/// `f c` from `f c\0`, which pack alike) and the landmark.
#[derive(Clone, Copy)]
struct Slot {
    key: u64,
    len: u8,
    landmark: Landmark,
}

/// Every landmark by the hash of its packed name. Built at compile time.
static TABLE: [Slot; 128] = {
    let mut t = [Slot {
        key: 0,
        len: 0,
        landmark: Landmark::FC,
    }; 128];
    let mut i = 0;
    while i < Landmark::ALL.len() {
        let l = Landmark::ALL[i];
        let name = l.name().as_bytes();
        assert!(name.len() <= 8, "landmark names fit a u64");
        let k = pack(name);
        let s = slot(k);
        assert!(
            t[s].len == 0,
            "LANDMARK_MAGIC no longer separates the landmarks"
        );
        t[s] = Slot {
            key: k,
            len: name.len() as u8,
            landmark: l,
        };
        i += 1;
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
        Self::from_packed(u64::from_le_bytes(buf), name.len())
    }

    /// Look a landmark up by its name's `len` (1..=8) bytes packed little endian into
    /// `key`, the higher bytes zero (the see decoder loads the name as one word).
    #[inline(always)]
    pub(crate) fn from_packed(key: u64, len: usize) -> Option<Landmark> {
        let s = &TABLE[slot(key)];
        (s.key == key && usize::from(s.len) == len && len != 0).then_some(s.landmark)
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
        assert_eq!(Landmark::from_name(b"f c\0"), None);
        assert_eq!(Landmark::from_name(b""), None);
        assert_eq!(Landmark::from_name(b"\0"), None);
        assert_eq!(Landmark::from_packed(0, 0), None);
    }
}
