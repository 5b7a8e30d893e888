//! rcssserver rules that more than one side must apply the same way: the server that
//! enforces them, the client that plans around them, the bus shaping that imitates
//! them.

use crate::params::ServerParams;

/// The online coach's freeform window (rcssserver `OnlineCoach::canSendFreeform`,
/// `coach.cpp`). Outside play_on the coach may always speak. During play_on, with
/// `p` the cycles since play_on last started (`Stadium::lastPlayOnStart`), only when
/// `p > wait_period && p % wait_period < send_period`: by default cycles 601-619,
/// 1200-1219, ... of each stretch of play.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FreeformWindow {
    /// `freeform_send_period`, cycles (default 20).
    pub send_period: u32,
    /// `freeform_wait_period`, cycles (default 600).
    pub wait_period: u32,
}

impl FreeformWindow {
    /// rcssserver's defaults: 20 cycles in every 600.
    pub const RCSS: FreeformWindow = FreeformWindow {
        send_period: 20,
        wait_period: 600,
    };

    /// The window of `params` (negative periods count as 0).
    pub fn from_params(params: &ServerParams) -> FreeformWindow {
        FreeformWindow {
            send_period: u32::try_from(params.freeform_send_period).unwrap_or(0),
            wait_period: u32::try_from(params.freeform_wait_period).unwrap_or(0),
        }
    }

    /// May the coach speak `since_play_on` cycles after play_on started? A zero
    /// `wait_period` keeps the window shut (rcssserver would divide by zero).
    pub fn is_open(self, since_play_on: u32) -> bool {
        match since_play_on.checked_rem(self.wait_period) {
            None => false,
            Some(r) => since_play_on > self.wait_period && r < self.send_period,
        }
    }

    /// The same, from the time and the cycle play_on last started; `None` (a coach
    /// that joined during play and never saw it start) counts as "just started", the
    /// cautious guess.
    pub fn is_open_at(self, time: u32, play_on_start: Option<u32>) -> bool {
        self.is_open(time.saturating_sub(play_on_start.unwrap_or(time)))
    }
}

/// Whether rcssserver 19 parses `text` as the body of an online coach's
/// `(say (freeform "TEXT"))`, or answers `(error could_not_parse_say)`. Its clang
/// lexer takes a freeform string of letters, digits, the space and `( ) * + - . / < > ?
/// _`, and nothing else; nor an empty one. Measured on rcssserver 19.0.0 with every
/// printable ASCII character between two letters (2026-12-17): `! # $ % & ' , : ; = @ [
/// \ ] ^ ` { | } ~` are refused.
pub fn freeform_text_parses(text: &str) -> bool {
    !text.is_empty()
        && text.bytes().all(|b| {
            b.is_ascii_alphanumeric()
                || matches!(
                    b,
                    b' ' | b'('
                        | b')'
                        | b'*'
                        | b'+'
                        | b'-'
                        | b'.'
                        | b'/'
                        | b'<'
                        | b'>'
                        | b'?'
                        | b'_'
                )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn freeform_texts_parse_as_rcssserver_19_measured() {
        assert!(freeform_text_parses("hello"));
        assert!(freeform_text_parses("lr/f/2-4-4/3001/default-v1"));
        assert!(freeform_text_parses("a (b) *c+d-e.f/g<h>i?j_k 09"));
        assert!(!freeform_text_parses(""));
        for bad in "!#$%&',:;=@[\\]^`{|}~\"".chars() {
            assert!(!freeform_text_parses(&format!("a{bad}b")), "{bad:?}");
        }
        // What lockerroom said before 2026-12-17, refused by rcssserver every time.
        assert!(!freeform_text_parses("lr:f=4-4-2@0:v=default-v1"));
    }

    #[test]
    fn the_window_opens_after_each_wait_period_of_play() {
        let w = FreeformWindow::RCSS;
        assert!(!w.is_open(0));
        assert!(!w.is_open(13));
        assert!(!w.is_open(600), "p must exceed the wait period");
        assert!(w.is_open(601));
        assert!(w.is_open(619));
        assert!(!w.is_open(620));
        assert!(w.is_open(1200));
        assert!(!w.is_open(1220));
        // Counted from the last play_on start, not from the kick-off.
        assert!(w.is_open_at(1650, Some(1040)));
        assert!(w.is_open_at(650, Some(40)));
        assert!(
            !w.is_open_at(639, Some(40)),
            "600 cycles of play are not over yet"
        );
        assert!(!w.is_open_at(700, None));
        let shut = FreeformWindow {
            send_period: 20,
            wait_period: 0,
        };
        assert!(!shut.is_open(5000));
    }
}
