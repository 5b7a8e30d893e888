//! `bridge`: the rcssserver wire protocol, in both directions.
//!
//! A sans-io codec (no sockets, no clock) in the style of quinn-proto, plus a thin tokio
//! shell in [`connection`]. The embedded server uses the same types as the players, so
//! every message can be both decoded and encoded.
//!
//! Module map:
//! - `lex` (private), the zero-copy S-expression cursor every decoder is built on.
//! - [`num`], numbers as rcssserver reads (`strtod`) and writes (`%g`, 6 digits) them.
//! - [`error`], typed decode errors with byte offset and snippet; non-fatal warnings.
//! - [`types`], sides, play modes, referee messages, view modes.
//! - [`field`], landmarks (flags, goals, lines) and their positions.
//! - [`params`], `server_param`, `player_param`, `player_type` structs with rcssserver
//!   19's defaults, conf-file and `server::key=value` parsing.
//! - [`see`], `see`, `see_global` and `look` objects.
//! - [`body`], `sense_body`.
//! - [`fullstate`], `fullstate` (with `fullstate_l/r`).
//! - [`server_msg`], everything the server sends ([`ServerMessage`]).
//! - [`command`], player commands ([`PlayerCommand`]).
//! - [`coach`], trainer and online-coach commands.
//! - [`compress`], per-datagram zlib.
//! - [`rcg`], game logs (`.rcg` v6 text, `ULG6`) and monitor show lines: typed records,
//!   a decoder that reports bad lines and keeps going, byte-exact encoding.
//! - [`rules`], rcssserver rules several sides apply alike (the coach's freeform
//!   window).
//! - [`check`], transcript-against-codec checking (for `lockerroom decode` and tests).
//! - [`transcript`], the `<`/`>` transcript format of the fixtures.
//! - [`connection`], the tokio UDP client (handshake, reply port, synch mode, reconnect).

pub mod body;
pub mod check;
pub mod coach;
pub mod command;
pub mod compress;
pub mod connection;
pub mod error;
pub mod field;
pub mod fullstate;
mod lex;
pub mod num;
pub mod params;
pub mod rcg;
pub mod rules;
pub mod see;
pub mod server_msg;
pub mod transcript;
pub mod types;

pub use body::SenseBody;
pub use coach::{CoachCommand, CoachSay, TrainerCommand};
pub use command::PlayerCommand;
pub use error::{DecodeError, ErrorKind, Warning};
pub use params::{PlayerParams, PlayerType, ServerParams};
pub use see::{See, SeeGlobal};
pub use server_msg::{Decoded, ServerMessage};
pub use transcript::ClientKind;
pub use types::{PlayMode, RefereeMsg, Side};

/// Any message of any client, in either direction.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyMessage {
    Server(ServerMessage),
    Player(Vec<PlayerCommand>),
    Trainer(Vec<TrainerCommand>),
    Coach(Vec<CoachCommand>),
}

impl AnyMessage {
    /// Decode a datagram given who sent it and to which kind of client it belongs.
    pub fn decode(
        kind: ClientKind,
        from_server: bool,
        datagram: &[u8],
    ) -> Result<Decoded<AnyMessage>, DecodeError> {
        if from_server {
            let d = ServerMessage::decode(datagram)?;
            return Ok(Decoded {
                message: AnyMessage::Server(d.message),
                warnings: d.warnings,
            });
        }
        let (message, warnings) = match kind {
            ClientKind::Player => {
                let d = PlayerCommand::decode_all(datagram)?;
                (AnyMessage::Player(d.message), d.warnings)
            }
            ClientKind::Trainer => {
                let d = TrainerCommand::decode_all(datagram)?;
                (AnyMessage::Trainer(d.message), d.warnings)
            }
            ClientKind::OnlineCoach => {
                let d = CoachCommand::decode_all(datagram)?;
                (AnyMessage::Coach(d.message), d.warnings)
            }
        };
        Ok(Decoded { message, warnings })
    }

    /// Encode back to wire text (without the trailing NUL).
    pub fn encode(&self, out: &mut Vec<u8>) {
        match self {
            AnyMessage::Server(m) => m.encode(out),
            AnyMessage::Player(v) => v.iter().for_each(|c| c.encode(out)),
            AnyMessage::Trainer(v) => v.iter().for_each(|c| c.encode(out)),
            AnyMessage::Coach(v) => v.iter().for_each(|c| c.encode(out)),
        }
    }
}
