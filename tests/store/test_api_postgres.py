"""The service on ``RECOVER_DB=postgresql://…``: the same verdicts as on SQLite, kept across
a new app, 503 and recovery when the connection is cut, and one-line start-up errors.

A real PostgreSQL server is started by tests/pg_support.py (skipped where none is installed).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from pg_support import PgServer, free_port

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))
from api_support import CupWorld, child_env, comparable, run_episode
from recover.api.app import create_app
from recover.settings import Settings
from recover.store import DatabaseUnusable, PostgresStore


def _poster(c: TestClient) -> Any:
    def post(path: str, body: dict[str, Any]) -> dict[str, Any]:
        r = c.post(path, json=body)
        assert r.status_code in (200, 201), r.text
        return r.json()
    return post


def _oracle(tmp_path: Path) -> list[dict[str, Any]]:
    """The verdicts of the dropped-cup episode on the embedded SQLite store."""
    with TestClient(create_app(Settings(db=str(tmp_path / "oracle.db")))) as c:
        _, verdicts = run_episode(_poster(c), CupWorld(drop_at=3))
    return [comparable(v) for v in verdicts]


@pytest.fixture(scope="module")
def oracle(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    return _oracle(tmp_path_factory.mktemp("oracle"))


def test_an_episode_on_postgres_gives_the_sqlite_verdicts_across_two_apps(
        pg_url: str, oracle: list[dict[str, Any]]) -> None:
    """Three steps on one app, the rest on a new one (a restart): the verdicts, the failure
    and its recovery included, are those of the uninterrupted run on SQLite."""
    assert any(v["status"] == "failure" for v in oracle) and oracle[-1]["done"]
    world = CupWorld(drop_at=3)
    with TestClient(create_app(Settings(db=pg_url))) as c:
        assert isinstance(c.app.state.store, PostgresStore)  # type: ignore[attr-defined]
        h = c.get("/healthz")
        assert h.status_code == 200 and h.json()["store"] is True, h.text
        sid, first = run_episode(_poster(c), world, stop_after=3)
        detail = c.get(f"/v1/sessions/{sid}").json()
    with TestClient(create_app(Settings(db=pg_url))) as c:
        again = c.get(f"/v1/sessions/{sid}").json()
        assert again == detail
        assert [s["id"] for s in c.get("/v1/sessions").json()["sessions"]] == [sid]
        _, rest = run_episode(_poster(c), world, start={"id": sid,
                                                         "next_action": first[-1]["next_action"]})
        assert [comparable(v) for v in first + rest] == oracle
        events = c.get(f"/v1/sessions/{sid}/events").json()
        assert len(events["events"]) == len(oracle)
        assert c.delete(f"/v1/sessions/{sid}").status_code == 200
        assert c.get(f"/v1/sessions/{sid}").status_code == 404


def test_a_cut_connection_is_a_503_and_the_episode_goes_on(
        pg_server: PgServer, pg_url: str, oracle: list[dict[str, Any]]) -> None:
    world = CupWorld(drop_at=3)
    dbname = pg_url.rsplit("/", 1)[1]
    with TestClient(create_app(Settings(db=pg_url))) as c:
        sid, first = run_episode(_poster(c), world, stop_after=2)
        pg_server.terminate(dbname)
        r = c.get(f"/v1/sessions/{sid}")
        assert r.status_code == 503, r.text
        assert r.json()["error"]["code"] == "store_unavailable"
        assert c.get(f"/v1/sessions/{sid}").status_code == 200  # reconnected
        assert pg_server.terminate(dbname) == 1
        assert c.get("/healthz").status_code == 503
        assert c.get("/healthz").status_code == 200  # reconnected, and writes again
        _, rest = run_episode(_poster(c), world, start={"id": sid,
                                                         "next_action": first[-1]["next_action"]})
        assert [comparable(v) for v in first + rest] == oracle


def test_an_unreachable_server_stops_recover_serve_with_one_line(tmp_path: Path) -> None:
    url = f"postgresql://postgres:hunter2@127.0.0.1:{free_port()}/recover"
    with pytest.raises(DatabaseUnusable) as err:
        create_app(Settings(db=url))
    assert isinstance(err.value, SystemExit)
    proc = subprocess.run(
        [sys.executable, "-m", "recover_client.cli", "serve", "--port", "1"],
        env=child_env(RECOVER_DB=url), capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert len(lines) == 1 and "cannot use the session database postgresql://" in lines[0]
    assert "hunter2" not in proc.stderr + proc.stdout


@pytest.mark.parametrize("value, accepted", [
    ("postgresql://u:p@db:5432/recover", True),
    ("postgres://u@db/recover", True),
    ("  postgresql://u@db/recover ", True),
    ("mysql://u@db/recover", False),
    ("sqlite:///tmp/x.db", False),
    ("./recover.db", True),
    (":memory:", True),
])
def test_settings_take_a_file_or_a_postgres_url(value: str, accepted: bool,
                                                tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    from pydantic import ValidationError

    monkeypatch.chdir(tmp_path)
    if not accepted:
        with pytest.raises(ValidationError, match="not a supported database URL"):
            Settings(db=value)
        assert list(tmp_path.iterdir()) == []  # no directory named like the scheme
        return
    s = Settings(db=value)
    is_url = "://" in value
    assert s.db_is_url is is_url
    assert (s.db_path is None) is (is_url or value == ":memory:")
    if is_url:
        assert s.db == value.strip()


def test_pg_support_skips_with_a_message_where_postgres_is_missing(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import pg_support

    monkeypatch.setattr(pg_support, "find_bindir", lambda: None)
    with pytest.raises(pytest.skip.Exception, match="PostgreSQL server binaries"):
        PgServer.start_new()
