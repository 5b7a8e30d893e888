//! The page's frame format: one JSON object per displayed moment, kept small (arrays,
//! not objects, for the 22 players) so a live match at 10 frames/s and a whole replay
//! fit easily.
//!
//! ```text
//! {"t":TIME,"pm":"play_on","tl":"Alpha","tr":"Beta","sl":0,"sr":0,
//!  "b":[x,y,vx,vy],
//!  "p":[[side(0 l,1 r),unum,type,state,x,y,body_deg,neck_deg,view_width_deg,
//!        high_quality(0/1),stamina], ...],   (enabled players only)
//!  "m":["(referee goal_l_1)", ...]}
//! ```

use bridge::rcg::Frame;
use bridge::types::{PlayMode, Side};
use serde::Serialize;

/// One player: side (0 left, 1 right), unum, type, state, x, y, body, neck, view
/// width, high quality (0/1), stamina.
type JsPlayer = (u8, u8, i32, u32, f64, f64, f64, f64, f64, u8, f64);

#[derive(Serialize)]
struct Js<'a> {
    t: u32,
    pm: &'static str,
    tl: Option<&'a str>,
    tr: Option<&'a str>,
    sl: u32,
    sr: u32,
    b: [f64; 4],
    p: Vec<JsPlayer>,
    m: &'a [String],
}

/// Round for display: centimetres and tenths of a degree are plenty, and keep the JSON
/// short.
fn r2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// The frame as the page's JSON.
pub fn to_json(f: &Frame) -> String {
    let s = &f.show;
    let js = Js {
        t: s.time,
        pm: f.play_mode.as_str(),
        tl: f.team.left.as_deref(),
        tr: f.team.right.as_deref(),
        sl: f.team.score_l,
        sr: f.team.score_r,
        b: [r2(s.ball.x), r2(s.ball.y), r2(s.ball.vx), r2(s.ball.vy)],
        p: s.players
            .iter()
            .filter(|p| p.enabled())
            .map(|p| {
                (
                    u8::from(p.side == Side::Right),
                    p.unum,
                    p.type_id,
                    p.state,
                    r2(p.x),
                    r2(p.y),
                    (p.body * 10.0).round() / 10.0,
                    (p.neck * 10.0).round() / 10.0,
                    (p.view_width * 10.0).round() / 10.0,
                    u8::from(p.high_quality),
                    p.stamina.map_or(0.0, |s| s.stamina.round()),
                )
            })
            .collect(),
        m: &f.msgs,
    };
    serde_json::to_string(&js).unwrap_or_else(|_| "{}".to_string())
}

/// Is this frame the start of a goal (for "next goal" and the decimation of live
/// frames)?
pub fn is_goal(f: &Frame) -> bool {
    matches!(f.play_mode, PlayMode::AfterGoalL | PlayMode::AfterGoalR)
}
