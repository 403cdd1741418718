//! Saving sessions so that nothing is lost: after every capture, atomically.
//!
//! A save writes a temporary file in the session's own folder, `sync_all`s it, keeps the
//! previous version as `NAME.ron.bak` (a hard link, so the session file itself is never
//! missing), renames the temporary file over the session file and fsyncs the folder. A kill
//! at any moment leaves either the previous or the new version on disk, both complete.
//!
//! A file that does not load is never overwritten: [`Store::open`] refuses it (the error says
//! where it is broken) and no store exists for it. A store also refuses to save over a file
//! that changed on disk since it last read or wrote it.

use super::codec::{parse_session, session_ron};
use super::error::SessionError;
use super::schema::{Session, VERSION};
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The session file a session is saved to.
#[derive(Debug)]
pub struct Store {
    path: PathBuf,
    /// The bytes this store last read from or wrote to `path` (`None`: not written yet).
    on_disk: Option<Vec<u8>>,
    /// The file was written by an older schema version: keep that text once, beside it.
    migrated_from: Option<u32>,
}

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

fn tmp_prefix(path: &Path) -> String {
    format!(".{}.tmp-", path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default())
}

impl Store {
    /// Start a new session file at `path` and save `session` to it. Refuses an existing file.
    pub fn create(path: &Path, session: &Session) -> Result<Store, SessionError> {
        if path.exists() {
            return Err(SessionError::Exists { path: path.to_path_buf() });
        }
        let mut store = Store { path: path.to_path_buf(), on_disk: None, migrated_from: None };
        store.save(session)?;
        Ok(store)
    }

    /// Open an existing session file (migrating an older version in memory; the file is
    /// rewritten in the current version at the next save, the old text kept as
    /// `NAME.ron.vN`). Leftover temporary files of an interrupted save are removed.
    pub fn open(path: &Path) -> Result<(Store, Session), SessionError> {
        let bytes = crate::files::read_bytes(path, "a session file (RON)")?;
        let text = String::from_utf8(bytes.clone())
            .map_err(|e| crate::files::FileError::not_utf8(path, &bytes, e.utf8_error()))?;
        let session = parse_session(path, &text)?;
        let migrated_from = (!text_declares_current_version(&text)).then(|| detected_version(&text)).flatten();
        remove_stale_temporaries(path);
        Ok((Store { path: path.to_path_buf(), on_disk: Some(bytes), migrated_from }, session))
    }

    /// Open `path` if it exists, otherwise create it with `new()`.
    pub fn open_or_create(path: &Path, new: impl FnOnce() -> Session) -> Result<(Store, Session), SessionError> {
        if path.exists() {
            Store::open(path)
        } else {
            let s = new();
            Ok((Store::create(path, &s)?, s))
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where the previous version is kept.
    pub fn backup_path(&self) -> PathBuf {
        sibling(&self.path, ".bak")
    }

    /// Save `session` atomically; the previous version becomes `NAME.ron.bak`. A session
    /// whose text is what the file already holds is not written again (the file, its backup
    /// and its time stay as they are).
    pub fn save(&mut self, session: &Session) -> Result<(), SessionError> {
        let text = session_ron(session);
        // Something not a file put where the session was (a FIFO would block the read).
        if fs::metadata(&self.path).is_ok_and(|m| !m.is_file()) {
            crate::files::require_regular_file(&self.path, "the session file")?;
        }
        let current = match fs::read(&self.path) {
            Ok(b) => Some(b),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(SessionError::io_at(&self.path, "reading the file on disk first", e)),
        };
        if current != self.on_disk {
            return Err(match (&self.on_disk, &current) {
                (None, _) => SessionError::Exists { path: self.path.clone() },
                (Some(_), None) => SessionError::Vanished { path: self.path.clone() },
                (Some(_), Some(_)) => SessionError::ChangedOnDisk { path: self.path.clone() },
            });
        }
        if current.as_deref() == Some(text.as_bytes()) {
            return Ok(());
        }
        let dir = match self.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let tmp = dir.join(format!(
            "{}{}-{}",
            tmp_prefix(&self.path),
            std::process::id(),
            TMP_COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let at = |step: &'static str| {
            let path = self.path.clone();
            move |e: std::io::Error| SessionError::io_at(&path, step, e)
        };
        let result = (|| {
            write_synced(&tmp, text.as_bytes()).map_err(at("writing the new version in its folder"))?;
            if current.is_some() {
                if let Some(v) = self.migrated_from {
                    let old = sibling(&self.path, &format!(".v{v}"));
                    if !old.exists() {
                        keep_copy(&self.path, &old, &dir).map_err(at("keeping the older version's text"))?;
                    }
                }
                keep_copy(&self.path, &self.backup_path(), &dir).map_err(at("keeping the previous version as .bak"))?;
            }
            fs::rename(&tmp, &self.path).map_err(at("renaming the new version over it"))?;
            sync_dir(&dir).map_err(at("syncing its folder"))
        })();
        if result.is_err() {
            let _ = fs::remove_file(&tmp);
        }
        result?;
        self.on_disk = Some(text.into_bytes());
        self.migrated_from = None;
        Ok(())
    }

    /// The schema version the file was written in, when older than this build's (migrated in
    /// memory; written in the current version, the old text kept, at the first save).
    pub fn migrated_from(&self) -> Option<u32> {
        self.migrated_from
    }

    /// The bytes this store last read from or wrote to its file (`None`: not written yet).
    pub fn on_disk(&self) -> Option<&[u8]> {
        self.on_disk.as_deref()
    }
}

/// `NAME.ron` + suffix, e.g. `NAME.ron.bak`.
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = OpenOptions::new().write(true).create_new(true).open(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Make `to` a complete copy of `from`, replacing `to` atomically: a hard link under a
/// temporary name renamed over `to` (a byte copy where the file system has no hard links).
fn keep_copy(from: &Path, to: &Path, dir: &Path) -> std::io::Result<()> {
    let tmp =
        dir.join(format!("{}{}-{}", tmp_prefix(to), std::process::id(), TMP_COUNTER.fetch_add(1, Ordering::Relaxed)));
    if fs::hard_link(from, &tmp).is_err() {
        let copied = fs::read(from).and_then(|bytes| write_synced(&tmp, &bytes));
        if copied.is_err() {
            let _ = fs::remove_file(&tmp);
        }
        copied?;
    }
    fs::rename(&tmp, to).inspect_err(|_| {
        let _ = fs::remove_file(&tmp);
    })
}

/// Make the renames durable (POSIX: fsync the folder). Elsewhere a folder cannot be opened
/// for syncing, and the rename is as durable as the platform makes it.
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    File::open(dir).and_then(|d| d.sync_all())?;
    #[cfg(not(unix))]
    let _ = (dir, File::open);
    Ok(())
}

/// Temporary files of saves that were interrupted: never the source of truth.
fn remove_stale_temporaries(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let prefixes = [tmp_prefix(path), tmp_prefix(&sibling(path, ".bak"))];
    if let Ok(entries) = fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if prefixes.iter().any(|p| name.starts_with(p.as_str())) {
                let _ = fs::remove_file(e.path());
            }
        }
    }
}

fn text_declares_current_version(text: &str) -> bool {
    detected_version(text) == Some(VERSION)
}

/// The `version: N` a file declares (it parsed, so the field is there).
fn detected_version(text: &str) -> Option<u32> {
    let i = text.find("version:")?;
    text[i + 8..].trim_start().split(|c: char| !c.is_ascii_digit()).next()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::params_file::StageFile;
    use crate::model::Joints;
    use crate::schema::Bench;
    use crate::timestamp::Timestamp;

    fn new_session() -> Session {
        Session::new(StageFile::paper(), Bench::Manual, 10.0, "t", Timestamp::from_unix_ms(0))
    }

    #[test]
    fn save_keeps_previous_version_as_bak() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.ron");
        let mut s = new_session();
        let mut store = Store::create(&path, &s).unwrap();
        assert!(!store.backup_path().exists());
        s.record_assist_joints(1, Joints([1.0, 2.0, 3.0]), Timestamp::from_unix_ms(5));
        store.save(&s).unwrap();
        let bak = crate::codec::read_session(&store.backup_path()).unwrap();
        assert_eq!(bak.capture_count(), 0);
        let (_, loaded) = Store::open(&path).unwrap();
        assert_eq!(loaded, s);
        let names: Vec<String> =
            fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        assert_eq!(names.len(), 2, "no temporaries left: {names:?}");
    }

    #[test]
    fn create_refuses_an_existing_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.ron");
        fs::write(&path, "precious").unwrap();
        assert!(matches!(Store::create(&path, &new_session()), Err(SessionError::Exists { .. })));
        assert_eq!(fs::read_to_string(&path).unwrap(), "precious");
    }

    #[test]
    fn a_broken_file_is_refused_and_kept() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.ron");
        fs::write(&path, "(version: 2, created: ").unwrap();
        let e = Store::open_or_create(&path, new_session).unwrap_err().to_string();
        assert!(e.contains("line 1, column"), "{e}");
        assert_eq!(fs::read_to_string(&path).unwrap(), "(version: 2, created: ");
        fs::write(&path, [0x28, 0xff, 0xfe]).unwrap();
        assert!(Store::open(&path).unwrap_err().to_string().contains("not UTF-8"));
    }

    #[test]
    fn refuses_to_overwrite_a_file_changed_on_disk() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.ron");
        let s = new_session();
        let mut store = Store::create(&path, &s).unwrap();
        fs::write(&path, "edited by hand").unwrap();
        assert!(matches!(store.save(&s), Err(SessionError::ChangedOnDisk { .. })));
        assert_eq!(fs::read_to_string(&path).unwrap(), "edited by hand");
    }

    #[test]
    fn a_save_of_what_the_file_holds_writes_nothing_and_a_vanished_file_is_said_as_such() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.ron");
        let s = new_session();
        Store::create(&path, &s).unwrap();
        let (mut store, loaded) = Store::open(&path).unwrap();
        let modified = fs::metadata(&path).unwrap().modified().unwrap();
        store.save(&loaded).unwrap();
        assert!(!store.backup_path().exists(), "no backup of an unchanged file");
        assert_eq!(fs::metadata(&path).unwrap().modified().unwrap(), modified);
        fs::remove_file(&path).unwrap();
        let e = store.save(&loaded).unwrap_err();
        assert!(matches!(e, SessionError::Vanished { .. }), "{e}");
        let text = e.to_string();
        assert!(text.contains("no longer exists") && !text.contains("kept"), "{text}");
    }

    #[test]
    fn a_failed_save_names_the_session_and_the_step_not_a_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.ron");
        let mut s = new_session();
        let mut store = Store::create(&path, &s).unwrap();
        // A folder where the temporary file would go: its creation fails.
        let e =
            SessionError::io_at(&path, "writing the new version in its folder", std::io::Error::from_raw_os_error(28));
        assert_eq!(
            e.to_string(),
            format!(
                "{}: cannot save (writing the new version in its folder): No space left on device (os error 28)",
                path.display()
            )
        );
        assert!(!e.is_input_fault());
        s.record_assist_joints(1, Joints([1.0, 2.0, 3.0]), Timestamp::from_unix_ms(5));
        fs::remove_dir_all(dir.path()).unwrap();
        let e = store.save(&s).unwrap_err().to_string();
        assert!(e.starts_with(&path.display().to_string()), "{e}");
        assert!(!e.contains(".tmp-"), "{e}");
    }

    #[test]
    fn migrated_file_keeps_its_old_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("old.ron");
        let v1 = include_str!("fixtures/v1.ron");
        fs::write(&path, v1).unwrap();
        let (mut store, s) = Store::open(&path).unwrap();
        store.save(&s).unwrap();
        store.save(&s).unwrap();
        assert_eq!(fs::read_to_string(dir.path().join("old.ron.v1")).unwrap(), v1);
        assert_eq!(Store::open(&path).unwrap().1, s);
        assert!(fs::read_to_string(&path).unwrap().contains(&format!("version: {VERSION}")));
    }

    #[test]
    fn stale_temporaries_are_cleared_on_open() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.ron");
        Store::create(&path, &new_session()).unwrap();
        let stale = dir.path().join(".s.ron.tmp-1-1");
        fs::write(&stale, "half a sess").unwrap();
        Store::open(&path).unwrap();
        assert!(!stale.exists());
    }
}
