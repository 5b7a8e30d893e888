//! Field geometry in rcssserver's frame: points, and the areas a home range or max range
//! can take.
//!
//! The frame is the one rcssserver gives every player: the origin is the centre spot, x runs
//! towards the opponents' goal (our goal is at x = -52.5), and y runs downwards on the
//! monitor, so for a team attacking towards +x the left touchline is y = -34 and the right
//! one is y = +34. rcssserver mirrors the frame for the team on the right, so the same
//! agreement serves either side.
//!
//! The constants are rcssserver's compile-time field constants (`ServerParam::PITCH_LENGTH`
//! and friends in `serverparam.h`), not `server.conf` parameters: no server setting changes
//! them.

use serde::{Deserialize, Serialize};

/// `ServerParam::PITCH_LENGTH`: 105 m, goal line to goal line.
pub const PITCH_LENGTH: f64 = 105.0;
/// `ServerParam::PITCH_WIDTH`: 68 m, touchline to touchline.
pub const PITCH_WIDTH: f64 = 68.0;
/// Half of [`PITCH_LENGTH`]: the goal lines are at x = ±52.5.
pub const HALF_LENGTH: f64 = PITCH_LENGTH / 2.0;
/// Half of [`PITCH_WIDTH`]: the touchlines are at y = ±34.
pub const HALF_WIDTH: f64 = PITCH_WIDTH / 2.0;
/// `ServerParam::PENALTY_AREA_LENGTH`: 16.5 m deep from the goal line.
pub const PENALTY_AREA_LENGTH: f64 = 16.5;
/// `ServerParam::PENALTY_AREA_WIDTH`: 40.32 m across (±20.16).
pub const PENALTY_AREA_WIDTH: f64 = 40.32;
/// `ServerParam::GOAL_AREA_LENGTH`: 5.5 m deep.
pub const GOAL_AREA_LENGTH: f64 = 5.5;
/// `ServerParam::GOAL_AREA_WIDTH`: 18.32 m across (±9.16).
pub const GOAL_AREA_WIDTH: f64 = 18.32;
/// `ServerParam::CENTER_CIRCLE_R`: 9.15 m.
pub const CENTRE_CIRCLE_RADIUS: f64 = 9.15;
/// `ServerParam::KICK_OFF_CLEAR_DISTANCE` (= `CENTER_CIRCLE_R`): how far the side that does
/// not restart play must stay from the ball at a kick-off, free kick, corner or kick-in.
pub const CLEAR_DISTANCE: f64 = CENTRE_CIRCLE_RADIUS;

/// Slack for comparisons of hand-written coordinates, so that a home point written exactly
/// on the edge of its range counts as inside it.
pub const EPSILON: f64 = 1e-9;

/// A point on the field, in metres. In TOML it is written `[x, y]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 2]", into = "[f64; 2]")]
pub struct Point {
    /// Towards the opponents' goal.
    pub x: f64,
    /// Towards the right touchline (downwards on the monitor).
    pub y: f64,
}

impl Point {
    /// The point (x, y).
    pub const fn new(x: f64, y: f64) -> Self {
        Point { x, y }
    }

    /// The centre spot, where the ball is at kick-off.
    pub const CENTRE: Point = Point::new(0.0, 0.0);

    /// Euclidean distance.
    pub fn distance(self, other: Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// Both coordinates are finite (TOML allows `nan` and `inf`, which no position can be).
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }

    /// Inside the pitch, lines included.
    pub fn on_pitch(self) -> bool {
        self.x.abs() <= HALF_LENGTH + EPSILON && self.y.abs() <= HALF_WIDTH + EPSILON
    }

    /// The nearest point of the pitch: how a set-play location that a ball-relative offset
    /// pushed over a line is brought back.
    pub fn clamped_to_pitch(self) -> Point {
        Point::new(
            self.x.clamp(-HALF_LENGTH, HALF_LENGTH),
            self.y.clamp(-HALF_WIDTH, HALF_WIDTH),
        )
    }

    /// The same point seen from the other touchline (y negated).
    pub fn mirrored_y(self) -> Point {
        Point::new(self.x, -self.y)
    }
}

impl From<[f64; 2]> for Point {
    fn from([x, y]: [f64; 2]) -> Self {
        Point { x, y }
    }
}

impl From<Point> for [f64; 2] {
    fn from(p: Point) -> Self {
        [p.x, p.y]
    }
}

impl std::fmt::Display for Point {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({:.1}, {:.1})", self.x, self.y)
    }
}

/// An axis-aligned rectangle, written `{ x = [min, max], y = [min, max] }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rect {
    /// `[min, max]` in x.
    pub x: [f64; 2],
    /// `[min, max]` in y.
    pub y: [f64; 2],
}

impl Rect {
    /// The whole pitch.
    pub const PITCH: Rect = Rect {
        x: [-HALF_LENGTH, HALF_LENGTH],
        y: [-HALF_WIDTH, HALF_WIDTH],
    };

    /// Whether `p` is inside, edges included.
    pub fn contains(&self, p: Point) -> bool {
        p.x >= self.x[0] - EPSILON
            && p.x <= self.x[1] + EPSILON
            && p.y >= self.y[0] - EPSILON
            && p.y <= self.y[1] + EPSILON
    }

    /// The four corners.
    pub fn corners(&self) -> [Point; 4] {
        [
            Point::new(self.x[0], self.y[0]),
            Point::new(self.x[1], self.y[0]),
            Point::new(self.x[0], self.y[1]),
            Point::new(self.x[1], self.y[1]),
        ]
    }
}

/// A disc, written `{ centre = [x, y], radius = r }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Circle {
    /// The centre.
    pub centre: Point,
    /// The radius in metres (> 0).
    pub radius: f64,
}

/// The shape of a home range or a max range.
///
/// Written in TOML as `{ rect = { x = [..], y = [..] } }` or
/// `{ circle = { centre = [x, y], radius = r } }`. An externally tagged enum, because bincode's
/// serde mode (the bus's wire format) cannot read internally tagged or untagged ones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Area {
    /// An axis-aligned rectangle.
    Rect(Rect),
    /// A disc.
    Circle(Circle),
}

impl Area {
    /// Whether `p` lies in the area, boundary included.
    pub fn contains(&self, p: Point) -> bool {
        match self {
            Area::Rect(r) => r.contains(p),
            Area::Circle(c) => p.distance(c.centre) <= c.radius + EPSILON,
        }
    }

    /// The point of the area nearest to `p`: `p` itself when it is inside. This is where a
    /// flexible-position player stands when the ball is at `p`: as close to the ball as its
    /// home range lets it be.
    pub fn nearest_point(&self, p: Point) -> Point {
        match self {
            Area::Rect(r) => Point::new(p.x.clamp(r.x[0], r.x[1]), p.y.clamp(r.y[0], r.y[1])),
            Area::Circle(c) => {
                let d = p.distance(c.centre);
                if d <= c.radius {
                    p
                } else {
                    let k = c.radius / d;
                    Point::new(
                        c.centre.x + (p.x - c.centre.x) * k,
                        c.centre.y + (p.y - c.centre.y) * k,
                    )
                }
            }
        }
    }

    /// Whether all of `inner` lies inside this area. Exact for every pair of shapes: a
    /// rectangle lies in a convex area when its corners do, and a disc lies in a rectangle
    /// when its bounding box does.
    pub fn contains_area(&self, inner: &Area) -> bool {
        match (self, inner) {
            (_, Area::Rect(r)) => r.corners().iter().all(|&p| self.contains(p)),
            (Area::Rect(_), Area::Circle(c)) => self.contains_area(&Area::Rect(c.bounding_box())),
            (Area::Circle(outer), Area::Circle(c)) => {
                c.centre.distance(outer.centre) + c.radius <= outer.radius + EPSILON
            }
        }
    }

    /// The smallest rectangle holding the area.
    pub fn bounding_box(&self) -> Rect {
        match self {
            Area::Rect(r) => *r,
            Area::Circle(c) => c.bounding_box(),
        }
    }

    /// Every number in it is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Area::Rect(r) => r.x.iter().chain(&r.y).all(|v| v.is_finite()),
            Area::Circle(c) => c.centre.is_finite() && c.radius.is_finite(),
        }
    }

    /// Why the shape itself is degenerate, if it is (min above max, radius not positive).
    pub fn shape_problem(&self) -> Option<String> {
        match self {
            Area::Rect(r) if r.x[0] >= r.x[1] => Some(format!(
                "x = [{}, {}] is empty: min must be below max",
                r.x[0], r.x[1]
            )),
            Area::Rect(r) if r.y[0] >= r.y[1] => Some(format!(
                "y = [{}, {}] is empty: min must be below max",
                r.y[0], r.y[1]
            )),
            Area::Circle(c) if c.radius <= 0.0 => {
                Some(format!("radius {} must be positive", c.radius))
            }
            _ => None,
        }
    }
}

impl Circle {
    fn bounding_box(&self) -> Rect {
        Rect {
            x: [self.centre.x - self.radius, self.centre.x + self.radius],
            y: [self.centre.y - self.radius, self.centre.y + self.radius],
        }
    }
}

impl std::fmt::Display for Area {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Area::Rect(r) => write!(
                f,
                "rect x[{:.1}, {:.1}] y[{:.1}, {:.1}]",
                r.x[0], r.x[1], r.y[0], r.y[1]
            ),
            Area::Circle(c) => write!(f, "circle {} r {:.1}", c.centre, c.radius),
        }
    }
}

/// The point of `range` nearest to `p` (the ball, usually): where a flexible-position
/// player goes. The same as [`Area::nearest_point`], as a plain function.
pub fn nearest_point_in(range: &Area, p: Point) -> Point {
    range.nearest_point(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f64, x1: f64, y0: f64, y1: f64) -> Area {
        Area::Rect(Rect {
            x: [x0, x1],
            y: [y0, y1],
        })
    }

    fn circle(x: f64, y: f64, r: f64) -> Area {
        Area::Circle(Circle {
            centre: Point::new(x, y),
            radius: r,
        })
    }

    #[test]
    fn rect_containment_includes_edges() {
        let r = rect(-10.0, 10.0, -5.0, 5.0);
        assert!(r.contains(Point::new(10.0, 5.0)));
        assert!(r.contains(Point::new(0.0, 0.0)));
        assert!(!r.contains(Point::new(10.1, 0.0)));
        assert!(!r.contains(Point::new(0.0, -5.1)));
    }

    #[test]
    fn circle_containment() {
        let c = circle(0.0, 0.0, 5.0);
        assert!(c.contains(Point::new(3.0, 4.0)));
        assert!(!c.contains(Point::new(3.0, 4.1)));
    }

    #[test]
    fn nearest_point_in_rect_clamps_each_axis() {
        let r = rect(-40.0, -20.0, -30.0, -10.0);
        assert_eq!(
            nearest_point_in(&r, Point::new(0.0, 0.0)),
            Point::new(-20.0, -10.0)
        );
        assert_eq!(
            nearest_point_in(&r, Point::new(-30.0, 5.0)),
            Point::new(-30.0, -10.0)
        );
        let inside = Point::new(-25.0, -20.0);
        assert_eq!(nearest_point_in(&r, inside), inside);
    }

    #[test]
    fn nearest_point_in_circle_lies_on_the_rim_towards_the_point() {
        let c = circle(-20.0, 0.0, 10.0);
        let p = nearest_point_in(&c, Point::new(0.0, 0.0));
        assert!((p.x + 10.0).abs() < 1e-12 && p.y.abs() < 1e-12, "{p:?}");
        let q = nearest_point_in(&c, Point::new(-20.0, 30.0));
        assert!((q.y - 10.0).abs() < 1e-12, "{q:?}");
        assert!(c.contains(q));
    }

    #[test]
    fn area_in_area() {
        let big = rect(-50.0, 0.0, -30.0, 30.0);
        assert!(big.contains_area(&rect(-40.0, -10.0, -20.0, 20.0)));
        assert!(!big.contains_area(&rect(-40.0, 5.0, -20.0, 20.0)));
        assert!(big.contains_area(&circle(-25.0, 0.0, 25.0)));
        assert!(!big.contains_area(&circle(-25.0, 0.0, 26.0)));
        let disc = circle(0.0, 0.0, 10.0);
        assert!(disc.contains_area(&circle(3.0, 0.0, 7.0)));
        assert!(!disc.contains_area(&circle(3.0, 0.0, 7.5)));
        assert!(disc.contains_area(&rect(-5.0, 5.0, -5.0, 5.0)));
        assert!(!disc.contains_area(&rect(-8.0, 8.0, -8.0, 8.0)));
    }

    #[test]
    fn degenerate_shapes_are_named() {
        assert!(rect(1.0, 1.0, 0.0, 2.0).shape_problem().is_some());
        assert!(rect(0.0, 1.0, 3.0, 2.0).shape_problem().is_some());
        assert!(circle(0.0, 0.0, 0.0).shape_problem().is_some());
        assert!(rect(0.0, 1.0, 0.0, 1.0).shape_problem().is_none());
    }

    #[test]
    fn pitch_and_mirror() {
        assert!(Point::new(52.5, -34.0).on_pitch());
        assert!(!Point::new(52.6, 0.0).on_pitch());
        assert_eq!(
            Point::new(60.0, -40.0).clamped_to_pitch(),
            Point::new(52.5, -34.0)
        );
        assert_eq!(Point::new(1.0, -2.0).mirrored_y(), Point::new(1.0, 2.0));
    }
}
