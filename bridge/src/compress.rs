//! `(compression N)`: every datagram, in both directions, is its own zlib stream.
//!
//! rcssserver deflates each message with a zlib header and `Z_SYNC_FLUSH`, resetting
//! the stream per message, so a datagram starts with 0x78 and has no final block.
//! Levels 1-9 switch it on; -1 off (the reply to `(compression -1)` is still
//! compressed; the reply to `(compression N)` is not).

use flate2::{Compress, Compression, Decompress, FlushCompress, FlushDecompress, Status};

use crate::error::{DecodeError, ErrorKind};

/// Largest message we will inflate (rcssserver's own buffers are 8 KiB; a full
/// `server_param` is about 6 KiB).
pub const MAX_INFLATED: usize = 64 * 1024;

/// Inflate one datagram.
pub fn inflate(datagram: &[u8]) -> Result<Vec<u8>, DecodeError> {
    let mut d = Decompress::new(true);
    let mut out = Vec::with_capacity(datagram.len() * 4 + 64);
    loop {
        let in_before = d.total_in() as usize;
        if out.capacity() - out.len() < 256 {
            if out.len() >= MAX_INFLATED {
                return Err(DecodeError::at(
                    datagram,
                    in_before,
                    ErrorKind::Compression("inflated message too large".into()),
                ));
            }
            out.reserve(out.len().max(1024));
        }
        let status = d
            .decompress_vec(&datagram[in_before..], &mut out, FlushDecompress::Sync)
            .map_err(|e| {
                DecodeError::at(
                    datagram,
                    d.total_in() as usize,
                    ErrorKind::Compression(e.to_string()),
                )
            })?;
        let consumed_all = d.total_in() as usize >= datagram.len();
        match status {
            Status::StreamEnd => break,
            Status::Ok | Status::BufError if consumed_all && out.capacity() > out.len() => break,
            Status::BufError
                if d.total_in() as usize == in_before && out.capacity() > out.len() =>
            {
                return Err(DecodeError::at(
                    datagram,
                    in_before,
                    ErrorKind::Compression("truncated stream".into()),
                ));
            }
            _ => {}
        }
    }
    Ok(out)
}

/// Deflate one datagram as rcssserver does (zlib header, sync flush).
pub fn deflate(message: &[u8], level: u32) -> Vec<u8> {
    let mut c = Compress::new(Compression::new(level.clamp(1, 9)), true);
    let mut out = Vec::with_capacity(message.len() / 2 + 64);
    loop {
        let before = c.total_in() as usize;
        out.reserve(message.len() / 2 + 64);
        // Compression into a Vec cannot fail for valid state; a failure would only
        // leave the output shorter, which the peer reports as a truncated stream.
        if c.compress_vec(&message[before..], &mut out, FlushCompress::Sync)
            .is_err()
        {
            break;
        }
        if c.total_in() as usize >= message.len() && out.capacity() > out.len() {
            break;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_header() {
        let msg = b"(see 0 ((f c) 10 0) ((b) 1 2 0 0))\0";
        let z = deflate(msg, 9);
        assert_eq!(z[0], 0x78);
        assert_eq!(inflate(&z).unwrap(), msg);
        let big: Vec<u8> = (0..20000u32).map(|i| b'a' + (i % 26) as u8).collect();
        assert_eq!(inflate(&deflate(&big, 1)).unwrap(), big);
    }

    #[test]
    fn garbage_is_an_error() {
        assert!(inflate(b"not zlib").is_err());
    }
}
