//! The embedded store: one SQLite file (WAL mode) in the data folder.
//!
//! What it keeps (see docs/server.md for the reasoning):
//! - `meta`: the scenario the server was created with (map, parameters, first fleet), the
//!   planner thresholds and the clock (epoch and speed-up), so a restart carries on as before;
//! - `ops`: the input log, one row per accepted op with its time; replaying it through a fresh
//!   [`crate::core::Core`] rebuilds requests, item states, robots, plans and the history;
//! - `answers`: the answer given to each request, under its person and `Idempotency-Key`;
//! - `credentials`: SHA-256 hashes of every token and key, with the role they grant;
//! - `people`: who may make requests;
//! - `plan_revisions`: each robot's plan at each revision (an audit trail, and a check that the
//!   replay reproduced the plans the robots were given).
//!
//! Schema changes are numbered migrations recorded in `schema_version`; [`Store::open`] applies
//! the missing ones in order inside a transaction.

use crate::ops::Op;
use rusqlite::{params, Connection, OptionalExtension, Transaction};
use std::path::Path;

/// Store errors.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// SQLite failed.
    #[error("store: {0}")]
    Sqlite(#[from] rusqlite::Error),
    /// The store's files could not be made owner-only.
    #[error("store: {0}")]
    Io(String),
    /// A stored row could not be decoded.
    #[error("store: row {what} could not be read: {why}")]
    Corrupt {
        /// Which row.
        what: String,
        /// Why.
        why: String,
    },
    /// Another server holds the store ([`StoreLock`]).
    #[error(
        "store: {path} is in use by another baton server ({holder}); stop that one first, \
         or give this one another --data folder"
    )]
    InUse {
        /// The store file.
        path: String,
        /// Who holds it, as its lock file says (`pid N`), or `unknown pid`.
        holder: String,
    },
    /// The store was written by a newer server.
    #[error("store: schema version {found} is newer than this server's {known}")]
    TooNew {
        /// Found.
        found: u32,
        /// Known.
        known: u32,
    },
}

/// The numbered migrations; index + 1 is the version each brings the schema to.
const MIGRATIONS: &[&str] = &[
    // 1: the first schema.
    "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
     CREATE TABLE ops (seq INTEGER PRIMARY KEY, t REAL NOT NULL, body TEXT NOT NULL);
     CREATE TABLE answers (
        person TEXT NOT NULL, key TEXT NOT NULL, body_hash TEXT NOT NULL,
        item TEXT NOT NULL, status INTEGER NOT NULL, answer TEXT NOT NULL,
        PRIMARY KEY (person, key));
     CREATE TABLE credentials (
        hash TEXT PRIMARY KEY, role TEXT NOT NULL, subject TEXT NOT NULL, created REAL NOT NULL);
     CREATE TABLE people (id TEXT PRIMARY KEY, name TEXT NOT NULL, created REAL NOT NULL);",
    // 2: plan revisions, for audit and replay verification.
    "CREATE TABLE plan_revisions (
        robot TEXT NOT NULL, revision INTEGER NOT NULL, t REAL NOT NULL, plan TEXT NOT NULL,
        PRIMARY KEY (robot, revision));",
];

/// The schema version this server writes.
pub const SCHEMA_VERSION: u32 = MIGRATIONS.len() as u32;

/// How hard commits wait for the disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Durability {
    /// `synchronous=FULL`: a commit survives power loss (the default).
    Full,
    /// `synchronous=NORMAL`: a commit survives the process being killed, not power loss.
    Normal,
}

/// The open store.
#[derive(Debug)]
pub struct Store {
    conn: Connection,
    /// The server's claim on the store, when opened with [`Store::open_exclusive`]: released
    /// with the store.
    _lock: Option<StoreLock>,
}

/// One server's claim on a store: an exclusive advisory lock on the file `<store>.lock` beside
/// it, held while the server's store is open.
///
/// Two servers on one store would each replay the log into their own planner and then append
/// their own ops to the same log: requests one accepted would be unknown to the other, and the
/// next replay would mix the two histories into plans neither gave. SQLite's own locks allow
/// that (each commit is atomic; the interleaving is not), so the server takes this lock before
/// it reads anything. The operating system releases it when the process ends, however it ends
/// (`kill -9` included): a stale lock cannot keep a restarted server out. Tools that only
/// read a store ([`Store::open`]) do not take it.
#[derive(Debug)]
pub struct StoreLock {
    _file: std::fs::File,
}

/// How long [`StoreLock::acquire`] waits for another server to let go (one stopping as this
/// one starts, e.g. a restart) before it gives up.
const LOCK_WAIT: std::time::Duration = std::time::Duration::from_secs(3);

impl StoreLock {
    /// The lock file of the store at `db`.
    pub fn path_of(db: &Path) -> std::path::PathBuf {
        std::path::PathBuf::from(format!("{}.lock", db.display()))
    }

    /// Takes the lock of the store at `db`, waiting up to a few seconds for a server that is
    /// stopping; writes this process's id into the lock file for the message another server
    /// would give.
    ///
    /// # Errors
    /// [`StoreError::InUse`] while another server holds it; [`StoreError::Io`] when the lock
    /// file cannot be made (its folder missing, no permission).
    pub fn acquire(db: &Path) -> Result<StoreLock, StoreError> {
        use std::io::{Read, Seek, Write};
        let path = StoreLock::path_of(db);
        let io = |e: std::io::Error| StoreError::Io(format!("{}: {e}", path.display()));
        let mut options = std::fs::OpenOptions::new();
        options.read(true).write(true).create(true).truncate(false);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            options.mode(0o600);
        }
        let mut file = options.open(&path).map_err(io)?;
        let waited = std::time::Instant::now();
        loop {
            match file.try_lock() {
                Ok(()) => break,
                Err(std::fs::TryLockError::WouldBlock) if waited.elapsed() < LOCK_WAIT => {
                    std::thread::sleep(std::time::Duration::from_millis(50));
                }
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut text = String::new();
                    let _ = file.read_to_string(&mut text);
                    let holder = match text.trim().parse::<u32>() {
                        Ok(pid) => format!("pid {pid}"),
                        Err(_) => "unknown pid".to_string(),
                    };
                    return Err(StoreError::InUse {
                        path: db.display().to_string(),
                        holder,
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
            }
        }
        file.set_len(0).map_err(io)?;
        file.rewind().map_err(io)?;
        writeln!(file, "{}", std::process::id()).map_err(io)?;
        file.flush().map_err(io)?;
        Ok(StoreLock { _file: file })
    }
}

/// A credential row.
#[derive(Clone, Debug, PartialEq)]
pub struct CredentialRow {
    /// SHA-256 of the secret, hex.
    pub hash: String,
    /// `operator`, `person` or `robot`.
    pub role: String,
    /// Person or robot id (empty for the operator).
    pub subject: String,
}

/// A stored answer to a request.
#[derive(Clone, Debug, PartialEq)]
pub struct AnswerRow {
    /// Person id.
    pub person: String,
    /// Idempotency key.
    pub key: String,
    /// Hash of the request body.
    pub body_hash: String,
    /// HTTP status given.
    pub status: u16,
    /// JSON body given.
    pub answer: String,
}

/// Makes the store file (created empty if it does not exist yet) and its `-wal` and `-shm`
/// files readable and writable by the owner only. SQLite gives the files it creates beside a
/// database the database file's permissions, so a store made here stays owner-only.
fn owner_only(path: &Path) -> Result<(), StoreError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
        let io = |e: std::io::Error| StoreError::Io(format!("{}: {e}", path.display()));
        if !path.exists() {
            std::fs::OpenOptions::new()
                .write(true)
                .create(true)
                .truncate(false)
                .mode(0o600)
                .open(path)
                .map_err(io)?;
        }
        for suffix in ["", "-wal", "-shm"] {
            let p = std::path::PathBuf::from(format!("{}{suffix}", path.display()));
            if p.exists() {
                std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).map_err(io)?;
            }
        }
    }
    let _ = path;
    Ok(())
}

impl Store {
    /// Opens (or creates) the store at `path` and brings its schema up to date.
    ///
    /// # Errors
    /// SQLite errors, or a store written by a newer server.
    pub fn open(path: &Path, durability: Durability) -> Result<Store, StoreError> {
        Store::open_with(path, durability, None)
    }

    /// [`Store::open`] for the server that will write it: first takes the store's
    /// [`StoreLock`], held until the store is dropped.
    ///
    /// # Errors
    /// As [`Store::open`], and [`StoreError::InUse`] while another server holds the store.
    pub fn open_exclusive(path: &Path, durability: Durability) -> Result<Store, StoreError> {
        let lock = StoreLock::acquire(path)?;
        Store::open_with(path, durability, Some(lock))
    }

    fn open_with(
        path: &Path,
        durability: Durability,
        lock: Option<StoreLock>,
    ) -> Result<Store, StoreError> {
        owner_only(path)?;
        let conn = Connection::open(path)?;
        conn.pragma_update(None, "journal_mode", "WAL")?;
        let sync = match durability {
            Durability::Full => "FULL",
            Durability::Normal => "NORMAL",
        };
        conn.pragma_update(None, "synchronous", sync)?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        // Checkpoints run on their own thread (see `checkpointer`), not in a commit.
        conn.pragma_update(None, "wal_autocheckpoint", 0)?;
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        let mut store = Store { conn, _lock: lock };
        store.migrate()?;
        Ok(store)
    }

    /// Starts a thread that moves the WAL into the database file every `every`, on its own
    /// connection, so commits never wait for a checkpoint. It stops when the file goes away
    /// or `stop` is set.
    pub fn checkpointer(
        path: &Path,
        every: std::time::Duration,
        stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    ) {
        let Ok(conn) = Connection::open(path) else {
            return;
        };
        let _ = conn.busy_timeout(std::time::Duration::from_millis(100));
        let _ = std::thread::Builder::new()
            .name("baton-checkpoint".into())
            .spawn(move || loop {
                std::thread::sleep(every);
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    return;
                }
                let r: rusqlite::Result<(i64, i64, i64)> =
                    conn.query_row("PRAGMA wal_checkpoint(PASSIVE)", [], |r| {
                        Ok((r.get(0)?, r.get(1)?, r.get(2)?))
                    });
                if r.is_err() {
                    return;
                }
            });
    }

    fn migrate(&mut self) -> Result<(), StoreError> {
        let tx = self.conn.transaction()?;
        tx.execute_batch("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);")?;
        let found: Option<u32> = tx
            .query_row("SELECT MAX(version) FROM schema_version", [], |r| r.get(0))
            .optional()?
            .flatten();
        let found = found.unwrap_or(0);
        if found > SCHEMA_VERSION {
            return Err(StoreError::TooNew {
                found,
                known: SCHEMA_VERSION,
            });
        }
        for (i, sql) in MIGRATIONS.iter().enumerate().skip(found as usize) {
            tx.execute_batch(sql)?;
            tx.execute(
                "INSERT INTO schema_version (version) VALUES (?1)",
                params![i as u32 + 1],
            )?;
        }
        tx.commit()?;
        Ok(())
    }

    /// The schema version of the open store.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn schema_version(&self) -> Result<u32, StoreError> {
        Ok(self
            .conn
            .query_row("SELECT MAX(version) FROM schema_version", [], |r| r.get(0))?)
    }

    /// A `meta` value.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn meta(&self, key: &str) -> Result<Option<String>, StoreError> {
        Ok(self
            .conn
            .query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
            .optional()?)
    }

    /// One `meta` value of the store at `path`, read without opening it for writing: no
    /// migration, no lock, no file created. For a look before a server opens the store (which
    /// another server may be using, perhaps an older one that a migration would surprise).
    /// `None` when the store has no such value or no `meta` table yet (a store whose first
    /// start was cut short).
    ///
    /// # Errors
    /// SQLite errors (no file at `path` among them).
    pub fn peek_meta(path: &Path, key: &str) -> Result<Option<String>, StoreError> {
        use rusqlite::OpenFlags;
        let conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )?;
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        let has_meta: bool = conn
            .query_row(
                "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = 'meta'",
                [],
                |r| r.get::<_, i64>(0),
            )
            .map(|n| n > 0)?;
        if !has_meta {
            return Ok(None);
        }
        Ok(conn
            .query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
            .optional()?)
    }

    /// Every logged op in order, with its time.
    ///
    /// # Errors
    /// SQLite errors or an undecodable row.
    pub fn ops(&self) -> Result<Vec<(f64, Op)>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT seq, t, body FROM ops ORDER BY seq")?;
        let rows = stmt.query_map([], |r| {
            Ok((
                r.get::<_, i64>(0)?,
                r.get::<_, f64>(1)?,
                r.get::<_, String>(2)?,
            ))
        })?;
        let mut out = Vec::new();
        for row in rows {
            let (seq, t, body) = row?;
            let op = serde_json::from_str(&body).map_err(|e| StoreError::Corrupt {
                what: format!("ops #{seq}"),
                why: e.to_string(),
            })?;
            out.push((t, op));
        }
        Ok(out)
    }

    /// Every stored answer.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn answers(&self) -> Result<Vec<AnswerRow>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT person, key, body_hash, status, answer FROM answers")?;
        let rows = stmt.query_map([], |r| {
            Ok(AnswerRow {
                person: r.get(0)?,
                key: r.get(1)?,
                body_hash: r.get(2)?,
                status: r.get(3)?,
                answer: r.get(4)?,
            })
        })?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    /// Every credential.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn credentials(&self) -> Result<Vec<CredentialRow>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT hash, role, subject FROM credentials")?;
        let rows = stmt.query_map([], |r| {
            Ok(CredentialRow {
                hash: r.get(0)?,
                role: r.get(1)?,
                subject: r.get(2)?,
            })
        })?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    /// Every person id.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn people(&self) -> Result<Vec<String>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT id FROM people ORDER BY created")?;
        let rows = stmt.query_map([], |r| r.get(0))?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    /// The latest stored revision of each robot's plan.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn latest_revisions(&self) -> Result<Vec<(String, u64)>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT robot, MAX(revision) FROM plan_revisions GROUP BY robot")?;
        let rows = stmt.query_map([], |r| Ok((r.get(0)?, r.get::<_, i64>(1)? as u64)))?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    /// Starts a write transaction.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn begin(&mut self) -> Result<Batch<'_>, StoreError> {
        Ok(Batch {
            tx: self.conn.transaction()?,
        })
    }
}

/// One write transaction: everything written in it becomes durable together at
/// [`Batch::commit`], or not at all.
#[derive(Debug)]
pub struct Batch<'a> {
    tx: Transaction<'a>,
}

impl Batch<'_> {
    /// Sets a `meta` value.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn set_meta(&self, key: &str, value: &str) -> Result<(), StoreError> {
        self.tx.execute(
            "INSERT INTO meta (key, value) VALUES (?1, ?2)
             ON CONFLICT(key) DO UPDATE SET value = excluded.value",
            params![key, value],
        )?;
        Ok(())
    }

    /// Appends an op to the log.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn log(&self, t: f64, op: &Op) -> Result<(), StoreError> {
        let body = serde_json::to_string(op).map_err(|e| StoreError::Corrupt {
            what: "new op".into(),
            why: e.to_string(),
        })?;
        self.tx
            .prepare_cached("INSERT INTO ops (t, body) VALUES (?1, ?2)")?
            .execute(params![t, body])?;
        Ok(())
    }

    /// Stores the answer to a request made with an idempotency key.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn answer(&self, a: &AnswerRow, item: &str) -> Result<(), StoreError> {
        self.tx
            .prepare_cached(
                "INSERT OR REPLACE INTO answers (person, key, body_hash, item, status, answer)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            )?
            .execute(params![
                a.person,
                a.key,
                a.body_hash,
                item,
                a.status,
                a.answer
            ])?;
        Ok(())
    }

    /// Stores a credential (the hash only).
    ///
    /// # Errors
    /// SQLite errors.
    pub fn credential(&self, c: &CredentialRow, t: f64) -> Result<(), StoreError> {
        self.tx.execute(
            "INSERT INTO credentials (hash, role, subject, created) VALUES (?1, ?2, ?3, ?4)",
            params![c.hash, c.role, c.subject, t],
        )?;
        Ok(())
    }

    /// Stores a person.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn person(&self, id: &str, name: &str, t: f64) -> Result<(), StoreError> {
        self.tx.execute(
            "INSERT INTO people (id, name, created) VALUES (?1, ?2, ?3)",
            params![id, name, t],
        )?;
        Ok(())
    }

    /// Stores a person unless one with this id exists.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn person_if_absent(&self, id: &str, name: &str, t: f64) -> Result<(), StoreError> {
        self.tx.execute(
            "INSERT OR IGNORE INTO people (id, name, created) VALUES (?1, ?2, ?3)",
            params![id, name, t],
        )?;
        Ok(())
    }

    /// Stores a robot's plan at a revision.
    ///
    /// # Errors
    /// SQLite errors.
    pub fn plan_revision(
        &self,
        robot: &str,
        revision: u64,
        t: f64,
        plan: &str,
    ) -> Result<(), StoreError> {
        self.tx
            .prepare_cached(
                "INSERT OR REPLACE INTO plan_revisions (robot, revision, t, plan)
                 VALUES (?1, ?2, ?3, ?4)",
            )?
            .execute(params![robot, revision as i64, t, plan])?;
        Ok(())
    }

    /// Makes everything written durable.
    ///
    /// # Errors
    /// SQLite errors (then nothing was written).
    pub fn commit(self) -> Result<(), StoreError> {
        self.tx.commit()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn migrations_are_applied_once_and_recorded() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        {
            let mut s = Store::open(&path, Durability::Normal).unwrap();
            assert_eq!(s.schema_version().unwrap(), SCHEMA_VERSION);
            let b = s.begin().unwrap();
            b.log(1.5, &Op::Tick).unwrap();
            b.set_meta("k", "v").unwrap();
            b.commit().unwrap();
        }
        let s = Store::open(&path, Durability::Normal).unwrap();
        assert_eq!(s.schema_version().unwrap(), SCHEMA_VERSION);
        assert_eq!(s.ops().unwrap(), vec![(1.5, Op::Tick)]);
        assert_eq!(s.meta("k").unwrap().as_deref(), Some("v"));
    }

    #[test]
    fn a_peek_reads_meta_without_writing_or_creating() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        // No file: an error, and still no file.
        assert!(Store::peek_meta(&path, "k").is_err());
        assert!(!path.exists());
        // An empty file (a first start cut short): no meta, and no schema made.
        std::fs::write(&path, b"").unwrap();
        assert_eq!(Store::peek_meta(&path, "k").unwrap(), None);
        assert_eq!(std::fs::metadata(&path).unwrap().len(), 0);
        // A store in use, with its WAL open: the committed value.
        let mut s = Store::open_exclusive(&path, Durability::Normal).unwrap();
        let b = s.begin().unwrap();
        b.set_meta("k", "v").unwrap();
        b.commit().unwrap();
        assert_eq!(Store::peek_meta(&path, "k").unwrap().as_deref(), Some("v"));
        assert_eq!(Store::peek_meta(&path, "other").unwrap(), None);
        // And once closed.
        drop(s);
        assert_eq!(Store::peek_meta(&path, "k").unwrap().as_deref(), Some("v"));
    }

    #[test]
    fn an_uncommitted_batch_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        let mut s = Store::open(&path, Durability::Normal).unwrap();
        {
            let b = s.begin().unwrap();
            b.log(1.0, &Op::Tick).unwrap();
            // dropped without commit: rolled back
        }
        assert!(s.ops().unwrap().is_empty());
    }
}
