"""Session persistence: an append-only event log per session, behind a small protocol.

Why an event log: the service must survive a crash (SIGKILL included) and continue every
session with the same verdicts. The Prolog world state of a session is rebuilt by replaying
its logged requests (INTERNALS.md §7), so the log is the truth and the Prolog state a cache.
Every accepted request is appended *before* its response is sent; nothing acknowledged is
lost.

The :class:`Store` protocol (:mod:`recover.store.base`) is deliberately small, and two
backends implement it with the same semantics — an append names the sequence number it
expects, and a concurrent writer that got there first makes it fail with
:class:`StaleSessionError` instead of silently interleaving two histories:

* :class:`SQLiteStore` (:mod:`recover.store.sqlite`), the embedded default: one file;
* :class:`PostgresStore` (:mod:`recover.store.postgres`), a database shared by several
  replicas (``RECOVER_DB=postgresql://…``; needs the ``postgres`` extra, psycopg 3, which is
  imported only when such a URL is opened).

:func:`open_store` picks one from the ``RECOVER_DB`` value.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from recover.store.base import (
    FILE_ADVICE,
    SCHEMA_VERSION,
    DatabaseUnusable,
    EventKind,
    EventRecord,
    SessionExistsError,
    SessionGoneError,
    SessionRecord,
    StaleSessionError,
    Store,
    StoreError,
    StoreWriteError,
    dumps,
    log,
    now,
    reason,
    redact,
)
from recover.store.sqlite import SQLiteStore

if TYPE_CHECKING:
    from recover.store.postgres import PostgresStore

__all__ = [
    "FILE_ADVICE",
    "SCHEMA_VERSION",
    "DatabaseUnusable",
    "EventKind",
    "EventRecord",
    "PostgresStore",
    "POSTGRES_SCHEMES",
    "SQLiteStore",
    "SessionExistsError",
    "SessionGoneError",
    "SessionRecord",
    "StaleSessionError",
    "Store",
    "StoreError",
    "StoreWriteError",
    "log",
    "now",
    "open_store",
    "redact",
    "url_scheme",
]

#: URL schemes that name a PostgreSQL database (libpq accepts both).
POSTGRES_SCHEMES: tuple[str, ...] = ("postgresql", "postgres")

_SCHEME = re.compile(r"^\s*([A-Za-z][A-Za-z0-9+.-]*)://")

# The old module's private names, for any caller that reached for them.
_dumps, _reason = dumps, reason


def url_scheme(target: str) -> str | None:
    """The scheme of a database URL (lower case), or None for a file path."""
    m = _SCHEME.match(target)
    return m.group(1).lower() if m else None


def open_store(target: str | Path, *,
               synchronous: Literal["FULL", "NORMAL"] = "FULL") -> Store:
    """The store that ``target`` (the ``RECOVER_DB`` value) names.

    ``postgresql://…`` or ``postgres://…``: a :class:`PostgresStore`; any other URL is
    refused; anything else is a SQLite file (or ``:memory:``), opened with ``synchronous``.
    Whatever cannot be opened raises :class:`DatabaseUnusable` — a ``SystemExit`` with one
    line — so that ``recover serve`` stops with that line, for a file and a server alike.
    """
    text = str(target)
    scheme = url_scheme(text)
    if scheme is None:
        return SQLiteStore(target, synchronous=synchronous)
    if scheme not in POSTGRES_SCHEMES:
        raise DatabaseUnusable(
            text.split("://", 1)[0] + "://…",
            f"the URL scheme '{scheme}://' is not supported",
            "RECOVER_DB takes a SQLite file path or a postgresql://user@host:port/database URL")
    try:
        from recover.store.postgres import PostgresStore
    except ImportError as exc:  # psycopg missing: the optional extra is not installed
        raise DatabaseUnusable(
            redact(text), f"the PostgreSQL driver is not installed ({exc.name or exc})",
            "Install it with pip install 'recover[postgres]' (psycopg 3), or set RECOVER_DB "
            "to a SQLite file") from None
    return PostgresStore(text.strip())


def __getattr__(name: str) -> Any:
    """``from recover.store import PostgresStore`` imports psycopg only when asked."""
    if name == "PostgresStore":
        from recover.store.postgres import PostgresStore

        return PostgresStore
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

