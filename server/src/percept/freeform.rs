//! The online coach's freeform budget (rcssserver `coach.cpp`, `OnlineCoach::say`).
//!
//! Freeform messages are allowed outside `play_on` at any time, and during `play_on`
//! only inside rcssserver's window ([`bridge::rules::FreeformWindow`]: more than
//! `freeform_wait_period` cycles after play_on last started, for `freeform_send_period`
//! cycles in every `freeform_wait_period`; the teams fixture shows a refusal at cycle
//! 13); at most `say_coach_cnt_max` (128) of them in a game. The replies are
//! `(error cannot_say_freeform_while_playon)` and `(error said_too_many_freeform_messages)`.

use bridge::rules::FreeformWindow;

/// Why a freeform message was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    WhilePlayOn,
    TooMany,
}

impl Refusal {
    /// rcssserver's error string.
    pub fn code(self) -> &'static str {
        match self {
            Refusal::WhilePlayOn => "cannot_say_freeform_while_playon",
            Refusal::TooMany => "said_too_many_freeform_messages",
        }
    }
}

/// Per-coach counter.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Budget {
    pub said: u32,
}

/// The parameters involved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    pub send_period: i32,
    pub wait_period: i32,
    pub max_count: i32,
}

impl Budget {
    /// May the coach say a freeform message now, `since_play_on` cycles after play_on
    /// last started (`None`: not in play_on)? Charges the budget when it may.
    pub fn try_say(&mut self, limits: &Limits, since_play_on: Option<u32>) -> Result<(), Refusal> {
        if let Some(p) = since_play_on {
            let window = FreeformWindow {
                send_period: u32::try_from(limits.send_period).unwrap_or(0),
                wait_period: u32::try_from(limits.wait_period).unwrap_or(0),
            };
            if !window.is_open(p) {
                return Err(Refusal::WhilePlayOn);
            }
        }
        if limits.max_count >= 0 && self.said >= limits.max_count as u32 {
            return Err(Refusal::TooMany);
        }
        self.said += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_and_count() {
        let l = Limits {
            send_period: 20,
            wait_period: 600,
            max_count: 2,
        };
        let mut b = Budget::default();
        assert_eq!(b.try_say(&l, Some(13)), Err(Refusal::WhilePlayOn));
        assert_eq!(b.try_say(&l, None), Ok(()));
        assert_eq!(b.try_say(&l, Some(620)), Err(Refusal::WhilePlayOn));
        assert_eq!(b.try_say(&l, Some(600)), Err(Refusal::WhilePlayOn));
        assert_eq!(b.try_say(&l, Some(610)), Ok(()));
        assert_eq!(b.try_say(&l, None), Err(Refusal::TooMany));
        assert_eq!(Refusal::TooMany.code(), "said_too_many_freeform_messages");
    }
}
