"""Fixtures of the scale-out tests (tests/scale): a database per backend, server pairs.

``backend_db`` is a fresh database of each backend — a SQLite file and a database on a real
PostgreSQL server (tests/pg_support.py; skipped, saying why, where PostgreSQL is missing).
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

_HERE = Path(__file__).resolve().parent
for _p in (_HERE, _HERE.parent, _HERE.parent / "api", _HERE.parents[1] / "bench"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))
try:  # a source checkout that was not `pip install -e`d still runs its tests
    import recover  # noqa: F401
except ImportError:  # pragma: no cover
    sys.path[:0] = [str(_HERE.parents[1] / "service"), str(_HERE.parents[1] / "clients")]

from scale_support import Serve, serving  # noqa: E402

from pg_support import pg_server, pg_url  # noqa: E402,F401  (fixtures)


@pytest.fixture(scope="module", params=["sqlite", "postgres"])
def backend_db(request: pytest.FixtureRequest,
               tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A fresh database (a RECOVER_DB value) of each backend, for one test module."""
    if request.param == "sqlite":
        yield str(tmp_path_factory.mktemp("sqlite") / "sessions.db")
        return
    server = request.getfixturevalue("pg_server")
    url = server.create_database()
    yield url
    server.drop_database(url.rsplit("/", 1)[1])


@pytest.fixture(scope="module")
def pair(backend_db: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[list[Serve]]:
    """Two `recover serve` processes (one worker each) on one database."""
    with serving(backend_db, tmp_path_factory.mktemp("logs"), ["worker1", "worker2"]) as servers:
        yield servers
