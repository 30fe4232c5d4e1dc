//! Creating a new library file, whole or not at all.

use std::path::Path;

use rusqlite::{Connection, OpenFlags};

use super::{now_ns, write_schema};

/// Creates a new, empty library at `path`, which does not exist: written whole under a
/// temporary name beside it, then linked into place (an atomic step that never replaces a
/// file). A crash or an error on the way leaves no file at `path`; before, SQLite created
/// `path` empty first, and a crash or a failed first write left a 0-byte file that every later
/// open refused. Another process creating the same library at the same moment wins the link;
/// this one then opens that library. (A crash between the two steps leaves the temporary
/// `.NAME.creating-PID-NS` file beside it, which nothing reads.)
pub(super) fn create_new(path: &Path) -> std::result::Result<(), String> {
    let name = path
        .file_name()
        .ok_or_else(|| "the path has no file name".to_string())?
        .to_string_lossy();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(format!(
            "its directory {} does not exist (or is not a directory): create it first",
            dir.display()
        ));
    }
    let tmp = path.with_file_name(format!(
        ".{name}.creating-{}-{}",
        std::process::id(),
        now_ns()
    ));
    let result = (|| {
        let conn = Connection::open_with_flags(
            &tmp,
            OpenFlags::SQLITE_OPEN_READ_WRITE
                | OpenFlags::SQLITE_OPEN_CREATE
                | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(|e| e.to_string())?;
        // A rollback journal here, so that the committed schema is in the file itself.
        conn.execute_batch("PRAGMA journal_mode=DELETE; PRAGMA synchronous=FULL;")
            .map_err(|e| e.to_string())?;
        write_schema(&conn).map_err(|e| e.to_string())?;
        conn.close().map_err(|(_, e)| e.to_string())?;
        match std::fs::hard_link(&tmp, path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            // A file system without hard links: a rename, which would replace a file that
            // appeared since the check above (a race this machine's file systems do not have).
            Err(_) if !path.exists() => std::fs::rename(&tmp, path).map_err(|e| e.to_string())?,
            Err(e) => return Err(e.to_string()),
        }
        std::fs::File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| format!("cannot sync {}: {e}", dir.display()))?;
        Ok(())
    })();
    let _ = std::fs::remove_file(&tmp);
    result
}
