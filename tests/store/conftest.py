"""Fixtures of the store suite: one ``backend`` per Store implementation.

Every test of tests/store/test_store_suite.py that takes ``backend`` runs twice, once on a
SQLite file and once on a fresh database of a real PostgreSQL server (tests/pg_support.py;
skipped, saying why, where PostgreSQL is not installed). ``backend.open()`` opens another
store on the *same* database, which is how the tests reopen it and run two writers.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

_TESTS = Path(__file__).resolve().parents[1]
if str(_TESTS) not in sys.path:
    sys.path.insert(0, str(_TESTS))
try:  # a source checkout that was not `pip install -e`d still runs its tests
    import recover  # noqa: F401
except ImportError:  # pragma: no cover
    sys.path[:0] = [str(_TESTS.parent / "service"), str(_TESTS.parent / "clients")]

from pg_support import pg_server, pg_url  # noqa: E402,F401  (fixtures)
from store_support import Backend  # noqa: E402


@pytest.fixture(params=["sqlite", "postgres"])
def backend(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Backend]:
    """A fresh, empty database of each backend."""
    if request.param == "sqlite":
        b = Backend("sqlite", str(tmp_path / "sessions.db"))
    else:
        b = Backend("postgres", request.getfixturevalue("pg_url"),
                    request.getfixturevalue("pg_server"))
    yield b
    b.close_all()
