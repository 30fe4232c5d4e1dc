//! Crash-safe file replacement: write a temporary file beside the target, sync it, rename it
//! over the target, sync the directory.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::CloudError;

/// Distinguishes temporary files of concurrent writers in one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `path` atomically: `fill` writes the whole content into a buffered temporary file in
/// the same directory, which is flushed, synced and renamed over `path`. Readers see either the
/// old file or the complete new one, never a part; on any error the temporary file is removed
/// and `path` is left as it was.
pub(crate) fn write_atomically<F>(path: &Path, fill: F) -> Result<(), CloudError>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), CloudError>,
{
    let io_err = |e| CloudError::io(Some(path), e);
    let file_name = path.file_name().ok_or_else(|| {
        io_err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names no file",
        ))
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(
        ".tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = dir.join(tmp_name);

    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(io_err)?;
    let result = (|| {
        let mut writer = BufWriter::new(file);
        fill(&mut writer).map_err(|e| e.with_path(path))?;
        let file = writer.into_inner().map_err(|e| io_err(e.into_error()))?;
        file.sync_all().map_err(io_err)?;
        drop(file);
        fs::rename(&tmp, path).map_err(io_err)
    })();
    if result.is_err() {
        // Best effort: the temporary file may already be gone.
        let _ = fs::remove_file(&tmp);
        return result;
    }
    sync_dir(&dir).map_err(io_err)
}

/// Writes `bytes` to `path` atomically: into a temporary file in the same directory, which is
/// synced and renamed over `path`, and the directory is synced so the rename is durable.
/// Readers see either the old file or the complete new one, never a part; on any error the
/// temporary file is removed and `path` is left as it was. The temporary file is named
/// `.<name>.tmp-<pid>-<counter>` beside the target, so concurrent writers do not collide.
///
/// This is how every file of lfd is written, so that a crash never leaves half a file.
///
/// ```
/// let path = std::env::temp_dir().join(format!("lfd_write_atomic_{}.txt", std::process::id()));
/// lfd_cloud::write_atomic(&path, b"complete")?;
/// assert_eq!(std::fs::read(&path).unwrap(), b"complete");
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), lfd_cloud::CloudError>(())
/// ```
///
/// # Errors
/// [`CloudError::Io`] naming `path` if the temporary file cannot be created, written or
/// synced, the rename fails (e.g. a missing directory), or `path` names no file.
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), CloudError> {
    write_atomically(path.as_ref(), |w| write_all(w, bytes))
}

/// Makes a rename in `dir` durable.
#[cfg(unix)]
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Directories cannot be opened for syncing here; the rename itself is atomic.
#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> std::io::Result<()> {
    Ok(())
}

/// Writes `bytes` through `writer`, mapping I/O errors to a stream [`CloudError::Io`].
pub(crate) fn write_all<W: Write>(writer: &mut W, bytes: &[u8]) -> Result<(), CloudError> {
    writer.write_all(bytes).map_err(|e| CloudError::io(None, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("lfd_cloud_atomic_{name}_{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = scratch_dir("ok");
        let path = dir.join("out.txt");
        fs::write(&path, "old").unwrap();
        write_atomically(&path, |w| write_all(w, b"new content")).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new content");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_keeps_the_old_file() {
        let dir = scratch_dir("fail");
        let path = dir.join("out.txt");
        fs::write(&path, "old").unwrap();
        let err = write_atomically(&path, |w| {
            write_all(w, b"partial")?;
            Err(CloudError::Mismatch {
                what: "test",
                expected: 1,
                found: 0,
            })
        })
        .unwrap_err();
        assert!(err.to_string().contains("test has 0 entries"));
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn write_atomic_writes_the_bytes() {
        let dir = scratch_dir("bytes");
        let path = dir.join("out.bin");
        fs::write(&path, "old").unwrap();
        write_atomic(&path, &[0, 1, 2, 255]).unwrap();
        assert_eq!(fs::read(&path).unwrap(), [0, 1, 2, 255]);
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        let err = write_atomic(&dir, b"x").unwrap_err();
        assert!(matches!(err, CloudError::Io { .. }), "{err}");
        assert_eq!(fs::read(&path).unwrap(), [0, 1, 2, 255]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_directory_is_an_io_error_naming_the_path() {
        let dir = scratch_dir("missing");
        let path = dir.join("no/such/dir/out.txt");
        let err = write_atomically(&path, |w| write_all(w, b"x")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("no/such/dir/out.txt"), "{msg}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
