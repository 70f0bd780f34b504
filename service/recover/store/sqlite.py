"""The embedded session store: one SQLite file in WAL mode (the default ``RECOVER_DB``).

Why SQLite: a single server needs no database to install, and an append-only log in WAL
mode with ``synchronous=FULL`` survives a killed process and a power cut. One connection
guarded by a lock makes it safe to call from any thread (the API runs it in the thread pool,
never on the event loop). JSON is stored ASCII-escaped so that no client string can break the
encoding (:func:`recover.store.base.dumps`, shared with the PostgreSQL store).

Group commit. The fsync of a commit is the dearest part of a step (docs/PERFORMANCE.md), so
appends that arrive while another one is being committed are committed *together*: each
append joins a queue, and whichever thread holds the connection next writes every queued
append in one transaction (one savepoint each) and commits once — one fsync for the batch.
Every caller still returns only after its own append is committed (durable as the
``synchronous`` setting promises), and each append keeps its own optimistic seq check: a stale
or vanished session fails that append alone, its batch-mates commit. A lone append is a batch
of one, exactly the old one-transaction-per-append behaviour.

``synchronous`` (``RECOVER_DB_SYNCHRONOUS``): ``FULL`` (default) fsyncs the WAL at every
commit, so an acknowledged step survives a killed process, an OS crash and a power cut.
``NORMAL`` fsyncs only at checkpoints: an acknowledged step still survives a killed process
(the WAL is in the OS's page cache), but the last commits before an OS crash or power cut may
be lost — the database stays consistent, those sessions simply end a few steps earlier.
"""

from __future__ import annotations

import sqlite3
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from recover.store.base import (
    SCHEMA_VERSION,
    DatabaseUnusable,
    EventRecord,
    SessionExistsError,
    SessionGoneError,
    SessionRecord,
    StaleSessionError,
    StoreWriteError,
    dumps,
    event_or_none,
    log,
    reason,
    session_or_none,
    storable_id,
)

_SCHEMA: Sequence[str] = (
    """CREATE TABLE IF NOT EXISTS meta (
         key   TEXT PRIMARY KEY,
         value TEXT NOT NULL)""",
    """CREATE TABLE IF NOT EXISTS sessions (
         id         TEXT PRIMARY KEY,
         created_at REAL NOT NULL,
         updated_at REAL NOT NULL,
         seq        INTEGER NOT NULL DEFAULT 0,
         doc        TEXT NOT NULL,
         state      TEXT NOT NULL)""",
    """CREATE TABLE IF NOT EXISTS events (
         session_id TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
         seq        INTEGER NOT NULL,
         kind       TEXT NOT NULL,
         at         REAL NOT NULL,
         data       TEXT NOT NULL,
         PRIMARY KEY (session_id, seq)) WITHOUT ROWID""",
    "CREATE INDEX IF NOT EXISTS sessions_by_time ON sessions(created_at)",
)


#: The ``synchronous`` modes a store may be opened with (``RECOVER_DB_SYNCHRONOUS``).
Synchronous = Literal["FULL", "NORMAL"]


@dataclass(eq=False)
class _Append:
    """One queued :meth:`SQLiteStore.append_event`, until a committing thread resolves it.

    ``done`` is set (under the connection lock) once the batch holding it committed or
    failed; ``error`` is then what the caller raises, None for a committed append.
    """

    event: EventRecord
    expected_seq: int
    data: str
    state: str
    done: bool = False
    error: BaseException | None = field(default=None, repr=False)


class SQLiteStore:
    """The embedded :class:`Store`: one SQLite file in WAL mode, appends group-committed.

    ``synchronous`` is ``FULL`` by default: an acknowledged step survives not only a killed
    process but also a power cut; ``NORMAL`` is faster and still survives a killed process
    (module docstring: the trade-off, and how concurrent appends share one commit).
    """

    def __init__(self, path: str | Path, *, synchronous: Synchronous = "FULL") -> None:
        if synchronous not in ("FULL", "NORMAL"):  # it becomes PRAGMA text: never anything else
            raise ValueError(f"synchronous must be FULL or NORMAL, not {synchronous!r}")
        self.path = str(path)
        self.synchronous: Synchronous = synchronous
        self._write_failed: str | None = None  # why the last write failed, until one succeeds
        self._queue: list[_Append] = []  # appends waiting for the next commit
        self._queue_lock = threading.Lock()  # guards _queue only (held for a list operation)
        #: Commits and appends written so far (group commit: appends / commits >= 1).
        self.commits = 0
        self.appends = 0
        try:
            self._open(synchronous)
        except DatabaseUnusable:
            raise
        except (sqlite3.DatabaseError, OSError, ValueError) as exc:
            raise DatabaseUnusable(self.path, reason(exc)) from None

    def _open(self, synchronous: str) -> None:
        if self.path != ":memory:":
            Path(self.path).expanduser().resolve().parent.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        self._conn = sqlite3.connect(
            self.path, check_same_thread=False, isolation_level=None, timeout=30.0
        )
        self._conn.row_factory = sqlite3.Row
        with self._lock:
            cur = self._conn.cursor()
            if self.path != ":memory:":
                cur.execute("PRAGMA journal_mode=WAL")
            cur.execute(f"PRAGMA synchronous={synchronous}")
            cur.execute("PRAGMA foreign_keys=ON")
            cur.execute("PRAGMA busy_timeout=30000")
            cur.execute("BEGIN IMMEDIATE")
            try:
                for statement in _SCHEMA:
                    cur.execute(statement)
                row = cur.execute(
                    "SELECT value FROM meta WHERE key='schema_version'"
                ).fetchone()
                if row is None:
                    cur.execute(
                        "INSERT INTO meta(key, value) VALUES ('schema_version', ?)",
                        (str(SCHEMA_VERSION),),
                    )
                elif int(row["value"]) > SCHEMA_VERSION:
                    raise DatabaseUnusable(
                        self.path, f"it was written by a newer RECOVER "
                        f"(schema {row['value']} > {SCHEMA_VERSION})"
                    )
                cur.execute("COMMIT")
            except BaseException:
                self._rollback()
                raise

    def _rollback(self) -> None:
        """Roll back if a transaction is still open. SQLite may already have rolled it
        back itself (a full disk does), and a second ROLLBACK would raise "no transaction
        is active" and hide the error that matters."""
        try:
            if self._conn.in_transaction:
                self._conn.execute("ROLLBACK")
        except sqlite3.Error:  # a closed connection, too: nothing left to roll back
            log.warning("ROLLBACK failed", exc_info=True)

    def _failed(self, exc: sqlite3.Error) -> StoreWriteError:
        """Record a failed write (for /healthz) and wrap it."""
        self._write_failed = reason(exc)
        log.error("store write failed on %s: %s", self.path, self._write_failed)
        return StoreWriteError(f"cannot write to {self.path}: {self._write_failed}")

    # -- Store --------------------------------------------------------------------------
    def create_session(self, record: SessionRecord) -> None:
        if not storable_id(record.id):
            raise ValueError("a session id must be UTF-8 text without NUL")
        doc, state = dumps(record.doc), dumps(record.state)
        with self._lock:
            try:
                self._conn.execute(
                    "INSERT INTO sessions(id, created_at, updated_at, seq, doc, state) "
                    "VALUES (?, ?, ?, ?, ?, ?)",
                    (record.id, record.created_at, record.updated_at, record.seq, doc, state),
                )
            except sqlite3.IntegrityError as exc:
                raise SessionExistsError(record.id) from exc
            except sqlite3.Error as exc:
                self._rollback()
                raise self._failed(exc) from exc
            self._write_failed = None

    def get_session(self, session_id: str) -> SessionRecord | None:
        if not storable_id(session_id):
            return None
        with self._lock:
            row = self._conn.execute(
                "SELECT * FROM sessions WHERE id = ?", (session_id,)
            ).fetchone()
        return None if row is None else session_or_none(row)

    def list_sessions(self, *, limit: int, offset: int) -> tuple[list[SessionRecord], int]:
        with self._lock:
            rows = self._conn.execute(
                "SELECT * FROM sessions ORDER BY created_at DESC, id LIMIT ? OFFSET ?",
                (limit, offset),
            ).fetchall()
            total = self._conn.execute("SELECT COUNT(*) FROM sessions").fetchone()[0]
        records = [rec for r in rows if (rec := session_or_none(r)) is not None]
        return records, int(total)

    def append_event(
        self, event: EventRecord, *, state: dict[str, Any], expected_seq: int
    ) -> None:
        """Append ``event`` and replace the state, if the session is still at ``expected_seq``.

        Returns once the append is committed — in a transaction of its own or together with
        the appends queued meanwhile (group commit, module docstring). Raises
        :class:`StaleSessionError` / :class:`SessionGoneError` for this append alone, and
        :class:`StoreWriteError` when the database cannot write it.
        """
        if event.seq != expected_seq + 1:
            raise ValueError("event.seq must be expected_seq + 1")
        if not storable_id(event.session_id):
            raise SessionGoneError(event.session_id)
        mine = _Append(event, expected_seq, dumps(event.data), dumps(state))
        with self._queue_lock:
            self._queue.append(mine)
        with self._lock:  # while we wait here, the holder may commit our append with its own
            if not mine.done:
                with self._queue_lock:
                    batch, self._queue = self._queue, []
                self._commit(batch)
        if mine.error is not None:
            raise mine.error

    def _commit(self, batch: list[_Append]) -> None:
        """Write ``batch`` in one transaction and commit once; resolve every append in it.

        Called with the connection lock held. Each append runs in a savepoint: a seq check
        that fails, or a statement that fails while the transaction survives (a constraint,
        a trigger), undoes that append only. A failure of the transaction itself (BEGIN,
        COMMIT, SQLite rolling back on its own, e.g. on a full disk) fails every append of
        the batch that was not already refused.
        """
        try:
            cur = self._conn.cursor()
            cur.execute("BEGIN IMMEDIATE")
            written = sum(self._write_one(cur, item) for item in batch)
            cur.execute("COMMIT")
        except sqlite3.Error as exc:
            self._rollback()
            failed = self._failed(exc)
            for item in batch:  # one exception object per caller: each raises its own
                if item.error is None:
                    item.error = StoreWriteError(str(failed))
        except BaseException as exc:  # an interrupt: nothing of the batch is committed
            self._rollback()
            for item in batch:
                if item.error is None:
                    item.error = StoreWriteError(
                        f"cannot write to {self.path}: interrupted ({type(exc).__name__})")
            raise
        else:
            self.commits += 1
            self.appends += written
            if written:
                self._write_failed = None
        finally:
            for item in batch:
                item.done = True

    def _write_one(self, cur: sqlite3.Cursor, item: _Append) -> bool:
        """Write one append in a savepoint of the open transaction.

        False (and ``item.error`` set) when it is refused or its statement fails; a failure
        that ends the whole transaction is raised, for :meth:`_commit` to fail the batch.
        """
        ev = item.event
        cur.execute("SAVEPOINT append")
        try:
            cur.execute(
                "UPDATE sessions SET seq = ?, state = ?, updated_at = ? "
                "WHERE id = ? AND seq = ?",
                (ev.seq, item.state, ev.at, ev.session_id, item.expected_seq),
            )
            if cur.rowcount != 1:
                exists = cur.execute(
                    "SELECT 1 FROM sessions WHERE id = ?", (ev.session_id,)
                ).fetchone()
                item.error = (StaleSessionError if exists else SessionGoneError)(ev.session_id)
            else:
                cur.execute(
                    "INSERT INTO events(session_id, seq, kind, at, data) VALUES (?, ?, ?, ?, ?)",
                    (ev.session_id, ev.seq, ev.kind, ev.at, item.data),
                )
        except sqlite3.Error as exc:
            if not self._conn.in_transaction:
                raise
            item.error = self._failed(exc)
        if item.error is None:
            cur.execute("RELEASE append")
            return True
        cur.execute("ROLLBACK TO append")
        cur.execute("RELEASE append")
        return False

    def events(self, session_id: str) -> list[EventRecord]:
        return self._events(
            "SELECT * FROM events WHERE session_id = ? ORDER BY seq", (session_id,))

    def event_at(self, session_id: str, seq: int) -> EventRecord | None:
        found = self._events(  # the primary key (session_id, seq): one index lookup
            "SELECT * FROM events WHERE session_id = ? AND seq = ?", (session_id, seq))
        return found[0] if found else None

    def events_since(self, session_id: str, seq: int) -> list[EventRecord]:
        return self._events(
            "SELECT * FROM events WHERE session_id = ? AND seq > ? ORDER BY seq",
            (session_id, seq))

    def _events(self, sql: str, params: tuple[Any, ...]) -> list[EventRecord]:
        if not storable_id(params[0]):
            return []
        with self._lock:
            rows = self._conn.execute(sql, params).fetchall()
        return [ev for r in rows if (ev := event_or_none(r)) is not None]

    def delete_session(self, session_id: str) -> bool:
        if not storable_id(session_id):
            return False
        with self._lock:
            cur = self._conn.cursor()
            try:
                cur.execute("BEGIN IMMEDIATE")
                cur.execute("DELETE FROM events WHERE session_id = ?", (session_id,))
                cur.execute("DELETE FROM sessions WHERE id = ?", (session_id,))
                gone = cur.rowcount == 1
                cur.execute("COMMIT")
            except sqlite3.Error as exc:
                self._rollback()
                raise self._failed(exc) from exc
            except BaseException:
                self._rollback()
                raise
        return gone

    def ping(self) -> bool:
        """Whether the store can read *and* write (for /healthz).

        The write probe inserts a row and rolls it back (no fsync, nothing kept); SQLite
        needs a free page for it, so a database that cannot grow fails it. After a real
        write failed, the probe commits a write instead: health comes back only once the
        store demonstrably writes again. Never waits long for the lock (a probe must
        answer fast; a store held that long is reported down).
        """
        if not self._lock.acquire(timeout=1.0):
            return False
        try:
            self._conn.execute("SELECT 1").fetchone()
            self._conn.execute("BEGIN IMMEDIATE")
            try:
                self._conn.execute(
                    "INSERT OR REPLACE INTO meta(key, value) VALUES ('healthz_probe', ?)",
                    (repr(time.time()) + " " * 16384,))
                if self._write_failed is not None:
                    self._conn.execute("DELETE FROM meta WHERE key = 'healthz_probe'")
                    self._conn.execute("COMMIT")
                    self._write_failed = None
            finally:
                self._rollback()
        except sqlite3.Error as exc:
            self._write_failed = self._write_failed or reason(exc)
            return False
        finally:
            self._lock.release()
        return True

    def close(self) -> None:
        with self._lock:
            self._conn.close()

