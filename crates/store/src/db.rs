//! Opening the database: pragmas, the writer and reader pools, migrations.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex, Weak};
use std::time::Duration;

use rand::RngCore;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::{Sqlite, SqliteConnection, Transaction};

use crate::{Inner, Store, StoreError, DEFAULT_MAX_ATTEMPTS};

/// How long a connection waits for another process's write lock.
pub(crate) const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

/// Reader connections.
const READERS: u32 = 4;

/// The page size of a new database (one that exists keeps its own). A stored result is about
/// 3.3 KB at paper numerics, most of a 4 KB page: at 16 KB SQLite's share of a report's cost
/// fell by a tenth (remote server CPU share 10.9% -> 10.2%, bench/remote.sh on 7,334 points;
/// 64 KB gave 9.8%, at four times the write of every small update).
const PAGE_BYTES: u32 = 16384;

/// The current time as RFC 3339 UTC text with milliseconds, in SQL.
pub(crate) const NOW_SQL: &str = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

/// Unix time in milliseconds (lease expiry).
pub(crate) fn now_ms() -> i64 {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    i64::try_from(d.as_millis()).unwrap_or(i64::MAX)
}

/// Starts the task that checkpoints the WAL (`PRAGMA wal_checkpoint(PASSIVE)`) every
/// [`CHECKPOINT_EVERY`] on the store's checkpoint connection, until the store is dropped or
/// closed. A passive checkpoint takes no write lock: the writer appends to the WAL meanwhile,
/// and restarts the WAL from its start at its next transaction once every frame is in the
/// database file and no reader needs them. Durability is the same as SQLite's own
/// autocheckpoint: a commit is in the WAL (and survives kill -9) before it returns; the
/// checkpoint only moves it.
fn spawn_checkpointer(inner: Weak<Inner>) {
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(CHECKPOINT_EVERY);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tick.tick().await;
            let Some(inner) = inner.upgrade() else {
                return;
            };
            if inner.checkpoint.is_closed() {
                return;
            }
            let done: Result<(i64, i64, i64), sqlx::Error> =
                sqlx::query_as("PRAGMA wal_checkpoint(PASSIVE)")
                    .fetch_one(&inner.checkpoint)
                    .await;
            match done {
                Ok((_, log, moved)) if log > 0 => {
                    tracing::trace!(log, moved, "checkpointed the WAL");
                }
                Ok(_) => {}
                Err(_) if inner.checkpoint.is_closed() => return,
                // Another process holding the checkpoint lock, a full disk: the next tick
                // tries again, and the writer's backstop bounds the WAL meanwhile.
                Err(e) => tracing::warn!(error = %e, "WAL checkpoint failed"),
            }
        }
    });
}

/// Creates the database file `path`, empty and mode 0600, if it does not exist (an existing
/// one keeps its mode). It holds token hashes and every user's results: SQLite would create it
/// 0644 less the umask, world-readable under the usual 022, and it gives the `-wal` and `-shm`
/// files it creates beside it the database file's mode, so this one mode covers all three. An
/// empty file is a valid empty database to SQLite. This, rather than a process umask of 0077,
/// because it holds however the process was started (a shell, a test, a library user) and
/// leaves the mode of what a user exports (CSV, figures) to the user's own umask.
pub(crate) fn create_private(path: &Path) -> std::io::Result<()> {
    let mut file = std::fs::OpenOptions::new();
    file.write(true).create_new(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::mode(&mut file, 0o600);
    match file.open(path) {
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(e),
    }
}

/// The writer's page cache, KiB. SQLite's default (2 MiB, 125 pages of 16 KiB) is smaller
/// than one report's working set once the database holds results: a report of 256 points
/// inserts 256 random keys into `points_cache_key`, each on its own leaf, and probes as many;
/// with the default the writer spilled dirty pages into the WAL in the middle of its
/// transactions and read every index page back through the kernel (a profile of the capacity
/// bench on 1,000,000 results: most of the writer's time in `readDbPage` and `pagerStress`).
/// 128 MiB holds the key index of a few million results.
const WRITER_CACHE_KIB: u64 = 128 * 1024;

/// WAL pages past which the writer checkpoints inside its own commit. SQLite's default
/// (1,000 pages, 16 MiB here) made every commit that crossed it copy 16 MiB into the database
/// file and fsync it while the writer was held, and every lease and report waited behind it.
/// The checkpointer ([`spawn_checkpointer`]) does that work on its own connection instead;
/// this is only the backstop that bounds the WAL if the checkpointer falls behind.
const WRITER_AUTOCHECKPOINT_PAGES: u32 = 8192;

/// How often the checkpointer copies the committed WAL into the database file.
const CHECKPOINT_EVERY: Duration = Duration::from_millis(500);

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../../migrations");

impl Store {
    /// Signalled (`notify_waiters`) whenever points may have become leasable in this process:
    /// a job created, resumed or retried, a lease released, expired leases requeued. Workers in
    /// the same process wait on it between polls.
    pub fn work_signal(&self) -> Arc<tokio::sync::Notify> {
        self.inner.work.clone()
    }

    /// Wakes the workers waiting on [`Store::work_signal`].
    pub(crate) fn signal_work(&self) {
        self.inner
            .work_gen
            .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        self.inner.work.notify_waiters();
    }

    /// Opens (creating and migrating if new) the database at `path`: WAL, synchronous NORMAL,
    /// busy timeout, foreign keys. Missing parent directories are created (mode 0700), a new
    /// database file is created mode 0600 (see `create_private`).
    pub async fn open(path: &Path) -> Result<Store, StoreError> {
        if let Some(parent) = path.parent() {
            if !parent.as_os_str().is_empty() && !parent.exists() {
                let mut dir = std::fs::DirBuilder::new();
                dir.recursive(true);
                #[cfg(unix)]
                std::os::unix::fs::DirBuilderExt::mode(&mut dir, 0o700);
                dir.create(parent)?;
            }
        }
        create_private(path)?;
        let base = SqliteConnectOptions::new()
            .filename(path)
            .busy_timeout(BUSY_TIMEOUT)
            .foreign_keys(true)
            .synchronous(SqliteSynchronous::Normal);
        // The writer stays open for the store's life: it owns the WAL, and read-only
        // connections need the WAL's shared memory to exist.
        let write = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .idle_timeout(None)
            .max_lifetime(None)
            .connect_with(
                base.clone()
                    .page_size(PAGE_BYTES)
                    .create_if_missing(true)
                    .journal_mode(SqliteJournalMode::Wal)
                    .pragma("cache_size", format!("-{WRITER_CACHE_KIB}"))
                    .pragma(
                        "wal_autocheckpoint",
                        WRITER_AUTOCHECKPOINT_PAGES.to_string(),
                    ),
            )
            .await?;
        MIGRATOR.run(&write).await?;
        let verify_secret = {
            let mut conn = write.acquire().await?;
            verify_secret(&mut conn).await?
        };
        let read = SqlitePoolOptions::new()
            .max_connections(READERS)
            .connect_with(base.clone().read_only(true))
            .await?;
        let checkpoint = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .idle_timeout(None)
            .max_lifetime(None)
            .connect_with(base)
            .await?;
        let store = Store {
            inner: Arc::new(Inner {
                write,
                read,
                checkpoint,
                specs: Mutex::new(HashMap::new()),
                work: Arc::new(tokio::sync::Notify::new()),
                auth_epoch: std::sync::atomic::AtomicU64::new(0),
                cache_hits: std::sync::atomic::AtomicU64::new(0),
                cache_misses: std::sync::atomic::AtomicU64::new(0),
                work_gen: std::sync::atomic::AtomicU64::new(0),
                no_work: Mutex::new(HashMap::new()),
                probed: Mutex::new(HashMap::new()),
                verify_secret,
            }),
            max_attempts: DEFAULT_MAX_ATTEMPTS,
        };
        spawn_checkpointer(Arc::downgrade(&store.inner));
        // Once, on the first open after migration 0016 (crate::rekey): the cache finds no
        // result stored before it until its key is rewritten.
        let rekeyed = store.rekey_all().await?;
        if rekeyed > 0 {
            tracing::info!(
                rows = rekeyed,
                "rewrote the cache keys of the results stored before migration 0016"
            );
        }
        Ok(store)
    }

    /// Runs the embedded migrations again (a no-op when the database is current; `open`
    /// already runs them).
    pub async fn migrate(&self) -> Result<(), StoreError> {
        MIGRATOR.run(&self.inner.write).await?;
        Ok(())
    }

    /// The versions of the migrations applied to this database, ascending.
    pub async fn applied_migrations(&self) -> Result<Vec<i64>, StoreError> {
        let v: Vec<i64> = sqlx::query_scalar(
            "SELECT version FROM _sqlx_migrations WHERE success ORDER BY version",
        )
        .fetch_all(&self.inner.read)
        .await?;
        Ok(v)
    }

    /// Retries before a point is failed (default 3). Applies to this handle (and clones made
    /// from it afterwards).
    pub fn set_max_attempts(&mut self, n: u32) {
        self.max_attempts = n.max(1);
    }

    /// The current retry limit.
    pub fn max_attempts(&self) -> u32 {
        self.max_attempts
    }

    /// Closes the connections (checkpointing the WAL). Other clones fail afterwards.
    pub async fn close(&self) {
        // The checkpointer's connection first, so that the writer's is the last one and its
        // close checkpoints the WAL whole.
        self.inner.checkpoint.close().await;
        self.inner.read.close().await;
        self.inner.write.close().await;
    }

    /// Runs `PRAGMA integrity_check`; Ok(true) when "ok".
    pub async fn integrity_check(&self) -> Result<bool, StoreError> {
        let rows: Vec<String> = sqlx::query_scalar("PRAGMA integrity_check")
            .fetch_all(&self.inner.read)
            .await?;
        Ok(rows.len() == 1 && rows[0] == "ok")
    }

    /// A consistent copy of the database in a new file `to` (`VACUUM INTO`), taken while
    /// others read and write: it runs on a reader connection inside one read transaction, so
    /// it sees one snapshot (WAL mode: the writer goes on meanwhile) and the copy is a
    /// complete, compacted database that opens on its own. An existing `to` is an error (the
    /// caller decides about replacing it).
    pub async fn backup_to(&self, to: &Path) -> Result<(), StoreError> {
        let path = to.to_str().ok_or_else(|| {
            StoreError::Io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "the backup path is not UTF-8",
            ))
        })?;
        // The copy holds every token hash and result: it is created here, empty and 0600
        // (SQLite's VACUUM INTO accepts an empty file), rather than by SQLite at 0644. Creating
        // it exclusively is also the existence check, with no window between the two.
        let mut created = std::fs::OpenOptions::new();
        created.write(true).create_new(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::mode(&mut created, 0o600);
        if let Err(e) = created.open(to) {
            return Err(StoreError::Io(
                if e.kind() == std::io::ErrorKind::AlreadyExists {
                    std::io::Error::new(e.kind(), format!("{path} exists"))
                } else {
                    e
                },
            ));
        }
        // VACUUM INTO writes through its own pager even on a read-only connection.
        let copied = sqlx::query("VACUUM INTO ?")
            .bind(path)
            .execute(&self.inner.read)
            .await;
        if let Err(e) = copied {
            let _ = std::fs::remove_file(to);
            return Err(e.into());
        }
        Ok(())
    }

    /// A counter bumped by every token revocation and user (dis/en)abling through this store:
    /// a cache of verified tokens keyed by it forgets them the moment one changes.
    pub fn auth_epoch(&self) -> u64 {
        self.inner
            .auth_epoch
            .load(std::sync::atomic::Ordering::Acquire)
    }

    /// Counts a created job's cache hits and misses.
    pub(crate) fn count_cache(&self, hits: u64, misses: u64) {
        use std::sync::atomic::Ordering::Relaxed;
        self.inner.cache_hits.fetch_add(hits, Relaxed);
        self.inner.cache_misses.fetch_add(misses, Relaxed);
    }

    /// Cache hits and misses counted since this store was opened.
    pub(crate) fn cache_counts(&self) -> (u64, u64) {
        use std::sync::atomic::Ordering::Relaxed;
        (
            self.inner.cache_hits.load(Relaxed),
            self.inner.cache_misses.load(Relaxed),
        )
    }

    pub(crate) fn bump_auth_epoch(&self) {
        self.inner
            .auth_epoch
            .fetch_add(1, std::sync::atomic::Ordering::AcqRel);
    }

    /// A write transaction: the one writer connection, `BEGIN IMMEDIATE`.
    pub(crate) async fn begin_write(&self) -> Result<Transaction<'static, Sqlite>, StoreError> {
        Ok(self.inner.write.begin_with("BEGIN IMMEDIATE").await?)
    }

    pub(crate) fn read_pool(&self) -> &sqlx::SqlitePool {
        &self.inner.read
    }
}

/// The length of the spot-check secret.
pub const SECRET_LEN: usize = 32;

/// The server's secret keying the choice of spot-checked points, made on first open from the
/// OS random source and kept in the database (so that a restart checks the same points).
pub(crate) async fn verify_secret(conn: &mut SqliteConnection) -> Result<Vec<u8>, StoreError> {
    // Read first: every open of a running server's database (the CLI's `user add`, a backup)
    // must not need the write lock for a secret that exists.
    const READ: &str = "SELECT value FROM secrets WHERE name = 'verify'";
    let secret: Option<Vec<u8>> = sqlx::query_scalar(READ).fetch_optional(&mut *conn).await?;
    let secret = match secret {
        Some(secret) => secret,
        None => {
            let mut fresh = [0u8; SECRET_LEN];
            rand::rngs::OsRng.fill_bytes(&mut fresh);
            // OR IGNORE: another process may have made it since the read; theirs is kept.
            sqlx::query("INSERT OR IGNORE INTO secrets (name, value) VALUES ('verify', ?)")
                .bind(&fresh[..])
                .execute(&mut *conn)
                .await?;
            sqlx::query_scalar(READ).fetch_one(&mut *conn).await?
        }
    };
    if secret.len() != SECRET_LEN {
        return Err(StoreError::Corrupt(format!(
            "the spot-check secret has {} bytes",
            secret.len()
        )));
    }
    Ok(secret)
}

/// A count or index as SQLite's integer (past i64::MAX, which no count reaches: the largest).
pub(crate) fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

/// SQLite's plan of `sql` with `binds` as `?1`, `?2`, ...: one line a step (the plan tests of
/// fence, expand and queue hold the hot statements to their indexes).
#[cfg(test)]
pub(crate) async fn query_plan(store: &Store, sql: &str, binds: &[Option<i64>]) -> Vec<String> {
    use sqlx::Row;
    let text = format!("EXPLAIN QUERY PLAN {sql}");
    let mut q = sqlx::query(&text);
    for b in binds {
        q = q.bind(*b);
    }
    let rows = q.fetch_all(store.read_pool()).await.unwrap();
    rows.iter().map(|r| r.get("detail")).collect()
}
