"""The shared session store: a PostgreSQL database (``RECOVER_DB=postgresql://…``).

Why: several RECOVER replicas behind a load balancer must see one event log. Each replica
opens one :class:`PostgresStore`; the optimistic check of :meth:`PostgresStore.append_event`
(``UPDATE … WHERE id = %s AND seq = %s`` under PostgreSQL's row lock) lets exactly one of two
replicas that read the same seq append, and the other gets :class:`StaleSessionError` and can
retry from the new state — the same contract as the SQLite file, proved by one test suite
(tests/store/test_store_suite.py) over both.

Design:

* one connection per store, guarded by a lock (like the SQLite store): every method is
  thread-safe, and the API calls it from its thread pool. Autocommit, with an explicit
  transaction around each write, so nothing is ever left open between calls.
* every call is bounded: ``connect_timeout``, TCP keepalives and ``tcp_user_timeout`` (a
  server that vanished), ``statement_timeout`` and ``lock_timeout`` on the server. A URL may
  set its own values; ours are defaults only.
* a lost connection (server restarted, network cut, a statement that timed out) makes the
  call raise :class:`StoreWriteError` (the API answers 503 and nothing is acknowledged); the
  next call reconnects. Writes are never retried behind the caller's back: a commit whose
  answer was lost could otherwise be appended twice.
* documents are the same ASCII-escaped JSON text as in SQLite, in TEXT columns (JSONB would
  reorder keys and refuse lone surrogates). Tables are prefixed ``recover_`` so that the
  store can live in a database shared with other applications.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any, TypeVar

import psycopg
from psycopg import errors as pg_errors
from psycopg.conninfo import conninfo_to_dict, make_conninfo
from psycopg.rows import dict_row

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
    now,
    reason,
    redact,
    session_or_none,
    storable_id,
)

T = TypeVar("T")

#: What :class:`DatabaseUnusable` advises for a server that cannot be used.
SERVER_ADVICE = ("Check that the PostgreSQL server runs and that RECOVER_DB "
                 "(postgresql://user:password@host:port/database) names a database this "
                 "user may create tables in")

#: Connection parameters used unless the URL sets them (libpq names; seconds unless noted).
CONNECT_DEFAULTS: dict[str, str] = {
    "connect_timeout": "5",
    "application_name": "recover",
    "keepalives": "1",
    "keepalives_idle": "10",
    "keepalives_interval": "5",
    "keepalives_count": "3",
    "tcp_user_timeout": "30000",  # milliseconds: unacknowledged data to a vanished server
}

#: Serialises schema creation of replicas starting together (CREATE TABLE IF NOT EXISTS
#: alone races in PostgreSQL); an arbitrary constant, "RECOVER\0" in ASCII.
_SCHEMA_LOCK = 0x5245434F56455200

_SCHEMA: tuple[str, ...] = (
    """CREATE TABLE IF NOT EXISTS recover_meta (
         key   TEXT PRIMARY KEY,
         value TEXT NOT NULL)""",
    """CREATE TABLE IF NOT EXISTS recover_sessions (
         id         TEXT PRIMARY KEY,
         created_at DOUBLE PRECISION NOT NULL,
         updated_at DOUBLE PRECISION NOT NULL,
         seq        BIGINT NOT NULL DEFAULT 0,
         doc        TEXT NOT NULL,
         state      TEXT NOT NULL)""",
    """CREATE TABLE IF NOT EXISTS recover_events (
         session_id TEXT NOT NULL REFERENCES recover_sessions(id) ON DELETE CASCADE,
         seq        BIGINT NOT NULL,
         kind       TEXT NOT NULL,
         at         DOUBLE PRECISION NOT NULL,
         data       TEXT NOT NULL,
         PRIMARY KEY (session_id, seq))""",
    # Exactly the order of list_sessions, so a page is an index range scan.
    ("CREATE INDEX IF NOT EXISTS recover_sessions_by_time "
     "ON recover_sessions(created_at DESC, id)"),
)

#: What _SCHEMA creates (checked before creating anything).
_SCHEMA_OBJECTS = ("recover_meta", "recover_sessions", "recover_events",
                   "recover_sessions_by_time")

_EVENT_COLUMNS = "session_id, seq, kind, at, data"


class PostgresStore:
    """A :class:`~recover.store.base.Store` in a PostgreSQL database (psycopg 3).

    ``url`` is a libpq URL (``postgresql://user:password@host:port/database?param=value``).
    ``statement_timeout_s`` bounds every statement on the server (and ``lock_timeout`` the
    wait for a row another replica is writing); past it the call raises
    :class:`StoreWriteError`. Opening creates the tables if needed; a bad URL, an
    unreachable server, refused credentials or a newer schema raise
    :class:`DatabaseUnusable` (one line).
    """

    def __init__(self, url: str, *, statement_timeout_s: float = 30.0) -> None:
        self.path = redact(url)  # shown in messages, like SQLiteStore.path
        self._timeout_ms = max(1, int(statement_timeout_s * 1000))
        self._lock = threading.Lock()
        self._conn: psycopg.Connection[dict[str, Any]] | None = None
        self._write_failed: str | None = None  # why the last call failed, until a write works
        self._opening = True  # failures while opening are DatabaseUnusable: one line, no log
        self._closed = False  # a closed store never reconnects behind its owner's back
        try:
            params = conninfo_to_dict(url)
            self._conninfo = make_conninfo(
                url, **{k: v for k, v in CONNECT_DEFAULTS.items() if k not in params})
        except psycopg.Error as exc:
            raise DatabaseUnusable(self.path, f"not a valid PostgreSQL URL ({reason(exc)})",
                                   SERVER_ADVICE) from None
        try:
            with self._lock:
                conn = self._live()
                self._create_schema(conn)
        except DatabaseUnusable:
            self._drop()
            raise
        except (psycopg.Error, StoreWriteError) as exc:
            self._drop()
            cause = exc.__cause__ if isinstance(exc, StoreWriteError) and exc.__cause__ else exc
            raise DatabaseUnusable(self.path, reason(cause), SERVER_ADVICE) from None
        self._opening = False

    # -- the connection -------------------------------------------------------------------
    def _live(self) -> psycopg.Connection[dict[str, Any]]:
        """The open connection, (re)connecting if there is none (call under the lock)."""
        if self._closed:
            raise StoreWriteError(f"the store of {self.path} is closed")
        if self._conn is not None and not self._conn.closed and not self._conn.broken:
            return self._conn
        self._drop()
        try:
            conn = psycopg.connect(self._conninfo, autocommit=True, row_factory=dict_row)
        except psycopg.Error as exc:
            raise self._failed(exc, connecting=True) from exc
        try:
            conn.execute("SELECT set_config('statement_timeout', %s, false), "
                         "set_config('lock_timeout', %s, false)",
                         (str(self._timeout_ms), str(self._timeout_ms)))
        except psycopg.Error as exc:
            conn.close()
            raise self._failed(exc) from exc
        self._conn = conn
        return conn

    def _drop(self) -> None:
        """Forget the connection (closed quietly) so that the next call reconnects."""
        conn, self._conn = self._conn, None
        if conn is not None:
            try:
                conn.close()
            except psycopg.Error:  # pragma: no cover - closing a dead socket
                pass

    def _failed(self, exc: psycopg.Error, *, connecting: bool = False) -> StoreWriteError:
        """Record a failed call (for /healthz), drop a connection that may be unusable, and
        wrap the error."""
        self._write_failed = reason(exc)
        if connecting or isinstance(exc, (psycopg.OperationalError, psycopg.InterfaceError)):
            self._drop()
        what = "reach" if connecting else "use"
        if not self._opening:
            log.error("store call failed on %s: %s", self.path, self._write_failed)
        return StoreWriteError(f"cannot {what} {self.path}: {self._write_failed}")

    def _call(self, work: Callable[[psycopg.Connection[dict[str, Any]]], T], *,
              write: bool = False) -> T:
        """Run ``work`` on the live connection under the lock; a database error becomes
        :class:`StoreWriteError` (answers about the data — StoreError — pass through)."""
        with self._lock:
            conn = self._live()
            try:
                result = work(conn)
            except StoreError:
                raise
            except psycopg.Error as exc:
                raise self._failed(exc) from exc
            if write:
                self._write_failed = None
            return result

    def _create_schema(self, conn: psycopg.Connection[dict[str, Any]]) -> None:
        """Create what is missing and check the schema version. A schema that is complete
        already is not touched, so a user with read/write rights only (no CREATE) can run
        the service once an administrator (or a first start) created it."""
        with conn.transaction():
            conn.execute("SELECT pg_advisory_xact_lock(%s)", (_SCHEMA_LOCK,))
            present = conn.execute(
                "SELECT " + " AND ".join(f"to_regclass('{name}') IS NOT NULL"
                                         for name in _SCHEMA_OBJECTS) + " AS ok").fetchone()
            if not (present and present["ok"]):
                for statement in _SCHEMA:
                    conn.execute(statement)
            row = conn.execute(
                "SELECT value FROM recover_meta WHERE key = 'schema_version'").fetchone()
            if row is None:
                conn.execute("INSERT INTO recover_meta(key, value) VALUES ('schema_version', %s)",
                             (str(SCHEMA_VERSION),))
            elif int(row["value"]) > SCHEMA_VERSION:
                raise DatabaseUnusable(
                    self.path, f"it was written by a newer RECOVER "
                    f"(schema {row['value']} > {SCHEMA_VERSION})",
                    "Run that RECOVER version or a newer one, or point RECOVER_DB at another "
                    "database")

    # -- Store ------------------------------------------------------------------------------
    def create_session(self, record: SessionRecord) -> None:
        if not storable_id(record.id):
            raise ValueError("a session id must be UTF-8 text without NUL")
        params = (record.id, record.created_at, record.updated_at, record.seq,
                  dumps(record.doc), dumps(record.state))

        def work(conn: psycopg.Connection[dict[str, Any]]) -> None:
            cur = conn.execute(
                "INSERT INTO recover_sessions(id, created_at, updated_at, seq, doc, state) "
                "VALUES (%s, %s, %s, %s, %s, %s) ON CONFLICT (id) DO NOTHING", params)
            if cur.rowcount != 1:
                raise SessionExistsError(record.id)

        self._call(work, write=True)

    def get_session(self, session_id: str) -> SessionRecord | None:
        if not storable_id(session_id):
            return None
        row = self._call(lambda conn: conn.execute(
            "SELECT * FROM recover_sessions WHERE id = %s", (session_id,)).fetchone())
        return None if row is None else session_or_none(row)

    def list_sessions(self, *, limit: int, offset: int) -> tuple[list[SessionRecord], int]:
        def work(conn: psycopg.Connection[dict[str, Any]]) -> tuple[list[Any], int]:
            with conn.transaction():  # one snapshot: the page and the total agree
                conn.execute("SET TRANSACTION ISOLATION LEVEL REPEATABLE READ READ ONLY")
                rows = conn.execute(
                    "SELECT * FROM recover_sessions ORDER BY created_at DESC, id "
                    "LIMIT %s OFFSET %s", (limit, offset)).fetchall()
                total = conn.execute("SELECT count(*) AS n FROM recover_sessions").fetchone()
            return rows, int(total["n"]) if total else 0

        rows, total = self._call(work)
        return [rec for r in rows if (rec := session_or_none(r)) is not None], total

    def append_event(
        self, event: EventRecord, *, state: dict[str, Any], expected_seq: int
    ) -> None:
        if event.seq != expected_seq + 1:
            raise ValueError("event.seq must be expected_seq + 1")
        if not storable_id(event.session_id):
            raise SessionGoneError(event.session_id)
        data, state_text = dumps(event.data), dumps(state)

        def work(conn: psycopg.Connection[dict[str, Any]]) -> None:
            try:
                with conn.transaction():
                    # A concurrent appender holds the row lock until it commits; then this
                    # UPDATE re-reads the row, finds the new seq and matches nothing.
                    cur = conn.execute(
                        "UPDATE recover_sessions SET seq = %s, state = %s, updated_at = %s "
                        "WHERE id = %s AND seq = %s",
                        (event.seq, state_text, event.at, event.session_id, expected_seq))
                    if cur.rowcount != 1:
                        exists = conn.execute("SELECT 1 FROM recover_sessions WHERE id = %s",
                                              (event.session_id,)).fetchone()
                        raise (StaleSessionError if exists else SessionGoneError)(
                            event.session_id)
                    conn.execute(
                        f"INSERT INTO recover_events({_EVENT_COLUMNS}) "
                        "VALUES (%s, %s, %s, %s, %s)",
                        (event.session_id, event.seq, event.kind, event.at, data))
            except pg_errors.UniqueViolation as exc:  # a writer that bypassed the seq check
                raise StaleSessionError(event.session_id) from exc
            except pg_errors.ForeignKeyViolation as exc:  # deleted between the two statements
                raise SessionGoneError(event.session_id) from exc

        self._call(work, write=True)

    def events(self, session_id: str) -> list[EventRecord]:
        return self._events(f"SELECT {_EVENT_COLUMNS} FROM recover_events "
                            "WHERE session_id = %s ORDER BY seq", (session_id,))

    def event_at(self, session_id: str, seq: int) -> EventRecord | None:
        found = self._events(  # the primary key (session_id, seq): one index lookup
            f"SELECT {_EVENT_COLUMNS} FROM recover_events WHERE session_id = %s AND seq = %s",
            (session_id, seq))
        return found[0] if found else None

    def events_since(self, session_id: str, seq: int) -> list[EventRecord]:
        return self._events(f"SELECT {_EVENT_COLUMNS} FROM recover_events "
                            "WHERE session_id = %s AND seq > %s ORDER BY seq",
                            (session_id, seq))

    def _events(self, sql: str, params: tuple[Any, ...]) -> list[EventRecord]:
        if not storable_id(params[0]):
            return []
        rows = self._call(lambda conn: conn.execute(sql, params).fetchall())
        return [ev for r in rows if (ev := event_or_none(r)) is not None]

    def delete_session(self, session_id: str) -> bool:
        if not storable_id(session_id):
            return False

        def work(conn: psycopg.Connection[dict[str, Any]]) -> bool:
            with conn.transaction():  # the events go with it (ON DELETE CASCADE)
                cur = conn.execute("DELETE FROM recover_sessions WHERE id = %s", (session_id,))
                return cur.rowcount == 1

        return self._call(work, write=True)

    def ping(self) -> bool:
        """Whether the server answers *and* accepts writes (for /healthz).

        The write probe upserts a row and rolls it back (a read-only standby or a full disk
        fails it); after a failed call it commits instead, so health comes back only once
        the store demonstrably writes again. Bounded: the lock is waited for at most 1 s,
        and the probe has a 1 s statement timeout."""
        if not self._lock.acquire(timeout=1.0):
            return False
        try:
            conn = self._live()
            commit = self._write_failed is not None
            with conn.transaction():
                conn.execute("SET LOCAL statement_timeout = 1000")
                conn.execute(
                    "INSERT INTO recover_meta(key, value) VALUES ('healthz_probe', %s) "
                    "ON CONFLICT (key) DO UPDATE SET value = EXCLUDED.value", (repr(now()),))
                if not commit:
                    raise psycopg.Rollback()  # leaves the block quietly, nothing kept
            self._write_failed = None
            return True
        except StoreWriteError:
            return False
        except psycopg.Error as exc:
            self._failed(exc)
            return False
        finally:
            self._lock.release()

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self._drop()
