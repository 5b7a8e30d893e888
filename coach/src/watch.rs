//! Watching the agreement file (`lockerroom coach --watch`), debounced.
//!
//! Editors save in several steps (truncate and write, or write a temporary file and
//! rename it over the old one), so the watch is on the file's directory and changes are
//! debounced ([`DEBOUNCE`], with `notify-debouncer-mini`): one event per save, after the
//! last write. Each change is read whole and handed to the coach as a push, which
//! validates it; a half-written or broken file is refused with its diagnostics and the
//! current agreement stays.

use std::path::{Path, PathBuf};
use std::time::Duration;

use notify_debouncer_mini::notify::{RecommendedWatcher, RecursiveMode};
use notify_debouncer_mini::{DebounceEventResult, Debouncer, new_debouncer};

use crate::error::CoachError;

/// How long a file must be quiet before a change counts.
pub const DEBOUNCE: Duration = Duration::from_millis(300);

/// A watched agreement file.
pub struct AgreementWatch {
    _debouncer: Debouncer<RecommendedWatcher>,
    rx: tokio::sync::mpsc::UnboundedReceiver<()>,
    path: PathBuf,
    last_text: Option<String>,
}

impl AgreementWatch {
    /// Starts watching `path` (which must exist); `debounce` is usually [`DEBOUNCE`].
    pub fn start(path: &Path, debounce: Duration) -> Result<Self, CoachError> {
        let werr = |why: String| CoachError::Watch {
            path: path.to_owned(),
            why,
        };
        let abs = std::path::absolute(path).map_err(|e| werr(e.to_string()))?;
        let dir = abs
            .parent()
            .map(Path::to_path_buf)
            .ok_or_else(|| werr("the file has no directory".to_owned()))?;
        let name = abs
            .file_name()
            .map(|n| n.to_owned())
            .ok_or_else(|| werr("no file name".to_owned()))?;
        let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
        let mut debouncer = new_debouncer(debounce, move |res: DebounceEventResult| match res {
            Ok(events) => {
                let ours = match events {
                    notify_debouncer_mini::DebouncedEventBatch::Events(evs) => evs
                        .iter()
                        .any(|e| e.path.file_name() == Some(name.as_os_str())),
                    // A rescan (or a kind this version does not know): read the file again.
                    _ => true,
                };
                if ours {
                    let _ = tx.send(());
                }
            }
            Err(e) => tracing::warn!(error = %e, "file watcher error"),
        })
        .map_err(|e| werr(e.to_string()))?;
        debouncer
            .watcher()
            .watch(&dir, RecursiveMode::NonRecursive)
            .map_err(|e| werr(e.to_string()))?;
        let last_text = std::fs::read_to_string(&abs).ok();
        tracing::info!(file = %abs.display(), "watching the agreement file");
        Ok(AgreementWatch {
            _debouncer: debouncer,
            rx,
            path: path.to_owned(),
            last_text,
        })
    }

    /// The path as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Waits for the next change of the file's content and returns the new text. Saves
    /// that leave the text as it was are skipped; a file that cannot be read (deleted,
    /// mid-rename) is logged and waited for again.
    pub async fn next_change(&mut self) -> Option<String> {
        loop {
            self.rx.recv().await?;
            while self.rx.try_recv().is_ok() {}
            match std::fs::read_to_string(&self.path) {
                Ok(text) if self.last_text.as_deref() == Some(text.as_str()) => continue,
                Ok(text) => {
                    self.last_text = Some(text.clone());
                    return Some(text);
                }
                Err(e) => {
                    tracing::warn!(file = %self.path.display(), error = %e, "cannot read the watched agreement")
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_save_is_reported_once_with_the_new_text() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async {
            let dir = std::env::temp_dir().join(format!("lockerroom-watch-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let file = dir.join("a.toml");
            std::fs::write(&file, "version = \"one\"").unwrap();
            let mut w = AgreementWatch::start(&file, Duration::from_millis(100)).unwrap();
            // Another file in the directory is not ours.
            std::fs::write(dir.join("other.toml"), "x").unwrap();
            // Two quick writes: one change, the last text.
            std::fs::write(&file, "version = \"two\"").unwrap();
            std::fs::write(&file, "version = \"three\"").unwrap();
            let got = tokio::time::timeout(Duration::from_secs(5), w.next_change()).await;
            assert_eq!(got.ok().flatten().as_deref(), Some("version = \"three\""));
            // A rename over the file (how editors save) counts too.
            let tmp = dir.join("a.toml.tmp");
            std::fs::write(&tmp, "version = \"four\"").unwrap();
            std::fs::rename(&tmp, &file).unwrap();
            let got = tokio::time::timeout(Duration::from_secs(5), w.next_change()).await;
            assert_eq!(got.ok().flatten().as_deref(), Some("version = \"four\""));
            let _ = std::fs::remove_dir_all(&dir);
        });
    }
}
