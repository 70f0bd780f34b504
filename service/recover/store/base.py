"""What every session store shares: the records, the errors and the :class:`Store` protocol.

Both backends (the embedded SQLite file and a shared PostgreSQL server) import this module
and nothing else of each other, so the service sees one contract whichever database
``RECOVER_DB`` names. The helpers at the end (JSON encoding, decoding a row, one-line error
reasons) are here so that the two backends store and read the very same bytes.
"""

from __future__ import annotations

import json
import logging
import re
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

SCHEMA_VERSION = 1

log = logging.getLogger("recover.store")

EventKind = Literal["step", "observation"]

#: What :class:`DatabaseUnusable` advises for a database *file*.
FILE_ADVICE = ("Restore it from a backup, or move it away to start with an empty one "
               "(RECOVER_DB names another file)")


class StoreError(RuntimeError):
    """Base class of persistence errors."""


class StoreWriteError(StoreError):
    """The store could not do what was asked for a reason outside the request (disk full,
    read-only file, I/O error, a database server that went away). Nothing was written; the
    API answers 503 ``store_unavailable``. A server store reconnects on its next call."""


class DatabaseUnusable(StoreError, SystemExit):
    """The database cannot be opened or used (corrupt, read-only, not a database; for a
    server: a bad URL, unreachable, authentication refused).

    Also a :class:`SystemExit` whose code is the one-line message, so ``recover serve``
    stops with that line instead of a traceback."""

    def __init__(self, path: str, reason: str, advice: str = FILE_ADVICE) -> None:
        message = f"recover: cannot use the session database {path}: {reason}. {advice}"
        super().__init__(message)
        self.code = message
        self.path = path


class SessionExistsError(StoreError):
    """A session with this id is already stored."""


class SessionGoneError(StoreError):
    """The session does not exist (never created, or deleted meanwhile)."""


class StaleSessionError(StoreError):
    """Another writer appended to the session first (optimistic concurrency check)."""


@dataclass(slots=True)
class SessionRecord:
    """A stored session.

    ``doc`` is written once at creation (task, humans, mode, initial observation, plan
    check, adopted plan). ``state`` is the snapshot after the newest event (remaining plan,
    counters, cost), rewritten in the same transaction as each append so that reading a
    session never needs a replay. ``seq`` is the number of events appended so far.
    """

    id: str
    created_at: float
    updated_at: float
    seq: int
    doc: dict[str, Any]
    state: dict[str, Any]


@dataclass(slots=True)
class EventRecord:
    """One accepted request and what the service answered (``seq`` is 1-based)."""

    session_id: str
    seq: int
    kind: str
    at: float
    data: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Store(Protocol):
    """What the service needs from persistence. Every method is blocking and thread-safe.

    A method that cannot reach or write the database raises :class:`StoreWriteError`
    (the API answers 503); the other errors below are answers about the data."""

    def create_session(self, record: SessionRecord) -> None:
        """Store a new session; :class:`SessionExistsError` if the id is taken."""

    def get_session(self, session_id: str) -> SessionRecord | None:
        """The session, or None."""

    def list_sessions(self, *, limit: int, offset: int) -> tuple[list[SessionRecord], int]:
        """A page of sessions, newest first, and the total count."""

    def append_event(
        self, event: EventRecord, *, state: dict[str, Any], expected_seq: int
    ) -> None:
        """Append ``event`` (whose seq must be ``expected_seq + 1``) and replace the state.

        :class:`SessionGoneError` if the session is gone, :class:`StaleSessionError` if its
        seq is no longer ``expected_seq``. Atomic: either both happen or neither.
        """

    def events(self, session_id: str) -> list[EventRecord]:
        """All events of a session in order (empty if none or unknown)."""

    def event_at(self, session_id: str, seq: int) -> EventRecord | None:
        """The event with this seq, or None (one indexed lookup).

        Why: a client that retries a request it already got an answer for names the seq it
        meant; the service then answers with the stored event instead of appending twice."""

    def events_since(self, session_id: str, seq: int) -> list[EventRecord]:
        """The events after ``seq`` in order (empty if none or unknown).

        Why: a worker whose cached Prolog state of a session is at ``seq`` catches up with
        what another worker appended meanwhile without reading the whole log."""

    def delete_session(self, session_id: str) -> bool:
        """Delete a session and its events; False if it did not exist."""

    def ping(self) -> bool:
        """Whether the store answers and can write (for /healthz)."""

    def close(self) -> None:
        """Release the connection(s)."""


def dumps(value: Any) -> str:
    """JSON text of a document, the same in every backend."""
    # ensure_ascii: lone surrogates and odd code points (NUL included) stay representable in
    # any encoding, and in a PostgreSQL TEXT column, which refuses NUL characters.
    return json.dumps(value, ensure_ascii=True, separators=(",", ":"), allow_nan=False)


def storable_id(session_id: str) -> bool:
    """Whether a backend can hold this session id at all: UTF-8 text without NUL
    (PostgreSQL's TEXT refuses NUL, and neither driver encodes a lone surrogate). An id that
    is not storable names no session: looking it up finds nothing, creating it is a
    ValueError — the same answers in every backend."""
    if "\x00" in session_id:
        return False
    try:
        session_id.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def session_from_row(row: Mapping[str, Any]) -> SessionRecord:
    """A :class:`SessionRecord` from a row with the columns of the ``sessions`` table."""
    return SessionRecord(
        id=row["id"],
        created_at=float(row["created_at"]),
        updated_at=float(row["updated_at"]),
        seq=int(row["seq"]),
        doc=json.loads(row["doc"]),
        state=json.loads(row["state"]),
    )


def session_or_none(row: Mapping[str, Any]) -> SessionRecord | None:
    """The record, or None (with a warning) when the row cannot be decoded: one corrupt row
    must not make every listing fail."""
    try:
        return session_from_row(row)
    except (ValueError, TypeError, KeyError, IndexError) as exc:
        log.warning("skipping corrupt session row %r: %s", _row_id(row), exc)
        return None


def event_or_none(row: Mapping[str, Any]) -> EventRecord | None:
    """The event of a row of the ``events`` table, or None (with a warning) when its data
    cannot be decoded (skipped like a corrupt session row)."""
    try:
        data = json.loads(row["data"])
    except (ValueError, TypeError) as exc:
        log.warning("skipping corrupt event %s/%s: %s", row["session_id"], row["seq"], exc)
        return None
    return EventRecord(row["session_id"], int(row["seq"]), row["kind"], float(row["at"]), data)


def reason(exc: BaseException) -> str:
    """One line saying why a database operation failed."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text[:200]


def redact(url: str) -> str:
    """A database URL without its password (for messages and logs)."""
    url = re.sub(r"(://[^:/@?#]*):[^@/?#]*@", r"\1:***@", url)
    return re.sub(r"(?i)(password=)[^&\s]*", r"\1***", url)


def _row_id(row: Mapping[str, Any]) -> str:
    try:
        return str(row["id"])
    except (IndexError, KeyError):
        return "?"


def now() -> float:
    """Wall-clock seconds since the epoch (one place, so tests could freeze it)."""
    return time.time()
