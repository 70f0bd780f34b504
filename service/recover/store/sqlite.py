"""The embedded session store: one SQLite file in WAL mode (the default ``RECOVER_DB``).

Why SQLite: a single server needs no database to install, and an append-only log in WAL
mode with ``synchronous=FULL`` survives a killed process and a power cut. One connection
guarded by a lock makes it safe to call from any thread (the API runs it in the thread pool,
never on the event loop). JSON is stored ASCII-escaped so that no client string can break the
encoding (:func:`recover.store.base.dumps`, shared with the PostgreSQL store).
"""

from __future__ import annotations

import sqlite3
import threading
import time
from collections.abc import Sequence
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
    StoreError,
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


class SQLiteStore:
    """The embedded :class:`Store`: one SQLite file in WAL mode.

    ``synchronous`` is ``FULL`` by default: an acknowledged step survives not only a killed
    process but also a power cut; ``NORMAL`` is faster and still survives a killed process.
    """

    def __init__(
        self, path: str | Path, *, synchronous: Literal["FULL", "NORMAL"] = "FULL"
    ) -> None:
        self.path = str(path)
        self._write_failed: str | None = None  # why the last write failed, until one succeeds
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
        if self._conn.in_transaction:
            try:
                self._conn.execute("ROLLBACK")
            except sqlite3.Error:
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
        if event.seq != expected_seq + 1:
            raise ValueError("event.seq must be expected_seq + 1")
        if not storable_id(event.session_id):
            raise SessionGoneError(event.session_id)
        data, state_text = dumps(event.data), dumps(state)
        with self._lock:
            cur = self._conn.cursor()
            try:
                cur.execute("BEGIN IMMEDIATE")
                cur.execute(
                    "UPDATE sessions SET seq = ?, state = ?, updated_at = ? "
                    "WHERE id = ? AND seq = ?",
                    (event.seq, state_text, event.at, event.session_id, expected_seq),
                )
                if cur.rowcount != 1:
                    exists = cur.execute(
                        "SELECT 1 FROM sessions WHERE id = ?", (event.session_id,)
                    ).fetchone()
                    raise (StaleSessionError if exists else SessionGoneError)(event.session_id)
                cur.execute(
                    "INSERT INTO events(session_id, seq, kind, at, data) VALUES (?, ?, ?, ?, ?)",
                    (event.session_id, event.seq, event.kind, event.at, data),
                )
                cur.execute("COMMIT")
            except StoreError:
                self._rollback()
                raise
            except sqlite3.Error as exc:
                self._rollback()
                raise self._failed(exc) from exc
            except BaseException:
                self._rollback()
                raise
            self._write_failed = None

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

