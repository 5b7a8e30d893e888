//! The text log's lines (`.rcl`), as `Logger::writeTextLog` writes them:
//! `TIME,STOPPAGE<TAB>MESSAGE`, where a received datagram is `Recv SENDER: TEXT`
//! (`writePlayerLog`: `TEAM_UNUM`; `writeCoachLog`: `Coach` for the trainer;
//! `writeOnlineCoachLog`: `TEAM_Coach`) and a referee announcement is
//! `(referee MSG)` (`writeRefereeAudio`). Pure.

use bridge::error::latin1;
use bridge::types::RefereeMsg;

pub use crate::net::engine::Sender;

/// The datagram's text as rcssserver logs it: up to the first NUL, latin-1.
pub fn datagram_text(data: &[u8]) -> String {
    let end = memchr_nul(data);
    latin1(&data[..end])
}

fn memchr_nul(data: &[u8]) -> usize {
    data.iter().position(|&b| b == 0).unwrap_or(data.len())
}

/// `Recv SENDER: TEXT`.
pub fn recv(sender: Sender, text: &str) -> String {
    match sender {
        Sender::Player { team, unum } => format!("Recv {team}_{unum}: {text}"),
        Sender::Trainer => format!("Recv Coach: {text}"),
        Sender::OnlineCoach { team } => format!("Recv {team}_Coach: {text}"),
    }
}

/// `(referee MSG)`.
pub fn referee(msg: &RefereeMsg) -> String {
    let mut out = b"(referee ".to_vec();
    msg.write(&mut out);
    out.push(b')');
    latin1(&out)
}

/// One line: `TIME,STOPPAGE\tMESSAGE\n`.
pub fn line(time: u32, stoppage: u32, message: &str, out: &mut Vec<u8>) {
    out.extend_from_slice(format!("{time},{stoppage}\t").as_bytes());
    bridge::error::to_latin1(message, out);
    out.push(b'\n');
}
