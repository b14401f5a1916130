//! Atomic file replacement: every writer in this crate goes through [`atomic_write`], so a
//! reader (ParaView polling a series, a restart after a crash) never sees a half-written file.

use crate::IoError;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes temporary files of concurrent writers in one process (threads writing
/// different snapshots into the same directory).
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file unless the rename succeeded. Being a `Drop` guard, it also
/// cleans up when the writer closure panics.
struct TempGuard {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if self.armed {
            // Best effort: the error that got us here is the one worth reporting.
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Write `path` atomically: `write` fills a temporary file in the same directory, which is
/// flushed, `fsync`ed and then renamed over `path` (and on Unix the directory is `fsync`ed
/// so the rename itself is durable).
///
/// If `write` returns an error (or panics), or any step fails, the temporary file is removed
/// and a previous file at `path` is left untouched. The temporary file lives in the same
/// directory because `rename` is only atomic within one file system.
///
/// ```
/// use std::io::Write;
/// let dir = std::env::temp_dir().join(format!("sph-io-doc-atomic-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("hello.txt");
/// sph_io::atomic_write(&path, |w| w.write_all(b"first")).unwrap();
/// // A failing writer leaves the old content in place.
/// let err = sph_io::atomic_write(&path, |w| {
///     w.write_all(b"half")?;
///     Err(std::io::Error::other("simulated failure"))
/// });
/// assert!(err.is_err());
/// assert_eq!(std::fs::read(&path).unwrap(), b"first");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn atomic_write<F>(path: impl AsRef<Path>, write: F) -> Result<(), IoError>
where
    F: FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
{
    let path = path.as_ref();
    let file_name = path
        .file_name()
        .ok_or_else(|| IoError::invalid("path", format!("{} has no file name", path.display())))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.{n}.tmp", std::process::id()));
    let tmp = dir.join(tmp_name);

    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| IoError::io(&tmp, e))?;
    let mut guard = TempGuard {
        path: tmp.clone(),
        armed: true,
    };
    let mut w = BufWriter::new(file);
    write(&mut w).map_err(|e| IoError::io(path, e))?;
    w.flush().map_err(|e| IoError::io(&tmp, e))?;
    let file = w
        .into_inner()
        .map_err(|e| IoError::io(&tmp, e.into_error()))?;
    file.sync_all().map_err(|e| IoError::io(&tmp, e))?;
    drop(file);
    fs::rename(&tmp, path).map_err(|e| IoError::io(path, e))?;
    guard.armed = false;
    sync_dir(&dir)
}

#[cfg(unix)]
fn sync_dir(dir: &Path) -> Result<(), IoError> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| IoError::io(dir, e))
}

#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> Result<(), IoError> {
    // Directories cannot be opened for fsync on this platform; the rename is still atomic.
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::TestDir;

    fn leftover_temps(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn failed_writer_keeps_previous_file_and_leaves_no_temp() {
        let d = TestDir::new("atomic-fail");
        let p = d.path().join("data.bin");
        atomic_write(&p, |w| w.write_all(b"old content")).unwrap();
        let err = atomic_write(&p, |w| {
            w.write_all(&[7u8; 100_000])?;
            Err(std::io::Error::other("boom"))
        })
        .unwrap_err();
        assert!(
            matches!(&err, IoError::Io { path, .. } if path == &p),
            "{err}"
        );
        assert_eq!(fs::read(&p).unwrap(), b"old content");
        assert!(leftover_temps(d.path()).is_empty());
    }

    #[test]
    fn failed_writer_creates_nothing_when_no_previous_file() {
        let d = TestDir::new("atomic-fail-new");
        let p = d.path().join("never.txt");
        assert!(atomic_write(&p, |_| Err(std::io::Error::other("no"))).is_err());
        assert!(!p.exists());
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 0);
    }

    #[test]
    fn panicking_writer_leaves_no_temp() {
        let d = TestDir::new("atomic-panic");
        let p = d.path().join("x.txt");
        atomic_write(&p, |w| w.write_all(b"keep")).unwrap();
        let r = std::panic::catch_unwind(|| {
            let _ = atomic_write(&p, |w| {
                w.write_all(b"partial")?;
                panic!("writer panicked");
            });
        });
        assert!(r.is_err());
        assert_eq!(fs::read(&p).unwrap(), b"keep");
        assert!(leftover_temps(d.path()).is_empty());
    }

    #[test]
    fn successful_write_replaces_content() {
        let d = TestDir::new("atomic-ok");
        let p = d.path().join("f.txt");
        atomic_write(&p, |w| w.write_all(b"one")).unwrap();
        atomic_write(&p, |w| w.write_all(b"two two")).unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two two");
        assert!(leftover_temps(d.path()).is_empty());
    }

    #[test]
    fn missing_directory_is_an_error_naming_it() {
        let d = TestDir::new("atomic-nodir");
        let p = d.path().join("no/such/dir/f.txt");
        let err = atomic_write(&p, |w| w.write_all(b"x")).unwrap_err();
        assert!(err.to_string().contains("no/such/dir"), "{err}");
    }
}
