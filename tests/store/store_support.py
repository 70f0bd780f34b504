"""The ``Backend`` of the store suite: one database of one Store implementation.

Why a class of its own (not in conftest.py): test modules import it by name, and every test
directory has a module called ``conftest``.
"""

from __future__ import annotations

import sqlite3
from typing import Any

from pg_support import PgServer
from recover.store import Store, open_store

#: The tables of each backend (the PostgreSQL ones are prefixed: a shared database).
TABLES = {
    "sqlite": {"meta": "meta", "sessions": "sessions", "events": "events"},
    "postgres": {"meta": "recover_meta", "sessions": "recover_sessions",
                 "events": "recover_events"},
}


class Backend:
    """One database of one backend: open stores on it, and reach it with raw SQL."""

    def __init__(self, name: str, target: str, server: PgServer | None = None) -> None:
        self.name = name
        self.target = target
        self.server = server
        self.opened: list[Store] = []

    def open(self) -> Store:
        """Another store on this database (closed at the end of the test)."""
        store = open_store(self.target, synchronous="NORMAL")
        self.opened.append(store)
        return store

    def table(self, role: str) -> str:
        return TABLES[self.name][role]

    def sql(self, statement: str, params: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
        """Run one statement on a connection of its own (committed). ``{sessions}``,
        ``{events}`` and ``{meta}`` name the backend's tables; parameters are ``%s``."""
        text = statement
        for role, name in TABLES[self.name].items():
            text = text.replace("{" + role + "}", name)
        if self.name == "sqlite":
            conn = sqlite3.connect(self.target)
            try:
                cur = conn.execute(text.replace("%s", "?"), params)
                rows = cur.fetchall()
                conn.commit()
                return rows
            finally:
                conn.close()
        import psycopg

        with psycopg.connect(self.target, autocommit=True) as pconn:
            pcur = pconn.execute(text, params)
            return pcur.fetchall() if pcur.description else []

    def close_all(self) -> None:
        for store in self.opened:
            try:
                store.close()
            except Exception:  # noqa: BLE001 - a test may have closed it already
                pass
