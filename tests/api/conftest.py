"""Fixtures of the API tests: settings on a temporary database, an app with its lifespan.

The app is entered with ``with TestClient(create_app(settings))`` so that the lifespan
starts the real KnowledgeBase and the SQLite store, exactly as ``recover serve`` does.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

_REPO = Path(__file__).resolve().parents[2]
try:  # a source checkout that was not `pip install -e`d still runs its tests
    import recover  # noqa: F401
except ImportError:  # pragma: no cover
    sys.path[:0] = [str(_REPO / "service"), str(_REPO / "clients")]

from fastapi.testclient import TestClient  # noqa: E402

from api_support import make_settings  # noqa: E402
from recover.api.app import create_app  # noqa: E402
from recover.settings import Settings  # noqa: E402


@pytest.fixture(scope="module")
def module_tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("api")


@pytest.fixture(scope="module")
def settings(module_tmp: Path) -> Settings:
    return make_settings(module_tmp)


@pytest.fixture(scope="module")
def client(settings: Settings) -> Iterator[TestClient]:
    """One app per test module (the KB takes about a second to start)."""
    with TestClient(create_app(settings)) as c:
        yield c


@pytest.fixture
def post(client: TestClient):  # type: ignore[no-untyped-def]
    """POST json and return the answer's JSON, failing with the body on an error status."""

    def _post(path: str, body: dict[str, Any]) -> dict[str, Any]:
        r = client.post(path, json=body)
        assert r.status_code in (200, 201), f"{path} → {r.status_code}: {r.text[:2000]}"
        return r.json()

    return _post
