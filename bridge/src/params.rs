//! rcssserver's parameter sets: `server_param`, `player_param` and `player_type`.
//!
//! One plain struct per set, with rcssserver 19's defaults (its `server.conf` and
//! `player.conf`), so that the embedded server, the conf-file reader, the command-line
//! `server::key=value` syntax and the wire messages all share one definition. The field
//! table is generated (`scripts/gen_params.py`) from the real server's files; each entry
//! carries the protocol version from which clients receive it (a v15 client gets 189
//! `server_param` keys, a v19 client 200).

use serde::{Deserialize, Serialize};

use crate::error::{latin1, to_latin1};
use crate::num;

/// A parameter value that can be read from rcssserver text and written back.
pub trait ParamValue: Sized {
    /// Read from message text (`0.94`, `1`, `"./"`), conf text (`true`, `'./'`) or a
    /// command-line value.
    fn parse_text(text: &[u8]) -> Option<Self>;
    /// Write as rcssserver writes it in a parameter message.
    fn write_msg(&self, out: &mut Vec<u8>);
}

impl ParamValue for f64 {
    fn parse_text(text: &[u8]) -> Option<Self> {
        num::parse_f64(text)
    }
    fn write_msg(&self, out: &mut Vec<u8>) {
        num::write_g6(out, *self)
    }
}

impl ParamValue for i32 {
    fn parse_text(text: &[u8]) -> Option<Self> {
        match num::parse_i64(text) {
            Some(v) => i32::try_from(v).ok(),
            // rcssserver's conf parser also takes a double for an int parameter and
            // truncates it.
            None => num::parse_f64(text)
                .filter(|v| v.abs() < 2.1e9)
                .map(|v| v as i32),
        }
    }
    fn write_msg(&self, out: &mut Vec<u8>) {
        num::write_int(out, i64::from(*self))
    }
}

impl ParamValue for bool {
    fn parse_text(text: &[u8]) -> Option<Self> {
        match text {
            b"1" | b"true" | b"on" | b"yes" => Some(true),
            b"0" | b"false" | b"off" | b"no" => Some(false),
            _ => None,
        }
    }
    fn write_msg(&self, out: &mut Vec<u8>) {
        out.push(if *self { b'1' } else { b'0' })
    }
}

impl ParamValue for String {
    fn parse_text(text: &[u8]) -> Option<Self> {
        let t = match text {
            [b'"', inner @ .., b'"'] | [b'\'', inner @ .., b'\''] => inner,
            other => other,
        };
        Some(latin1(t))
    }
    fn write_msg(&self, out: &mut Vec<u8>) {
        out.push(b'"');
        to_latin1(self, out);
        out.push(b'"');
    }
}

/// A parameter that could not be set.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParamError {
    #[error("unknown parameter `{0}`")]
    Unknown(String),
    #[error("bad value `{value}` for parameter `{key}`")]
    BadValue { key: String, value: String },
}

macro_rules! param_struct {
    (
        $(#[$meta:meta])* $struct:ident, $prefix:literal;
        $( $name:ident : $ty:ty = $default:expr, $ver:literal; )*
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(default)]
        pub struct $struct {
            $(
                #[doc = concat!("`", $prefix, "::", stringify!($name), "`; rcssserver 19 default `",
                                stringify!($default), "`; sent to clients of protocol ", stringify!($ver), "+.")]
                pub $name: $ty,
            )*
        }

        impl Default for $struct {
            fn default() -> Self {
                $struct { $( $name: $default.into(), )* }
            }
        }

        impl $struct {
            /// Every key with the protocol version from which it is sent, in message order.
            pub const KEYS: &'static [(&'static str, u32)] = &[ $( (stringify!($name), $ver), )* ];

            /// Set one parameter from text. Unknown keys and bad values are errors.
            pub fn set_text(&mut self, key: &str, value: &[u8]) -> Result<(), ParamError> {
                match key {
                    $( stringify!($name) => {
                        self.$name = <$ty as ParamValue>::parse_text(value).ok_or_else(|| ParamError::BadValue {
                            key: key.to_string(),
                            value: latin1(value),
                        })?;
                        Ok(())
                    } )*
                    _ => Err(ParamError::Unknown(key.to_string())),
                }
            }

            /// The value of one parameter as message text.
            pub fn get_text(&self, key: &str) -> Option<String> {
                let mut out = Vec::new();
                match key {
                    $( stringify!($name) => ParamValue::write_msg(&self.$name, &mut out), )*
                    _ => return None,
                }
                Some(latin1(&out))
            }

            /// Write the `(key value)` list a client of `version` receives.
            pub fn write_fields(&self, out: &mut Vec<u8>, version: u32) {
                $(
                    if $ver <= version {
                        out.push(b'(');
                        out.extend_from_slice(stringify!($name).as_bytes());
                        out.push(b' ');
                        ParamValue::write_msg(&self.$name, out);
                        out.push(b')');
                    }
                )*
            }
        }
    };
}

macro_rules! server_params_table {
    ($($body:tt)*) => {
        param_struct! {
            /// rcssserver's `server::` parameters (the `server_param` message).
            ServerParams, "server"; $($body)*
        }
    };
}

macro_rules! player_params_table {
    ($($body:tt)*) => {
        param_struct! {
            /// rcssserver's `player::` parameters (the `player_param` message): the
            /// ranges heterogeneous player types are drawn from.
            PlayerParams, "player"; $($body)*
        }
    };
}

macro_rules! player_type_table {
    ($( $name:ident : $ty:ty = $default:expr, $ver:literal; )*) => {
        param_struct! {
            /// The traits of one heterogeneous player type, without its id (the
            /// `player_type` message carries `(id N)` first). Defaults are type 0's.
            PlayerTypeTraits, "player_type"; $( $name : $ty = $default, $ver; )*
        }
    };
}

include!("params_table.rs");

/// One heterogeneous player type: its id and traits (`(player_type (id N) ...)`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct PlayerType {
    pub id: i32,
    pub traits: PlayerTypeTraits,
}

/// rcssserver's seconds-to-cycles rule (`ServerParam::halfTime()` and friends):
/// `seconds * 1000 / simulator_step`, truncated. The one conversion every crate uses.
pub fn secs_to_cycles(secs: i32, simulator_step_ms: i32) -> i32 {
    let v = i64::from(secs) * 1000 / i64::from(simulator_step_ms.max(1));
    v.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
}

impl ServerParams {
    /// `half_time` in cycles (300 s at 100 ms a step: 3000); 0 for a negative one.
    pub fn half_time_cycles(&self) -> u32 {
        u32::try_from(secs_to_cycles(self.half_time, self.simulator_step)).unwrap_or(0)
    }

    /// Sets `half_time` (seconds, as rcssserver keeps it) from a length in cycles. The
    /// seconds are whole, so only multiples of `1000 / simulator_step` cycles can be
    /// asked for; anything else is refused rather than silently shortened.
    pub fn set_half_time_cycles(&mut self, cycles: u32) -> Result<(), String> {
        let step = i64::from(self.simulator_step.max(1));
        let ms = i64::from(cycles) * step;
        if ms % 1000 != 0 {
            let unit = 1000 / step.clamp(1, 1000);
            return Err(format!(
                "{cycles} cycles is not a whole number of seconds (rcssserver's half_time \
                 is in seconds; at simulator_step {step} ms use a multiple of {unit} cycles)"
            ));
        }
        self.half_time = i32::try_from(ms / 1000)
            .map_err(|_| format!("{cycles} cycles is too long for half_time"))?;
        Ok(())
    }

    /// Apply `key=value` settings in rcssserver's own syntax (`server::half_time=10`,
    /// `player::pt_max=1`; the `server::` prefix may be omitted).
    pub fn apply_assignment(
        &mut self,
        player: &mut PlayerParams,
        assignment: &str,
    ) -> Result<(), ParamError> {
        let (key, value) = assignment
            .split_once('=')
            .ok_or_else(|| ParamError::BadValue {
                key: assignment.to_string(),
                value: String::new(),
            })?;
        let key = key.trim();
        let value = value.trim();
        if let Some(k) = key.strip_prefix("player::") {
            player.set_text(k, value.as_bytes())
        } else {
            let k = key.strip_prefix("server::").unwrap_or(key);
            self.set_text(k, value.as_bytes())
        }
    }
}

/// An error in an rcssserver-format conf file, with its line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}: {error}")]
pub struct ConfError {
    pub file: String,
    pub line: usize,
    pub error: ParamError,
}

/// Read an rcssserver-format conf file (`server::key = value` lines, `#` and `/* */`
/// comments) into the parameter sets. Every bad line is reported; the good ones apply.
pub fn apply_conf_text(
    file: &str,
    text: &str,
    server: &mut ServerParams,
    player: &mut PlayerParams,
) -> Vec<ConfError> {
    let mut errors = Vec::new();
    let mut in_comment = false;
    for (i, raw) in text.lines().enumerate() {
        let mut line = raw.trim();
        if in_comment {
            match line.find("*/") {
                Some(end) => {
                    in_comment = false;
                    line = line[end + 2..].trim();
                }
                None => continue,
            }
        }
        if let Some(start) = line.find("/*") {
            match line[start..].find("*/") {
                Some(_) => line = line[..start].trim(),
                None => {
                    in_comment = true;
                    line = line[..start].trim();
                }
            }
        }
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let Some((key, value)) = line.split_once('=') else {
            errors.push(ConfError {
                file: file.to_string(),
                line: i + 1,
                error: ParamError::BadValue {
                    key: line.to_string(),
                    value: String::new(),
                },
            });
            continue;
        };
        let key = key.trim();
        // `version` lines name the server version that wrote the file.
        if key.ends_with("::version") {
            continue;
        }
        let assignment = format!("{key}={}", value.trim());
        if let Err(error) = server.apply_assignment(player, &assignment) {
            errors.push(ConfError {
                file: file.to_string(),
                line: i + 1,
                error,
            });
        }
    }
    errors
}
