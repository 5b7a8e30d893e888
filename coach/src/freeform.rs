//! Rule-compliant coaching: formation switches as rcssserver freeform messages, and the
//! server's limits on when the online coach may say them.
//!
//! # The text format
//!
//! A switch is one freeform message, `(say (freeform "TEXT"))`, with
//!
//! ```text
//! lr/f/<formation>/<effective cycle>/<agreement version>
//! ```
//!
//! for example `lr/f/2-4-4/3001/default-v1`. The formation and the version are
//! escaped: every byte outside `[A-Za-z0-9._+-]` is written `*XX` (upper-case hex), so
//! the text holds only what rcssserver 19's clang parser takes in a freeform string
//! (`bridge::rules::freeform_text_parses`; it refuses `% : @ =`, so the first format,
//! `lr:f=...@...:v=...`, drew `could_not_parse_say` every time), and `/` stays the
//! separator. Shipped formation names (`4-4-2`) and
//! version ids (`default-v1`) need no escapes, so a switch is about 30 characters, well
//! under `say_coach_msg_size` (128). The player decodes it with [`decode_switch`] from
//! `Heard::OnlineCoach { msg: CoachMsg::Freeform(text), .. }`; anything that is not a
//! switch (another team's coach, a human's message) is an error, never a panic.
//!
//! # When the coach may speak
//!
//! rcssserver 19 (`coach.cpp`, `OnlineCoach::say` and `OnlineCoach::canSendFreeform`)
//! accepts a freeform message outside `play_on` at any time, and during `play_on` only
//! when the time since play last went on, `p = time - lastPlayOnStart`, satisfies
//! `p > freeform_wait_period && p % freeform_wait_period < freeform_send_period`
//! (20 cycles in every 600 by default); every freeform message, in play or not, counts
//! against `say_coach_cnt_max` (128). The embedded server (`server/src/percept/freeform.rs`)
//! opens its windows on the absolute clock instead (`time >= 600 && time % 600 < 20`).
//! [`FreeformGate`] allows a message in `play_on` only when both rules do, so the coach is
//! never refused by either server; the server's own refusals are still handled
//! ([`FreeformOutbox::handle_reply`]).

use std::collections::VecDeque;

// The switch codec lives in `bus` (players decode it; they must not depend on the
// coach); it is re-exported here, where the coach encodes with it.
pub use bus::freeform::{
    FreeformError, PREFIX, SAY_COACH_MSG_SIZE, decode_switch, encode_switch, encode_switch_within,
};

/// The server parameters that limit freeform messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FreeformLimits {
    /// `freeform_send_period`: cycles of each window during `play_on` (default 20).
    pub send_period: u32,
    /// `freeform_wait_period`: the window period during `play_on` (default 600).
    pub wait_period: u32,
    /// `say_coach_cnt_max`: freeform messages in a game (default 128); `None` means
    /// unlimited (a negative value in rcssserver).
    pub max_count: Option<u32>,
}

impl Default for FreeformLimits {
    fn default() -> Self {
        FreeformLimits {
            send_period: 20,
            wait_period: 600,
            max_count: Some(128),
        }
    }
}

impl FreeformLimits {
    /// The limits in `params`.
    pub fn from_server(params: &bridge::ServerParams) -> Self {
        FreeformLimits {
            send_period: u32::try_from(params.freeform_send_period).unwrap_or(0),
            wait_period: u32::try_from(params.freeform_wait_period).unwrap_or(0),
            max_count: u32::try_from(params.say_coach_cnt_max).ok(),
        }
    }
}

/// Why a freeform message may not be said now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// During `play_on`, outside a window (`cannot_say_freeform_while_playon`).
    WhilePlayOn,
    /// The game's budget is spent (`said_too_many_freeform_messages`).
    TooMany,
}

/// The freeform budget of one online coach.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FreeformGate {
    /// The limits.
    pub limits: FreeformLimits,
    /// Messages the server accepted so far.
    pub said: u32,
}

impl FreeformGate {
    /// A gate with nothing said yet.
    pub fn new(limits: FreeformLimits) -> Self {
        FreeformGate { limits, said: 0 }
    }

    /// May a message be said at `time`? `play_on` is whether the play mode is `play_on`,
    /// `play_on_start` the cycle it last went on (rcssserver's `lastPlayOnStart`).
    pub fn check(
        &self,
        play_on: bool,
        time: u32,
        play_on_start: Option<u32>,
    ) -> Result<(), Refusal> {
        if self.limits.max_count.is_some_and(|m| self.said >= m) {
            return Err(Refusal::TooMany);
        }
        if !play_on {
            return Ok(());
        }
        // The server's own rule, counted from the last play_on start.
        let window = bridge::rules::FreeformWindow {
            send_period: self.limits.send_period,
            wait_period: self.limits.wait_period,
        };
        if window.send_period > 0 && window.is_open_at(time, play_on_start) {
            Ok(())
        } else {
            Err(Refusal::WhilePlayOn)
        }
    }
}

/// What the server said about a freeform message sent earlier.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SayReply {
    /// `(ok say)`.
    Ok,
    /// `(error cannot_say_freeform_while_playon)`.
    WhilePlayOn,
    /// `(error said_too_many_freeform_messages)`.
    TooMany,
    /// Any other error about a say (`could_not_parse_say`, `said_too_long_message`).
    Other,
}

impl SayReply {
    /// Classifies a server reply; `None` if it is not about a say.
    pub fn of(msg: &bridge::ServerMessage) -> Option<SayReply> {
        use bridge::server_msg::{Code, OkReply};
        match msg {
            bridge::ServerMessage::Ok(OkReply::Say) => Some(SayReply::Ok),
            bridge::ServerMessage::Error(c) => match c.as_str() {
                Code::CANNOT_SAY_FREEFORM_WHILE_PLAYON => Some(SayReply::WhilePlayOn),
                Code::SAID_TOO_MANY_FREEFORM_MESSAGES => Some(SayReply::TooMany),
                Code::COULD_NOT_PARSE_SAY | "said_too_long_message" => Some(SayReply::Other),
                _ => None,
            },
            _ => None,
        }
    }
}

/// Freeform messages waiting for a window, and those sent but not yet answered.
///
/// Sans-io: [`FreeformOutbox::poll`] hands out the next text when the gate allows it, the
/// caller sends it, and feeds the server's answer to [`FreeformOutbox::handle_reply`]
/// (rcssserver answers an online coach's commands in order). A refused message goes back
/// to the front of the queue; only the newest switch matters, so [`FreeformOutbox::push`]
/// replaces what is queued.
#[derive(Debug, Clone, Default)]
pub struct FreeformOutbox {
    gate: FreeformGate,
    queued: VecDeque<String>,
    in_flight: VecDeque<String>,
    exhausted: bool,
}

impl FreeformOutbox {
    /// An empty outbox with `limits`.
    pub fn new(limits: FreeformLimits) -> Self {
        FreeformOutbox {
            gate: FreeformGate::new(limits),
            ..FreeformOutbox::default()
        }
    }

    /// Replaces the limits (when `server_param` arrives), keeping the count.
    pub fn set_limits(&mut self, limits: FreeformLimits) {
        self.gate.limits = limits;
    }

    /// Queues `text`, replacing anything still queued (a newer switch supersedes older).
    pub fn push(&mut self, text: String) {
        self.queued.clear();
        self.queued.push_back(text);
    }

    /// The next text to say now, if any and if the gate allows it; it is then in flight.
    pub fn poll(&mut self, play_on: bool, time: u32, play_on_start: Option<u32>) -> Option<String> {
        if self.exhausted || !self.in_flight.is_empty() {
            return None;
        }
        self.gate.check(play_on, time, play_on_start).ok()?;
        let text = self.queued.pop_front()?;
        self.in_flight.push_back(text.clone());
        Some(text)
    }

    /// Feeds the server's answer to the oldest message in flight.
    pub fn handle_reply(&mut self, reply: SayReply) {
        let Some(text) = self.in_flight.pop_front() else {
            return;
        };
        match reply {
            SayReply::Ok => self.gate.said += 1,
            SayReply::WhilePlayOn => {
                if self.queued.is_empty() {
                    self.queued.push_front(text);
                }
            }
            SayReply::TooMany => {
                self.exhausted = true;
                tracing::warn!("the server allows no more freeform messages this game");
            }
            SayReply::Other => tracing::warn!(text, "the server refused a freeform message"),
        }
    }

    /// Messages the server accepted.
    pub fn said(&self) -> u32 {
        self.gate.said
    }

    /// Whether anything waits to be said.
    pub fn is_empty(&self) -> bool {
        self.queued.is_empty() && self.in_flight.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use config::FormationSwitch;
    use proptest::prelude::*;

    /// The bytes the codec writes unescaped.
    fn plain(b: u8) -> bool {
        b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'+' | b'-')
    }

    fn sw(f: &str, c: u32, v: &str) -> FormationSwitch {
        FormationSwitch {
            formation: f.to_owned(),
            effective_cycle: c,
            agreement_version: v.to_owned(),
        }
    }

    #[test]
    fn the_documented_example() {
        let text = encode_switch(&sw("2-4-4", 3001, "default-v1")).unwrap();
        assert_eq!(text, "lr/f/2-4-4/3001/default-v1");
        assert!(bridge::rules::freeform_text_parses(&text));
        assert_eq!(
            decode_switch(&text).unwrap(),
            sw("2-4-4", 3001, "default-v1")
        );
    }

    #[test]
    fn separators_and_quotes_are_escaped() {
        let text = encode_switch(&sw("a@b:v=\"x\" (y)", 7, "v 1%")).unwrap();
        assert_eq!(text, "lr/f/a*40b*3Av*3D*22x*22*20*28y*29/7/v*201*25");
        assert!(bridge::rules::freeform_text_parses(&text));
        assert_eq!(
            decode_switch(&text).unwrap(),
            sw("a@b:v=\"x\" (y)", 7, "v 1%")
        );
    }

    #[test]
    fn other_texts_are_errors() {
        assert_eq!(decode_switch("hello team"), Err(FreeformError::NotOurs));
        for bad in [
            "lr/",
            "lr/f/4-4-2",
            "lr/f/4-4-2//x",
            "lr/f/4-4-2/-1/x",
            "lr/f/4-4-2/01/x",
            "lr/f/4-4-2/99999999999/x",
            "lr/f/4-4-2/1/",
            "lr/f//1/x",
            "lr/f/4 4/1/x",
            "lr/f/*4/1/x",
            "lr/f/*zz/1/x",
            "lr/f/*FF/1/x",
            "lr/f/4-4-2/1/x/y",
            "lr:f=4-4-2@1:v=x",
        ] {
            assert!(decode_switch(bad).is_err(), "{bad:?} decoded");
        }
    }

    #[test]
    fn too_long_is_refused() {
        let long = "x".repeat(200);
        assert!(matches!(
            encode_switch(&sw(&long, 1, "v")),
            Err(FreeformError::TooLong { .. })
        ));
        assert_eq!(
            encode_switch(&sw("", 1, "v")),
            Err(FreeformError::Empty("formation"))
        );
    }

    proptest! {
        #[test]
        fn round_trips(f in "\\PC{1,20}", c in any::<u32>(), v in "\\PC{1,20}") {
            let s = sw(&f, c, &v);
            match encode_switch(&s) {
                Ok(text) => {
                    prop_assert!(text.len() <= SAY_COACH_MSG_SIZE);
                    prop_assert!(text.bytes().all(|b| plain(b) || b"*/".contains(&b)));
                    prop_assert!(bridge::rules::freeform_text_parses(&text));
                    prop_assert_eq!(decode_switch(&text), Ok(s));
                }
                Err(FreeformError::TooLong { len, .. }) => prop_assert!(len > SAY_COACH_MSG_SIZE),
                Err(e) => prop_assert!(false, "unexpected {e}"),
            }
        }

        #[test]
        fn decoding_never_panics(text in "\\PC{0,60}") {
            let _ = decode_switch(&text);
            let with_prefix = format!("lr/f/{text}");
            let _ = decode_switch(&with_prefix);
        }

        #[test]
        fn decoded_texts_re_encode_identically(text in "lr/f/[a-z0-9*-]{1,8}/[0-9]{1,5}/[a-zA-Z0-9*.-]{1,8}") {
            if let Ok(s) = decode_switch(&text) {
                // Escapes of plain characters decode but are not canonical; re-encoding
                // gives the canonical text, which decodes to the same switch.
                let again = encode_switch(&s).unwrap();
                prop_assert_eq!(decode_switch(&again), Ok(s));
            }
        }
    }

    #[test]
    fn windows_follow_the_server_s_rule() {
        let g = FreeformGate::new(FreeformLimits::default());
        // Outside play_on: always.
        assert_eq!(g.check(false, 13, None), Ok(()));
        // The teams fixture: refused at cycle 13 of play_on.
        assert_eq!(g.check(true, 13, Some(5)), Err(Refusal::WhilePlayOn));
        // Play on since 0: open at p = 601..=619 (p > 600), then 1200..=1219, ...
        assert_eq!(g.check(true, 600, Some(0)), Err(Refusal::WhilePlayOn));
        assert_eq!(g.check(true, 601, Some(0)), Ok(()));
        assert_eq!(g.check(true, 619, Some(0)), Ok(()));
        assert_eq!(g.check(true, 620, Some(0)), Err(Refusal::WhilePlayOn));
        assert_eq!(g.check(true, 1205, Some(0)), Ok(()));
        // Counted from the last play_on start (500 here), not from the kick-off.
        assert_eq!(g.check(true, 610, Some(500)), Err(Refusal::WhilePlayOn));
        assert_eq!(g.check(true, 1110, Some(500)), Ok(()));
        assert_eq!(g.check(true, 1210, Some(500)), Err(Refusal::WhilePlayOn));
        assert_eq!(g.check(true, 1210, Some(600)), Ok(()));
        assert_eq!(g.check(true, 1810, Some(0)), Ok(()));
        // Unknown start: never during play.
        assert_eq!(g.check(true, 1810, None), Err(Refusal::WhilePlayOn));
    }

    #[test]
    fn the_count_limit_holds_everywhere() {
        let mut g = FreeformGate::new(FreeformLimits {
            max_count: Some(2),
            ..FreeformLimits::default()
        });
        g.said = 2;
        assert_eq!(g.check(false, 0, None), Err(Refusal::TooMany));
        let unlimited = FreeformGate {
            limits: FreeformLimits {
                max_count: None,
                ..FreeformLimits::default()
            },
            said: 1_000_000,
        };
        assert_eq!(unlimited.check(false, 0, None), Ok(()));
    }

    #[test]
    fn the_outbox_waits_retries_and_stops() {
        let mut o = FreeformOutbox::new(FreeformLimits {
            max_count: Some(2),
            ..FreeformLimits::default()
        });
        o.push("lr/f/a/1/x".into());
        o.push("lr/f/b/2/x".into());
        // During play, outside a window: nothing.
        assert_eq!(o.poll(true, 50, Some(0)), None);
        // At a stoppage: the newest only.
        assert_eq!(o.poll(false, 60, Some(0)).as_deref(), Some("lr/f/b/2/x"));
        // One in flight at a time (replies come in order).
        o.push("lr/f/c/3/x".into());
        assert_eq!(o.poll(false, 60, Some(0)), None);
        // The server disagreed about the window: the message waits again... but a newer
        // one is queued, which supersedes it.
        o.handle_reply(SayReply::WhilePlayOn);
        assert_eq!(o.poll(false, 61, Some(0)).as_deref(), Some("lr/f/c/3/x"));
        o.handle_reply(SayReply::Ok);
        assert_eq!(o.said(), 1);
        assert!(o.is_empty());
        o.push("lr/f/d/4/x".into());
        assert_eq!(o.poll(false, 70, None).as_deref(), Some("lr/f/d/4/x"));
        o.handle_reply(SayReply::WhilePlayOn);
        assert_eq!(o.poll(false, 71, None).as_deref(), Some("lr/f/d/4/x"));
        o.handle_reply(SayReply::Ok);
        assert_eq!(o.said(), 2);
        // The budget (2) is spent.
        o.push("lr/f/e/5/x".into());
        assert_eq!(o.poll(false, 80, None), None);
    }

    #[test]
    fn server_replies_are_classified() {
        use bridge::ServerMessage;
        use bridge::server_msg::{Code, OkReply};
        assert_eq!(
            SayReply::of(&ServerMessage::Ok(OkReply::Say)),
            Some(SayReply::Ok)
        );
        assert_eq!(
            SayReply::of(&ServerMessage::Error(Code::new(
                "cannot_say_freeform_while_playon"
            ))),
            Some(SayReply::WhilePlayOn)
        );
        assert_eq!(
            SayReply::of(&ServerMessage::Error(Code::new(
                "said_too_many_freeform_messages"
            ))),
            Some(SayReply::TooMany)
        );
        assert_eq!(SayReply::of(&ServerMessage::Think), None);
    }
}
