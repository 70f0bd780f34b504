"""An embedded service (``create_app()`` with no settings) leaves no database file behind.

Issue #13 item 1: ``RecoverClient(app=create_app())`` wrote ``./recover.db`` wherever a script
ran. A server (``recover serve``) still keeps its file default.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from recover.api.app import create_app
from recover.settings import Settings, get_settings
from recover_client import RecoverClient


@pytest.fixture(autouse=True)
def _fresh_settings():
    """``get_settings`` reads the environment once per process; these tests change it."""
    get_settings.cache_clear()
    yield
    get_settings.cache_clear()


def _one_session(app) -> str:
    with RecoverClient(app=app) as client:
        sid = client.create_session({"name": "walk", "goal": "Walk to the fridge.",
                                     "plan": ["navigate_to_obj(fridge_1)"]})["id"]
        assert client.get_session(sid)["id"] == sid
    return sid


def test_create_app_without_settings_keeps_the_log_in_memory(tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("RECOVER_DB", raising=False)
    app = create_app()
    assert app.state.settings.db == ":memory:"
    _one_session(app)
    assert list(tmp_path.iterdir()) == []  # no ./recover.db (nor -wal / -shm)


def test_recover_db_in_the_environment_is_still_honoured(tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("RECOVER_DB", str(tmp_path / "kept.db"))
    app = create_app()
    assert app.state.settings.db == str(tmp_path / "kept.db")
    _one_session(app)
    assert (tmp_path / "kept.db").exists()


def test_explicit_settings_and_the_server_default_keep_a_file() -> None:
    assert Settings().db == "./recover.db" or "RECOVER_DB" in os.environ
    assert create_app(Settings(db=":memory:")).state.settings.db == ":memory:"
