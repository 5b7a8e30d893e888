//! The team key and message authentication.
//!
//! Every envelope carries an HMAC-SHA256 tag over all the bytes before it (RFC 2104 with
//! FIPS 180-4 SHA-256, via RustCrypto `hmac` and `sha2`). Only holders of the team key
//! can make a tag that verifies, so an opponent on the same zenoh network can neither
//! inject an agreement or a formation switch nor alter one in flight. The key is loaded
//! from an environment variable or a file, never from the agreement (which is published
//! on the bus and may be checked into a repository).
//!
//! Authentication does not stop an eavesdropper from re-sending a recorded message; that
//! is what [`crate::replay`] is for.

use std::fmt;
use std::path::Path;

use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

use crate::error::BusError;

/// Length of the tag appended to every envelope.
pub const TAG_LEN: usize = 32;

/// The environment variable read by default for the team key.
pub const DEFAULT_KEY_ENV: &str = "LOCKERROOM_TEAM_KEY";

type HmacSha256 = Hmac<Sha256>;

/// A team's shared secret, ready to sign and verify.
///
/// The HMAC state after absorbing the key is kept and cloned per message, so the key's
/// two padded blocks are hashed once, not once per message.
#[derive(Clone)]
pub struct TeamKey {
    mac: HmacSha256,
}

impl TeamKey {
    /// The shortest key accepted, in bytes. 16 bytes (128 bits) is the usual floor for a
    /// MAC key; anything shorter is more likely a typo than a secret.
    pub const MIN_LEN: usize = 16;

    /// A key from raw bytes (at least [`TeamKey::MIN_LEN`]).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, BusError> {
        if bytes.len() < Self::MIN_LEN {
            return Err(BusError::Key(format!(
                "the key has {} bytes; at least {} are needed",
                bytes.len(),
                Self::MIN_LEN
            )));
        }
        let mac = HmacSha256::new_from_slice(bytes)
            .map_err(|e| BusError::Key(format!("HMAC rejected the key: {e}")))?;
        Ok(TeamKey { mac })
    }

    /// The key in environment variable `var` (its text, surrounding whitespace trimmed).
    pub fn from_env(var: &str) -> Result<Self, BusError> {
        match std::env::var(var) {
            Ok(v) => Self::from_bytes(v.trim().as_bytes())
                .map_err(|e| BusError::Key(format!("environment variable {var}: {e}"))),
            Err(std::env::VarError::NotPresent) => Err(BusError::Key(format!(
                "environment variable {var} is not set (use --team-key-env or --team-key-file)"
            ))),
            Err(std::env::VarError::NotUnicode(_)) => Err(BusError::Key(format!(
                "environment variable {var} is not valid UTF-8"
            ))),
        }
    }

    /// The key in file `path` (its bytes, trailing whitespace and newlines trimmed).
    pub fn from_file(path: &Path) -> Result<Self, BusError> {
        let bytes = std::fs::read(path).map_err(|source| BusError::KeyFile {
            path: path.to_owned(),
            source,
        })?;
        let end = bytes
            .iter()
            .rposition(|b| !b.is_ascii_whitespace())
            .map_or(0, |i| i + 1);
        Self::from_bytes(&bytes[..end])
            .map_err(|e| BusError::Key(format!("file {}: {e}", path.display())))
    }

    /// The tag of `data`.
    pub fn tag(&self, data: &[u8]) -> [u8; TAG_LEN] {
        let mut mac = self.mac.clone();
        mac.update(data);
        mac.finalize().into_bytes().into()
    }

    /// Whether `tag` is the tag of `data`, compared in constant time.
    pub fn verify(&self, data: &[u8], tag: &[u8]) -> bool {
        let mut mac = self.mac.clone();
        mac.update(data);
        mac.verify_slice(tag).is_ok()
    }
}

impl fmt::Debug for TeamKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("TeamKey(<redacted>)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_keys_are_refused() {
        assert!(TeamKey::from_bytes(b"short").is_err());
        assert!(TeamKey::from_bytes(b"0123456789abcdef").is_ok());
    }

    #[test]
    fn tags_verify_only_with_the_same_key_and_data() {
        let a = TeamKey::from_bytes(b"team-a-secret-key-0001").unwrap();
        let b = TeamKey::from_bytes(b"team-b-secret-key-0002").unwrap();
        let t = a.tag(b"hello");
        assert!(a.verify(b"hello", &t));
        assert!(!a.verify(b"hellp", &t));
        assert!(!b.verify(b"hello", &t));
        assert!(!a.verify(b"hello", &t[..31]));
    }

    #[test]
    fn key_file_is_trimmed() {
        let dir = std::env::temp_dir().join(format!("bus-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("key");
        std::fs::write(&p, "0123456789abcdef\n").unwrap();
        let from_file = TeamKey::from_file(&p).unwrap();
        let direct = TeamKey::from_bytes(b"0123456789abcdef").unwrap();
        assert_eq!(from_file.tag(b"x"), direct.tag(b"x"));
        assert!(TeamKey::from_file(&dir.join("missing")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn debug_does_not_print_the_key() {
        let k = TeamKey::from_bytes(b"0123456789abcdef").unwrap();
        assert_eq!(format!("{k:?}"), "TeamKey(<redacted>)");
    }
}
