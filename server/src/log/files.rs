//! The log files: where they go, what they are called, gzip, and the rename at the end.
//!
//! `Logger::openGameLog` / `openTextLog`: the directory (`game_log_dir`,
//! `text_log_dir`) is created if missing; the file is `game_log_fixed_name` + `.rcg`
//! with `game_log_fixed`, else `incomplete.rcg`; `.gz` is added and the stream gzipped
//! when `game_log_compression` > 0 (its level). `Logger::renameLogs`: unless fixed,
//! the file is renamed at the end to `[DATE]LEFT_N-vs-RIGHT_M.rcg[.gz]`, DATE being the
//! server's start time in `log_date_format` (`%Y%m%d%H%M%S-`) when `game_log_dated`.
//! Likewise for the text log with the `text_log_*` parameters.
//!
//! One deviation: two servers started in the same directory would share
//! `incomplete.rcg` in rcssserver; here the temporary name carries the process id and
//! a counter (`incomplete-PID-N.rcg`) so parallel servers (tests) do not clobber each
//! other. Fixed and final names are rcssserver's.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::SystemTime;

use bridge::params::ServerParams;
use flate2::Compression;
use flate2::write::GzEncoder;

/// Which log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Game,
    Text,
}

impl Kind {
    fn suffix(self) -> &'static str {
        match self {
            Kind::Game => ".rcg",
            Kind::Text => ".rcl",
        }
    }
}

/// The naming parameters of one log.
#[derive(Debug, Clone, PartialEq)]
pub struct Naming {
    pub dir: PathBuf,
    pub fixed: bool,
    pub fixed_name: String,
    pub dated: bool,
    pub date_format: String,
    pub compression: u32,
}

impl Naming {
    /// The `game_log_*` or `text_log_*` parameters.
    pub fn of(sp: &ServerParams, kind: Kind) -> Naming {
        let (dir, fixed, name, dated, comp) = match kind {
            Kind::Game => (
                &sp.game_log_dir,
                sp.game_log_fixed,
                &sp.game_log_fixed_name,
                sp.game_log_dated,
                sp.game_log_compression,
            ),
            Kind::Text => (
                &sp.text_log_dir,
                sp.text_log_fixed,
                &sp.text_log_fixed_name,
                sp.text_log_dated,
                sp.text_log_compression,
            ),
        };
        Naming {
            dir: PathBuf::from(dir),
            fixed,
            fixed_name: name.clone(),
            dated,
            date_format: sp.log_date_format.clone(),
            compression: u32::try_from(comp.clamp(0, 9)).unwrap_or(0),
        }
    }

    fn gz(&self) -> &'static str {
        if self.compression > 0 { ".gz" } else { "" }
    }

    /// The name while the match runs.
    pub fn open_name(&self, kind: Kind) -> PathBuf {
        static N: AtomicU32 = AtomicU32::new(0);
        let base = if self.fixed {
            self.fixed_name.clone()
        } else {
            let n = N.fetch_add(1, Ordering::Relaxed);
            format!("incomplete-{}-{n}", std::process::id())
        };
        self.dir
            .join(format!("{base}{}{}", kind.suffix(), self.gz()))
    }

    /// The final name (`None`: it keeps its fixed name).
    pub fn final_name(&self, kind: Kind, date: &str, team_name_score: &str) -> Option<PathBuf> {
        if self.fixed {
            return None;
        }
        let date = if self.dated { date } else { "" };
        Some(self.dir.join(format!(
            "{date}{team_name_score}{}{}",
            kind.suffix(),
            self.gz()
        )))
    }
}

/// `strftime(format, localtime(t))`, as rcssserver formats `log_date_format` and the
/// result stamp (`%Y%m%d%H%M`).
pub fn strftime(format: &str, t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let Ok(fmt) = std::ffi::CString::new(format) else {
        return String::new();
    };
    let tt = libc::time_t::try_from(secs).unwrap_or(0);
    // SAFETY: localtime_r and strftime write only into the structs and buffer we own;
    // the buffer length is passed.
    unsafe {
        let mut tm: libc::tm = std::mem::zeroed();
        if libc::localtime_r(&tt, &mut tm).is_null() {
            return String::new();
        }
        let mut buf = [0u8; 128];
        let n = libc::strftime(buf.as_mut_ptr().cast(), buf.len(), fmt.as_ptr(), &tm);
        String::from_utf8_lossy(&buf[..n]).into_owned()
    }
}

enum Sink {
    Plain(BufWriter<File>),
    Gz(GzEncoder<BufWriter<File>>),
}

/// One open log file.
pub struct LogFile {
    kind: Kind,
    naming: Naming,
    path: PathBuf,
    sink: Sink,
}

impl LogFile {
    /// Create the directory if needed and open the file.
    pub fn open(kind: Kind, naming: Naming) -> io::Result<LogFile> {
        std::fs::create_dir_all(&naming.dir)?;
        let path = naming.open_name(kind);
        let f = BufWriter::with_capacity(1 << 16, File::create(&path)?);
        let sink = if naming.compression > 0 {
            Sink::Gz(GzEncoder::new(f, Compression::new(naming.compression)))
        } else {
            Sink::Plain(f)
        };
        Ok(LogFile {
            kind,
            naming,
            path,
            sink,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        match &mut self.sink {
            Sink::Plain(w) => w.write_all(bytes),
            Sink::Gz(w) => w.write_all(bytes),
        }
    }

    pub fn flush(&mut self) -> io::Result<()> {
        match &mut self.sink {
            Sink::Plain(w) => w.flush(),
            Sink::Gz(w) => w.flush(),
        }
    }

    /// Finish the stream and rename it to its final name; the path it has now.
    pub fn close(self, date: &str, team_name_score: &str) -> io::Result<PathBuf> {
        match self.sink {
            Sink::Plain(mut w) => w.flush()?,
            Sink::Gz(w) => w.finish()?.flush()?,
        }
        match self.naming.final_name(self.kind, date, team_name_score) {
            Some(to) => {
                std::fs::rename(&self.path, &to)?;
                Ok(to)
            }
            None => Ok(self.path),
        }
    }
}
