//! The transport abstraction: how in-play team messages travel.
//!
//! A player publishes [`TeamMessage`]s and, once per cycle, takes the ones deliverable
//! now. Two implementations:
//!
//! - [`crate::session::TeamBus`]: zenoh, authenticated and shaped by this crate;
//! - [`SayTransport`]: rcssserver's own `say`/`hear`, sans-io. It turns messages into the
//!   text of a `(say "...")` command and takes heard texts back; the player owns the UDP
//!   socket and feeds it. Over a real rcssserver the server already enforces its limits
//!   and authenticates the team (a `hear` says `our` or `opp`), so the `full` profile is
//!   the usual choice there; another profile adds its limits on top, for experiments.

use crate::counters::{Counters, DropReason};
use crate::envelope::PlayMode;
use crate::error::BusError;
use crate::keys::{Sender, Unum};
use crate::say::{SayCodec, TeamMessage};
use crate::shaping::{Arriving, Outgoing, Shaper, ShapingConfig};

/// The sender's situation when it publishes: stamped on its messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SendContext {
    /// The game cycle.
    pub cycle: u32,
    /// The play mode.
    pub play_mode: PlayMode,
    /// The sender's position, metres, if known (range limits use it).
    pub position: Option<(f32, f32)>,
}

impl Default for SendContext {
    fn default() -> Self {
        SendContext {
            cycle: 0,
            play_mode: PlayMode::BeforeKickOff,
            position: None,
        }
    }
}

/// What became of a published message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// It left this node.
    Sent,
    /// The sender-side shaping held it back.
    Dropped(DropReason),
}

/// A team message as delivered to the agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heard {
    /// Who said it.
    pub from: Sender,
    /// The cycle it was sent in.
    pub sent_cycle: u32,
    /// The sender's position when it was sent, if it told.
    pub position: Option<(f32, f32)>,
    /// The message.
    pub message: TeamMessage,
}

/// A way to exchange in-play team messages.
pub trait Transport {
    /// Publishes `msg` as of `ctx`, through the sender-side shaping.
    fn publish(&mut self, msg: &TeamMessage, ctx: &SendContext) -> Result<Outcome, BusError>;

    /// The team messages deliverable at `cycle`, after the receiver-side shaping. Call it
    /// once per cycle.
    fn receive(&mut self, cycle: u32) -> Vec<Heard>;

    /// This node's counters.
    fn counters(&self) -> Counters;
}

/// rcssserver `say`/`hear` as a transport, without any I/O.
pub struct SayTransport {
    shaper: Shaper<TeamMessage>,
    outbox: Option<String>,
}

impl SayTransport {
    /// A say transport for player `me`.
    pub fn new(me: Unum, shaping: ShapingConfig) -> Self {
        SayTransport {
            shaper: Shaper::new(shaping, Sender::Player(me)),
            outbox: None,
        }
    }

    /// The text to send this cycle as `(say "<text>")`, if any. rcssserver takes one say
    /// per cycle, so a newer message replaces an unsent one (counted as a rate drop).
    pub fn poll_say(&mut self) -> Option<String> {
        self.outbox.take()
    }

    /// Feeds a heard text: `(hear <cycle> our <unum> "<text>")` from a teammate. Don't
    /// feed `self` or `opp` messages, nor the referee's. `position` is the speaker's
    /// position if the world model knows it (a hear message gives only a direction).
    /// Texts that don't decode are counted and dropped.
    pub fn handle_hear(&mut self, now: u32, from: Unum, text: &str, position: Option<(f32, f32)>) {
        match SayCodec::decode_at(text, now) {
            Ok(message) => {
                let a = Arriving {
                    from: Sender::Player(from),
                    kind: message.kind(),
                    cycle: message.cycle().min(now),
                    play_mode: PlayMode::PlayOn,
                    position,
                    message,
                };
                let _ = self.shaper.handle_receive(now, a);
            }
            Err(e) => {
                tracing::debug!(%from, text, error = %e, "undecodable say text");
                let c = self.shaper.counters_mut();
                c.received += 1;
                c.receive_dropped.add(DropReason::DecodeError);
            }
        }
    }

    /// Sets this player's position, for range limits on what it hears.
    pub fn set_position(&mut self, position: Option<(f32, f32)>) {
        self.shaper.set_position(position);
    }
}

impl Transport for SayTransport {
    fn publish(&mut self, msg: &TeamMessage, ctx: &SendContext) -> Result<Outcome, BusError> {
        let text = SayCodec::encode(msg)?;
        let out = Outgoing {
            kind: msg.kind(),
            cycle: ctx.cycle,
            play_mode: ctx.play_mode,
            size: text.len(),
        };
        if let Err(r) = self.shaper.handle_send(&out) {
            return Ok(Outcome::Dropped(r));
        }
        if self.outbox.replace(text).is_some() {
            let c = self.shaper.counters_mut();
            c.sent -= 1;
            c.send_dropped.add(DropReason::Rate);
        }
        Ok(Outcome::Sent)
    }

    fn receive(&mut self, cycle: u32) -> Vec<Heard> {
        let mut out = Vec::new();
        while let Some(a) = self.shaper.poll_deliver(cycle) {
            out.push(Heard {
                from: a.from,
                sent_cycle: a.cycle,
                position: a.position,
                message: a.message,
            });
        }
        out
    }

    fn counters(&self) -> Counters {
        *self.shaper.counters()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use config::comms::ProfileName;

    fn u(n: u8) -> Unum {
        Unum::new(n).unwrap()
    }

    #[test]
    fn say_transport_round_trips_through_say_text() {
        let mut a = SayTransport::new(u(7), ShapingConfig::profile(ProfileName::Rcss));
        let mut b = SayTransport::new(u(8), ShapingConfig::profile(ProfileName::Rcss));
        let ctx = SendContext {
            cycle: 1500,
            play_mode: PlayMode::PlayOn,
            position: Some((0.0, 0.0)),
        };
        let msg = TeamMessage::Pass {
            receiver: u(8),
            target: (10.0, -5.0),
            cycle: 1500,
        };
        assert_eq!(a.publish(&msg, &ctx).unwrap(), Outcome::Sent);
        let text = a.poll_say().unwrap();
        assert!(text.len() <= 10);
        assert!(a.poll_say().is_none());
        b.handle_hear(1501, u(7), &text, None);
        // rcss latency: one cycle after sending.
        let heard = b.receive(1501);
        assert_eq!(heard.len(), 1);
        assert_eq!(heard[0].from, Sender::Player(u(7)));
        assert_eq!(heard[0].message, msg);
        b.handle_hear(1502, u(7), "garbage!!", None);
        assert_eq!(b.counters().receive_dropped.decode_error, 1);
        assert_eq!(b.counters().delivered, 1);
    }

    #[test]
    fn one_say_per_cycle() {
        let mut a = SayTransport::new(u(7), ShapingConfig::profile(ProfileName::Full));
        let ctx = SendContext {
            cycle: 10,
            play_mode: PlayMode::PlayOn,
            position: None,
        };
        let m = |c| TeamMessage::Mark {
            marker: u(2),
            opponent: u(c),
            cycle: 10,
        };
        a.publish(&m(1), &ctx).unwrap();
        a.publish(&m(2), &ctx).unwrap();
        let said = a.poll_say().unwrap();
        assert_eq!(SayCodec::decode(&said).unwrap(), m(2));
        assert_eq!(a.counters().sent, 1);
        assert_eq!(a.counters().send_dropped.rate, 1);
    }
}
