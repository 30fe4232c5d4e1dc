//! The library on disk: one SQLite file (WAL, synchronous=FULL, one transaction per commit)
//! as the index and store of segments, and beside it a directory `<file>.bags/` with the raw
//! recording of every commit as a rosbag2 MCAP bag.
//!
//! A commit writes the bag into a temporary directory, syncs it, renames it into place, then
//! inserts every row in one transaction. A crash before the transaction commits leaves at
//! most an unreferenced bag directory, which the next [`Library::open`] removes; a crash after
//! it leaves the whole recording. Nothing stored earlier is touched by either.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use rusqlite::{params, Connection, OpenFlags, OptionalExtension, TransactionBehavior};

use crate::bag::{sync_dir, write_bag, BagMessage};
use crate::blob::{blob_to_data, blob_to_points, data_to_blob, points_to_blob};
use crate::error::{io, DemoError, Result};
use crate::nearest::{descriptor, DESCRIPTOR_VERSION};
use crate::segment::{Segment, SegmentInfo, SegmentKey};

mod create;
use create::create_new;

/// The schema version this build reads and writes.
pub const SCHEMA_VERSION: i64 = 1;

/// What one *stop* commits: the new segments of a demonstration and the raw recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The demonstration (new, or continued with more segments).
    pub demo_id: String,
    /// Its task.
    pub task: String,
    /// The segments, with indices continuing the demonstration's.
    pub segments: Vec<Segment>,
    /// The raw messages, for the bag.
    pub bag: Vec<BagMessage>,
}

/// A segment's entry in the nearest-demo index.
#[derive(Debug, Clone, PartialEq)]
pub struct IndexRow {
    /// The segment.
    pub key: SegmentKey,
    /// Its task.
    pub task: String,
    /// Whether it is a done state.
    pub is_done: bool,
    /// Whether it is a corrective segment (recorded from a failure state).
    pub is_recovery: bool,
    /// Its shape descriptor ([`crate::nearest::descriptor`]).
    pub descriptor: Vec<[f64; 3]>,
}

/// An open demonstration library.
#[derive(Debug)]
pub struct Library {
    conn: Connection,
    path: PathBuf,
    bags: PathBuf,
}

/// Test hook: `LFD_TEST_CRASH_AT=<point>` aborts the process at that point of a commit, so
/// tests can crash it at each step deterministically.
fn crash_point(name: &str) {
    if std::env::var("LFD_TEST_CRASH_AT").is_ok_and(|v| v == name) {
        std::process::abort();
    }
}

/// Now, nanoseconds since the Unix epoch.
pub fn now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

const SCHEMA: &str = "
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE demos (
    id TEXT PRIMARY KEY,
    task TEXT NOT NULL,
    created_ns INTEGER NOT NULL
);
CREATE TABLE segments (
    demo_id TEXT NOT NULL REFERENCES demos(id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    task TEXT NOT NULL,
    arms_used TEXT NOT NULL,
    is_done INTEGER NOT NULL,
    is_recovery INTEGER NOT NULL,
    note TEXT NOT NULL,
    created_ns INTEGER NOT NULL,
    num_points INTEGER NOT NULL,
    duration REAL NOT NULL,
    look_cloud BLOB NOT NULL,
    descriptor BLOB NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (demo_id, idx)
);
CREATE TABLE recordings (
    bag TEXT PRIMARY KEY,
    demo_id TEXT NOT NULL REFERENCES demos(id) ON DELETE CASCADE,
    created_ns INTEGER NOT NULL
);
CREATE INDEX segments_task ON segments(task);
";

/// Writes the schema and the meta rows of a new library, in one transaction.
fn write_schema(conn: &Connection) -> rusqlite::Result<()> {
    let tx = conn.unchecked_transaction()?;
    tx.execute_batch(SCHEMA)?;
    tx.execute(
        "INSERT INTO meta(key, value) VALUES ('schema_version', ?1), ('next_demo', '1'), ('created_ns', ?2), ('descriptor_version', ?3)",
        params![SCHEMA_VERSION.to_string(), now_ns().to_string(), DESCRIPTOR_VERSION.to_string()],
    )?;
    tx.commit()
}

impl Library {
    /// Opens the library at `path`, creating it if it does not exist. A file that is not a
    /// library is refused before anything is written to it.
    ///
    /// # Errors
    /// The file is empty (0 bytes), is not an SQLite database, is a database of something
    /// else, has another schema version, or cannot be read or written.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        Self::open_with(path.as_ref(), true)
    }

    /// Opens an existing library (the command line's way: a typo is not a new library).
    ///
    /// # Errors
    /// As [`Library::open`], and when the file does not exist.
    pub fn open_existing(path: impl AsRef<Path>) -> Result<Self> {
        Self::open_with(path.as_ref(), false)
    }

    fn open_with(path: &Path, create: bool) -> Result<Self> {
        let fail = |reason: String| DemoError::Open {
            path: path.to_path_buf(),
            reason,
        };
        if !create && !path.exists() {
            return Err(fail("no such file".into()));
        }
        if path.is_dir() {
            return Err(fail("it is a directory".into()));
        }
        // An empty file is SQLite's empty database, but a library is not empty once its first
        // open has written the schema (held in the `-wal` file until a checkpoint).
        let mut wal = path.as_os_str().to_owned();
        wal.push("-wal");
        if path.metadata().is_ok_and(|m| m.len() == 0) && !Path::new(&wal).exists() {
            return Err(fail(
                "the file is empty (0 bytes), not a demo library: remove it, or name a path that does not exist, to start a new library".into(),
            ));
        }
        if create && !path.exists() {
            if path.symlink_metadata().is_ok() {
                return Err(fail(
                    "it is a symbolic link to a file that does not exist".into(),
                ));
            }
            create_new(path).map_err(|e| fail(format!("cannot create the library: {e}")))?;
        }
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        // A damaged file says so (SQLite reports it as "malformed" or "not a database").
        let damaged = |why: &str| {
            fail(format!(
                "the file is damaged ({why}); it is left as found: restore the library from a copy"
            ))
        };
        let sqlite_fail = |e: rusqlite::Error| match e.sqlite_error_code() {
            Some(rusqlite::ErrorCode::DatabaseCorrupt) => damaged(&e.to_string()),
            _ => fail(e.to_string()),
        };
        let conn = Connection::open_with_flags(path, flags).map_err(sqlite_fail)?;
        let not_ours = |e: rusqlite::Error| match e.sqlite_error_code() {
            Some(rusqlite::ErrorCode::DatabaseCorrupt) => damaged(&e.to_string()),
            _ => fail(format!("{e} (is it an lfd demo library?)")),
        };
        conn.busy_timeout(std::time::Duration::from_secs(5))
            .map_err(not_ours)?;
        // What the file holds, read before anything is written to it: another program's
        // database is refused as it was found (its journal mode untouched).
        let (tables, has_meta): (i64, bool) = conn
            .query_row(
                "SELECT count(*), coalesce(sum(type='table' AND name='meta'), 0) FROM sqlite_master",
                [],
                |r| Ok((r.get(0)?, r.get::<_, i64>(1)? > 0)),
            )
            .map_err(not_ours)?;
        if tables > 0 && !has_meta {
            return Err(fail(
                "it is an SQLite database but not an lfd demo library (no meta table)".into(),
            ));
        }
        // Every page's structure, read before anything is written (80 ms for 200 MB here): a
        // damaged library is refused at open, not halfway through a lookup.
        if has_meta {
            let check: String = conn
                .query_row("PRAGMA quick_check(1)", [], |r| r.get(0))
                .map_err(sqlite_fail)?;
            if check != "ok" {
                return Err(damaged(&format!("SQLite's quick_check: {check}")));
            }
        }
        let setup = |c: &Connection| -> rusqlite::Result<String> {
            let mode: String = c.query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0))?;
            c.execute_batch("PRAGMA synchronous=FULL; PRAGMA foreign_keys=ON;")?;
            Ok(mode)
        };
        let mode = setup(&conn).map_err(not_ours)?;
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(fail(format!(
                "cannot switch to WAL journaling (got {mode})"
            )));
        }
        if !has_meta {
            write_schema(&conn)?;
        }
        let version: Option<String> = conn
            .query_row(
                "SELECT value FROM meta WHERE key='schema_version'",
                [],
                |r| r.get(0),
            )
            .optional()
            .map_err(sqlite_fail)?;
        let found = version
            .as_deref()
            .and_then(|v| v.parse::<i64>().ok())
            .ok_or_else(|| fail("the meta table has no schema_version".into()))?;
        if found != SCHEMA_VERSION {
            return Err(DemoError::SchemaVersion {
                path: path.to_path_buf(),
                found,
                expected: SCHEMA_VERSION,
            });
        }
        let mut bags = path.as_os_str().to_owned();
        bags.push(".bags");
        let lib = Self {
            conn,
            path: path.to_path_buf(),
            bags: PathBuf::from(bags),
        };
        std::fs::create_dir_all(&lib.bags).map_err(io("cannot create", &lib.bags))?;
        let mut lib = lib;
        lib.remove_orphans()?;
        lib.update_descriptors()?;
        Ok(lib)
    }

    /// The library file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The directory of the raw recordings (`<file>.bags`).
    pub fn bags_dir(&self) -> &Path {
        &self.bags
    }

    /// Recomputes the stored shape descriptors if they were made by another version of
    /// [`descriptor`] (one transaction).
    fn update_descriptors(&mut self) -> Result<()> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let v: Option<String> = tx
            .query_row(
                "SELECT value FROM meta WHERE key='descriptor_version'",
                [],
                |r| r.get(0),
            )
            .optional()?;
        if v.as_deref() == Some(DESCRIPTOR_VERSION.to_string().as_str()) {
            return Ok(());
        }
        let rows: Vec<(String, u32, Vec<u8>)> = {
            let mut stmt = tx.prepare("SELECT demo_id, idx, look_cloud FROM segments")?;
            let v = stmt
                .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))?
                .collect::<rusqlite::Result<Vec<_>>>()?;
            v
        };
        for (demo, idx, cloud) in rows {
            let pts = blob_to_points(&format!("{demo}/{idx}"), &cloud)?;
            tx.execute(
                "UPDATE segments SET descriptor=?1 WHERE demo_id=?2 AND idx=?3",
                params![points_to_blob(&descriptor(&pts)), demo, idx],
            )?;
        }
        tx.execute(
            "INSERT OR REPLACE INTO meta(key, value) VALUES ('descriptor_version', ?1)",
            [DESCRIPTOR_VERSION.to_string()],
        )?;
        tx.commit()?;
        Ok(())
    }

    /// Removes bag directories no recording refers to (left by a crash during a commit).
    /// Holds SQLite's write lock meanwhile, so a commit in another process (which holds it
    /// from writing its bag to inserting its rows) is never mistaken for a crash.
    fn remove_orphans(&mut self) -> Result<()> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let known: std::collections::BTreeSet<String> = {
            let mut stmt = tx.prepare("SELECT bag FROM recordings")?;
            let v = stmt
                .query_map([], |r| r.get::<_, String>(0))?
                .collect::<rusqlite::Result<_>>()?;
            v
        };
        let entries = std::fs::read_dir(&self.bags).map_err(io("cannot list", &self.bags))?;
        for e in entries {
            let e = e.map_err(io("cannot list", &self.bags))?;
            let name = e.file_name().to_string_lossy().to_string();
            if !known.contains(&name) {
                let p = e.path();
                let r = if p.is_dir() {
                    std::fs::remove_dir_all(&p)
                } else {
                    std::fs::remove_file(&p)
                };
                r.map_err(io("cannot remove the unfinished recording", &p))?;
            }
        }
        tx.commit()?;
        Ok(())
    }

    /// SQLite's `data_version`: changes when another connection commits (the index uses it
    /// to notice a library changed by another process).
    ///
    /// # Errors
    /// A database error.
    pub fn data_version(&self) -> Result<i64> {
        Ok(self
            .conn
            .query_row("PRAGMA data_version", [], |r| r.get(0))?)
    }

    /// The id the next new demonstration gets (`demo-000001`, ...).
    ///
    /// # Errors
    /// A database error.
    pub fn next_demo_id(&self) -> Result<String> {
        let n: String =
            self.conn
                .query_row("SELECT value FROM meta WHERE key='next_demo'", [], |r| {
                    r.get(0)
                })?;
        let n: u64 = n.parse().map_err(|_| DemoError::Corrupt {
            what: "meta.next_demo".into(),
            reason: format!("{n:?} is not a number"),
        })?;
        Ok(format!("demo-{n:06}"))
    }

    /// Reserves the id of a new demonstration (`demo-000001`, ...) in its own transaction, so
    /// two writers never get the same one. An id reserved but never committed is skipped.
    ///
    /// # Errors
    /// A database error.
    pub fn reserve_demo_id(&mut self) -> Result<String> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let n: String = tx.query_row("SELECT value FROM meta WHERE key='next_demo'", [], |r| {
            r.get(0)
        })?;
        let n: u64 = n.parse().map_err(|_| DemoError::Corrupt {
            what: "meta.next_demo".into(),
            reason: format!("{n:?} is not a number"),
        })?;
        tx.execute(
            "UPDATE meta SET value=?1 WHERE key='next_demo'",
            [(n + 1).to_string()],
        )?;
        tx.commit()?;
        Ok(format!("demo-{n:06}"))
    }

    /// Number of segments the demonstration has (0 if it does not exist).
    ///
    /// # Errors
    /// A database error.
    pub fn segment_count(&self, demo_id: &str) -> Result<u32> {
        Ok(self.conn.query_row(
            "SELECT count(*) FROM segments WHERE demo_id=?1",
            [demo_id],
            |r| r.get(0),
        )?)
    }

    /// Stores a recording atomically (see the module documentation).
    ///
    /// # Returns
    /// The summaries of the stored segments.
    ///
    /// # Errors
    /// No segments, segment indices that do not continue the demonstration, invalid segment
    /// data, a task differing from the stored demonstration's, or a file/database error (then
    /// nothing of the recording is stored).
    pub fn commit(&mut self, rec: &Recording) -> Result<Vec<SegmentInfo>> {
        if rec.segments.is_empty() {
            return Err(DemoError::Invalid(
                "a recording needs at least one segment".into(),
            ));
        }
        let bags = self.bags.clone();
        // SQLite's write lock from here to the end: no other writer (and no orphan cleanup in
        // another process) runs between writing the bag and inserting its rows.
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let existing: u32 = tx.query_row(
            "SELECT count(*) FROM segments WHERE demo_id=?1",
            [&rec.demo_id],
            |r| r.get(0),
        )?;
        let stored_task: Option<String> = tx
            .query_row("SELECT task FROM demos WHERE id=?1", [&rec.demo_id], |r| {
                r.get(0)
            })
            .optional()?;
        if let Some(t) = &stored_task {
            if *t != rec.task {
                return Err(DemoError::Invalid(format!(
                    "demonstration '{}' is of task '{t}', not '{}'",
                    rec.demo_id, rec.task
                )));
            }
        }
        for (k, s) in rec.segments.iter().enumerate() {
            let want = existing + k as u32;
            if s.info.key.demo_id != rec.demo_id || s.info.key.index != want {
                return Err(DemoError::Invalid(format!(
                    "segment {k} of the recording is {}/{}, expected {}/{want}",
                    s.info.key.demo_id, s.info.key.index, rec.demo_id
                )));
            }
            s.data
                .validate()
                .map_err(|e| DemoError::Invalid(format!("segment {want}: {e}")))?;
        }
        let bag_name = format!("{}-s{existing}", rec.demo_id);
        let tmp = bags.join(format!(".tmp-{bag_name}"));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io("cannot remove", &tmp))?;
        }
        let final_dir = bags.join(&bag_name);
        let result = (|| {
            write_bag(&tmp, &bag_name, &rec.bag)?;
            crash_point("bag-written");
            if final_dir.exists() {
                // Left by a crash before its transaction: not referenced, safe to replace.
                std::fs::remove_dir_all(&final_dir).map_err(io("cannot remove", &final_dir))?;
            }
            std::fs::rename(&tmp, &final_dir)
                .map_err(io("cannot move the bag into", &final_dir))?;
            sync_dir(&bags)?;
            crash_point("bag-renamed");
            let out = Self::insert(&tx, rec, &bag_name, stored_task.is_none())?;
            crash_point("in-transaction");
            tx.commit()?;
            Ok(out)
        })();
        if result.is_err() {
            // Nothing of a failed commit stays (a full disk gets its space back).
            let _ = std::fs::remove_dir_all(&tmp);
            let _ = std::fs::remove_dir_all(&final_dir);
        }
        result
    }

    fn insert(
        tx: &rusqlite::Transaction<'_>,
        rec: &Recording,
        bag: &str,
        new_demo: bool,
    ) -> Result<Vec<SegmentInfo>> {
        let now = now_ns();
        if new_demo {
            tx.execute(
                "INSERT INTO demos(id, task, created_ns) VALUES (?1, ?2, ?3)",
                params![rec.demo_id, rec.task, now],
            )?;
            // Ids are normally reserved first; one given directly still moves the counter.
            let next: String =
                tx.query_row("SELECT value FROM meta WHERE key='next_demo'", [], |r| {
                    r.get(0)
                })?;
            let n: u64 = next.parse().unwrap_or(1);
            let id_n: u64 = rec
                .demo_id
                .strip_prefix("demo-")
                .and_then(|s| s.parse().ok())
                .unwrap_or(0);
            if id_n >= n {
                tx.execute(
                    "UPDATE meta SET value=?1 WHERE key='next_demo'",
                    [(id_n + 1).to_string()],
                )?;
            }
        }
        let mut out = Vec::new();
        for s in &rec.segments {
            let i = &s.info;
            let arms = serde_json::to_string(&i.arms_used)
                .map_err(|e| DemoError::Invalid(e.to_string()))?;
            tx.execute(
                "INSERT INTO segments(demo_id, idx, task, arms_used, is_done, is_recovery, note, created_ns, num_points, duration, look_cloud, descriptor, data)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)",
                params![
                    rec.demo_id,
                    i.key.index,
                    rec.task,
                    arms,
                    i.is_done,
                    i.is_recovery,
                    i.note,
                    i.created_ns,
                    s.data.look_cloud.len() as u32,
                    s.data.duration(),
                    points_to_blob(&s.data.look_cloud),
                    points_to_blob(&descriptor(&s.data.look_cloud)),
                    data_to_blob(&s.data)?,
                ],
            )?;
            out.push(SegmentInfo {
                task: rec.task.clone(),
                num_points: s.data.look_cloud.len() as u32,
                duration: s.data.duration(),
                ..i.clone()
            });
        }
        tx.execute(
            "INSERT INTO recordings(bag, demo_id, created_ns) VALUES (?1, ?2, ?3)",
            params![bag, rec.demo_id, now],
        )?;
        Ok(out)
    }

    fn info_from_row(r: &rusqlite::Row<'_>) -> rusqlite::Result<(SegmentInfo, String)> {
        Ok((
            SegmentInfo {
                key: SegmentKey {
                    demo_id: r.get(0)?,
                    index: r.get(1)?,
                },
                task: r.get(2)?,
                arms_used: Vec::new(),
                is_done: r.get(4)?,
                is_recovery: r.get(5)?,
                note: r.get(6)?,
                created_ns: r.get(7)?,
                num_points: r.get(8)?,
                duration: r.get(9)?,
            },
            r.get::<_, String>(3)?,
        ))
    }

    fn finish_info((mut info, arms): (SegmentInfo, String)) -> Result<SegmentInfo> {
        info.arms_used = serde_json::from_str(&arms).map_err(|e| DemoError::Corrupt {
            what: format!("arms_used of {}/{}", info.key.demo_id, info.key.index),
            reason: e.to_string(),
        })?;
        Ok(info)
    }

    const INFO_COLUMNS: &'static str = "demo_id, idx, task, arms_used, is_done, is_recovery, note, created_ns, num_points, duration";

    /// The summaries of the stored segments, by demonstration id and index.
    ///
    /// # Arguments
    /// * `task` — only this task's segments (`None`: all).
    ///
    /// # Errors
    /// A database error or a corrupt row.
    pub fn list(&self, task: Option<&str>) -> Result<Vec<SegmentInfo>> {
        let sql = format!(
            "SELECT {} FROM segments WHERE ?1 IS NULL OR task=?1 ORDER BY demo_id, idx",
            Self::INFO_COLUMNS
        );
        let mut stmt = self.conn.prepare(&sql)?;
        let rows = stmt
            .query_map([task], Self::info_from_row)?
            .collect::<rusqlite::Result<Vec<_>>>()?;
        rows.into_iter().map(Self::finish_info).collect()
    }

    /// One stored segment, in full.
    ///
    /// # Errors
    /// [`DemoError::UnknownDemo`] / [`DemoError::UnknownSegment`], or a corrupt row.
    pub fn get(&self, demo_id: &str, index: u32) -> Result<Segment> {
        let sql = format!(
            "SELECT {}, look_cloud, data FROM segments WHERE demo_id=?1 AND idx=?2",
            Self::INFO_COLUMNS
        );
        let row = self
            .conn
            .query_row(&sql, params![demo_id, index], |r| {
                Ok((
                    Self::info_from_row(r)?,
                    r.get::<_, Vec<u8>>(10)?,
                    r.get::<_, Vec<u8>>(11)?,
                ))
            })
            .optional()?;
        let Some((info, cloud, data)) = row else {
            let count = self.segment_count(demo_id)?;
            return Err(if count == 0 {
                DemoError::UnknownDemo(demo_id.to_string())
            } else {
                DemoError::UnknownSegment {
                    demo: demo_id.to_string(),
                    index,
                    count,
                }
            });
        };
        let what = format!("{demo_id}/{index}");
        let info = Self::finish_info(info)?;
        let look = blob_to_points(&what, &cloud)?;
        Ok(Segment {
            info,
            data: blob_to_data(&what, &data, look)?,
        })
    }

    /// The look cloud of a segment.
    ///
    /// # Errors
    /// As [`Library::get`].
    pub fn look_cloud(&self, key: &SegmentKey) -> Result<Vec<[f64; 3]>> {
        let blob: Option<Vec<u8>> = self
            .conn
            .query_row(
                "SELECT look_cloud FROM segments WHERE demo_id=?1 AND idx=?2",
                params![key.demo_id, key.index],
                |r| r.get(0),
            )
            .optional()?;
        match blob {
            Some(b) => blob_to_points(&format!("{}/{}", key.demo_id, key.index), &b),
            None => Err(DemoError::UnknownDemo(key.demo_id.clone())),
        }
    }

    /// Every segment's index entry.
    ///
    /// # Errors
    /// A database error or a corrupt row.
    pub fn index_rows(&self) -> Result<Vec<IndexRow>> {
        let mut stmt = self.conn.prepare(
            "SELECT demo_id, idx, task, is_done, is_recovery, descriptor FROM segments ORDER BY demo_id, idx",
        )?;
        let rows = stmt
            .query_map([], |r| {
                Ok((
                    SegmentKey {
                        demo_id: r.get(0)?,
                        index: r.get(1)?,
                    },
                    r.get::<_, String>(2)?,
                    r.get::<_, bool>(3)?,
                    r.get::<_, bool>(4)?,
                    r.get::<_, Vec<u8>>(5)?,
                ))
            })?
            .collect::<rusqlite::Result<Vec<_>>>()?;
        rows.into_iter()
            .map(|(key, task, is_done, is_recovery, d)| {
                let descriptor =
                    blob_to_points(&format!("descriptor of {}/{}", key.demo_id, key.index), &d)?;
                Ok(IndexRow {
                    key,
                    task,
                    is_done,
                    is_recovery,
                    descriptor,
                })
            })
            .collect()
    }

    /// Deletes a demonstration: its segments, its recordings' rows (one transaction), then its
    /// bag directories.
    ///
    /// # Returns
    /// The number of segments deleted.
    ///
    /// # Errors
    /// [`DemoError::UnknownDemo`], or a database error (then nothing is deleted).
    pub fn delete(&mut self, demo_id: &str) -> Result<u32> {
        let tx = self.conn.transaction()?;
        let n: u32 = tx.query_row(
            "SELECT count(*) FROM segments WHERE demo_id=?1",
            [demo_id],
            |r| r.get(0),
        )?;
        let exists: i64 =
            tx.query_row("SELECT count(*) FROM demos WHERE id=?1", [demo_id], |r| {
                r.get(0)
            })?;
        if exists == 0 {
            return Err(DemoError::UnknownDemo(demo_id.to_string()));
        }
        let bags: Vec<String> = {
            let mut stmt = tx.prepare("SELECT bag FROM recordings WHERE demo_id=?1")?;
            let v = stmt
                .query_map([demo_id], |r| r.get(0))?
                .collect::<rusqlite::Result<Vec<String>>>()?;
            v
        };
        tx.execute("DELETE FROM segments WHERE demo_id=?1", [demo_id])?;
        tx.execute("DELETE FROM recordings WHERE demo_id=?1", [demo_id])?;
        tx.execute("DELETE FROM demos WHERE id=?1", [demo_id])?;
        tx.commit()?;
        for b in bags {
            // A failure here leaves an unreferenced directory that the next open removes.
            let _ = std::fs::remove_dir_all(self.bags.join(b));
        }
        Ok(n)
    }

    /// Runs SQLite's integrity check.
    ///
    /// # Returns
    /// `"ok"` for a sound database, otherwise SQLite's findings.
    ///
    /// # Errors
    /// A database error.
    pub fn integrity_check(&self) -> Result<String> {
        Ok(self
            .conn
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))?)
    }

    /// The bag directory of each recording of a demonstration.
    ///
    /// # Errors
    /// A database error.
    pub fn bags_of(&self, demo_id: &str) -> Result<Vec<PathBuf>> {
        let mut stmt = self
            .conn
            .prepare("SELECT bag FROM recordings WHERE demo_id=?1 ORDER BY bag")?;
        let v = stmt
            .query_map([demo_id], |r| r.get::<_, String>(0))?
            .collect::<rusqlite::Result<Vec<_>>>()?;
        Ok(v.into_iter().map(|b| self.bags.join(b)).collect())
    }
}
