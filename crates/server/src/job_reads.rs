//! The polling route's cache: the body of `GET /api/v1/jobs/{id}`, kept while the database has
//! not changed.
//!
//! A poll is the server's most frequent request (a dashboard, a script waiting for `done`, a
//! thousand of them a second), and reading the job costs far more than answering: the SQL is
//! one row by its primary key, but a read through the store's pool is several hand-offs
//! between the async threads and the connection's own thread (perf of a release server under
//! wrk: the wake-ups of those hand-offs are most of the route's time, SQLite itself a few
//! percent; about 170 us of CPU a poll against 25 us for /healthz).
//!
//! So the answer is kept, with the database's version at the time it was read, and served
//! again while the version is the same. The version is the WAL index header at the start of
//! the database's `-shm` file (SQLite's file format, "WAL-index format"): every commit, by any
//! connection of any process, changes its change counter (`iChange`), frame count and salts
//! before the commit returns. Reading it is one `pread` of 48 bytes, no thread hand-off, and
//! the answer is exactly as fresh as a read of the database: a revocation, a report, a job
//! changed by another process all show on the next poll. A header caught half written reads
//! as a version that matches nothing kept, so the poll reads the database.
//!
//! Without a `-shm` file (a state built without the database's path, or a database not in WAL
//! mode), nothing is kept and every poll reads the database.

use std::collections::HashMap;
use std::fs::File;
use std::path::Path;
use std::sync::Mutex;

use axum::body::Bytes;

/// The bytes of the WAL index header: two copies of the 48-byte `WalIndexHdr`.
const HEADER: usize = 96;

/// The most jobs kept; past it the cache is emptied (pollers watch a handful of jobs).
const CAPACITY: usize = 4096;

/// A version of the database: its WAL index header.
pub(crate) type Version = [u8; HEADER];

/// Job bodies by id, each with the database version it was read at; see the module docs.
#[derive(Debug, Default)]
pub(crate) struct JobReads {
    /// The database's `-shm` file, if it could be opened.
    shm: Option<File>,
    /// Job id -> (version read at, the JSON body).
    bodies: Mutex<HashMap<i64, (Version, Bytes)>>,
}

impl JobReads {
    /// The cache of the database at `db` (its `-shm` file beside it must exist: the store
    /// has it open). Keeps nothing if the file cannot be opened.
    pub(crate) fn of_database(db: &Path) -> JobReads {
        let mut shm = db.as_os_str().to_owned();
        shm.push("-shm");
        let shm = File::open(&shm)
            .map_err(|e| tracing::info!(error = %e, "no WAL index to read: job reads not cached"))
            .ok();
        JobReads {
            shm,
            bodies: Mutex::default(),
        }
    }

    /// The database's version now; None when it cannot be read (then nothing is cached).
    pub(crate) fn version(&self) -> Option<Version> {
        use std::os::unix::fs::FileExt;
        let mut header = [0u8; HEADER];
        self.shm.as_ref()?.read_exact_at(&mut header, 0).ok()?;
        Some(header)
    }

    /// The kept body of job `id`, if the database has not changed since it was read.
    pub(crate) fn get(&self, id: i64) -> Option<Bytes> {
        let now = self.version()?;
        let bodies = self.bodies.lock().expect("job reads lock");
        let (version, body) = bodies.get(&id)?;
        (*version == now).then(|| body.clone())
    }

    /// Keeps `body` of job `id`, read from the store after [`JobReads::version`] returned
    /// `version`; not if the database has changed since (the body may predate the change).
    pub(crate) fn keep(&self, id: i64, version: Option<Version>, body: Bytes) {
        let Some(version) = version else { return };
        if self.version() != Some(version) {
            return;
        }
        let mut bodies = self.bodies.lock().expect("job reads lock");
        if bodies.len() >= CAPACITY {
            bodies.clear();
        }
        bodies.insert(id, (version, body));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A commit by another connection (here: another store on the same file, as another
    /// process would be) changes the version; reads do not.
    #[tokio::test]
    async fn every_commit_changes_the_version_and_reads_do_not() {
        let dir = tempfile::tempdir().unwrap();
        let db = dir.path().join("v.db");
        let store = rotorsweep_store::Store::open(&db).await.unwrap();
        let reads = JobReads::of_database(&db);
        let v0 = reads.version().expect("a WAL index");
        reads.keep(1, Some(v0), Bytes::from_static(b"{}"));
        assert_eq!(reads.get(1).as_deref(), Some(&b"{}"[..]));
        store.tokens(None).await.unwrap();
        assert_eq!(reads.version(), Some(v0));

        let other = rotorsweep_store::Store::open(&db).await.unwrap();
        other.add_user("bob", false).await.unwrap();
        let v1 = reads.version().unwrap();
        assert_ne!(v1, v0);
        assert_eq!(reads.get(1), None);
        // A body read before the change is not kept after it.
        reads.keep(2, Some(v0), Bytes::from_static(b"old"));
        assert_eq!(reads.get(2), None);
    }

    #[test]
    fn without_a_wal_index_nothing_is_kept() {
        let reads = JobReads::of_database(Path::new("/nonexistent/db"));
        let v = reads.version();
        assert_eq!(v, None);
        reads.keep(1, v, Bytes::from_static(b"{}"));
        assert_eq!(reads.get(1), None);
    }
}
