//! One prrcal per session file. Two workbenches on one file would each refuse the other's
//! saves (the file changed on disk) only at their next save, after captures were made; a
//! lock file beside the session (`NAME.ron.lock`) tells the second one at once.
//!
//! The lock is an advisory file lock (`flock` on Unix) on the lock file, held while the
//! session is open: the kernel releases it when the process ends in any way, a SIGKILL
//! too, so a lock file left behind by a killed process never blocks the next one. The file
//! says who holds it (process id and since when), for the message of the one refused.

use super::error::SessionError;
use super::timestamp::Timestamp;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// A held session lock; released (and its file removed) on drop.
#[derive(Debug)]
pub struct SessionLock {
    file: File,
    path: PathBuf,
}

/// `NAME.ron.lock` beside `NAME.ron`.
pub fn lock_path(session: &Path) -> PathBuf {
    let mut s = session.as_os_str().to_owned();
    s.push(".lock");
    PathBuf::from(s)
}

/// Does the open file still have this name (not removed and replaced by another process's
/// lock file between our open and our lock)?
#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, path: &Path) -> bool {
    path.exists()
}

impl SessionLock {
    /// Take the lock of the session at `session`. `Ok(None)` when no lock can be kept there
    /// (a read-only folder, a file system without locks): nothing can be saved there by
    /// anyone, and the saves say so. `Err(Locked)` when another process holds it, naming it.
    pub fn acquire(session: &Path) -> Result<Option<SessionLock>, SessionError> {
        let path = lock_path(session);
        for _ in 0..8 {
            let mut file = match OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path) {
                Ok(f) => f,
                Err(_) => return Ok(None),
            };
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    let holder = holder.trim();
                    let holder = if holder.is_empty() { "a process that has not said which yet" } else { holder };
                    return Err(SessionError::Locked { path: session.to_path_buf(), holder: holder.to_string() });
                }
                Err(TryLockError::Error(_)) => return Ok(None),
            }
            if !same_file(&file, &path) {
                // Its holder removed it as we opened it: take the one there now.
                continue;
            }
            let who = format!("process {}, since {}", std::process::id(), Timestamp::now());
            let _ = file.set_len(0).and_then(|_| file.rewind()).and_then(|_| file.write_all(who.as_bytes()));
            let _ = file.sync_all();
            return Ok(Some(SessionLock { file, path }));
        }
        Ok(None)
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for SessionLock {
    fn drop(&mut self) {
        // Removed while still held, so that no one locks a file that is about to go.
        let _ = std::fs::remove_file(&self.path);
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_holder_is_refused_naming_the_first_and_the_lock_goes_with_it() {
        let dir = tempfile::tempdir().unwrap();
        let s = dir.path().join("s.ron");
        let first = SessionLock::acquire(&s).unwrap().expect("a writable folder keeps a lock");
        assert!(first.path().exists());
        let e = SessionLock::acquire(&s).unwrap_err();
        assert!(matches!(e, SessionError::Locked { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("s.ron: open in another prrcal") && text.contains(&std::process::id().to_string()),
            "{text}"
        );
        drop(first);
        assert!(!lock_path(&s).exists(), "the lock file goes with its lock");
        let again = SessionLock::acquire(&s).unwrap();
        assert!(again.is_some());
    }

    #[test]
    fn a_lock_file_left_behind_without_its_lock_does_not_block() {
        // What a SIGKILLed process leaves: the file, no lock (the kernel released it).
        let dir = tempfile::tempdir().unwrap();
        let s = dir.path().join("s.ron");
        std::fs::write(lock_path(&s), "process 1, since 2026-01-01T00:00:00.000Z").unwrap();
        assert!(SessionLock::acquire(&s).unwrap().is_some());
    }

    #[cfg(unix)]
    #[test]
    fn a_read_only_folder_has_no_lock_and_is_not_an_error() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let ro = dir.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        // Root ignores the mode: then the folder is writable after all.
        let writable = std::fs::write(ro.join("probe"), "").is_ok();
        let got = SessionLock::acquire(&ro.join("s.ron")).unwrap();
        assert_eq!(got.is_some(), writable);
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}
