"""Against a real ``recover serve`` process: the contract check, SIGKILL, concurrency."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import httpx
import pytest

from api_support import CONTRACT_CHECK, CupWorld, Server, comparable, run_episode, task


def _poster(http: httpx.Client):  # type: ignore[no-untyped-def]
    def post(path: str, body: dict[str, Any]) -> dict[str, Any]:
        r = http.post(path, json=body)
        assert r.status_code in (200, 201), f"{path} → {r.status_code}: {r.text[:2000]}"
        return r.json()

    return post


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    with Server(tmp_path_factory.mktemp("server") / "recover.db") as s:
        yield s


def test_contract_check_passes(server: Server) -> None:
    if not CONTRACT_CHECK.exists():
        pytest.skip(f"contract-check not found at {CONTRACT_CHECK.resolve()} (shared/ absent)")
    r = subprocess.run([sys.executable, str(CONTRACT_CHECK), server.url], capture_output=True,
                       text=True, timeout=300)
    failed = [line for line in r.stdout.splitlines() if line.startswith("FAIL")]
    assert r.returncode == 0 and not failed, r.stdout + r.stderr


def test_contract_check_with_an_api_key(tmp_path: Path) -> None:
    if not CONTRACT_CHECK.exists():
        pytest.skip(f"contract-check not found at {CONTRACT_CHECK.resolve()} (shared/ absent)")
    with Server(tmp_path / "k.db", api_key="k3y") as s:
        assert httpx.get(s.url + "/v1/sessions").status_code == 401
        r = subprocess.run([sys.executable, str(CONTRACT_CHECK), s.url, "--api-key", "k3y"],
                           capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


def test_sigkill_mid_episode_then_restart_gives_the_same_verdicts(server: Server,
                                                                  tmp_path: Path) -> None:
    """Half an episode, kill -9, restart on the same DB, finish: as if never interrupted."""
    db = tmp_path / "crash.db"
    # The reference: the same episode, uninterrupted, on another server.
    with httpx.Client(base_url=server.url, timeout=60) as h:
        _, expected = run_episode(_poster(h), CupWorld(drop_at=3))
    assert any(v["status"] == "failure" for v in expected)

    world = CupWorld(drop_at=3)
    first = Server(db).start()
    try:
        with httpx.Client(base_url=first.url, timeout=60) as h:
            sid, before = run_episode(_poster(h), world, stop_after=3)  # up to and incl. the drop
            session = h.get(f"/v1/sessions/{sid}").json()
    finally:
        first.kill9()
    assert before[-1]["status"] == "failure"
    with Server(db) as second, httpx.Client(base_url=second.url, timeout=60) as h:
        got = h.get(f"/v1/sessions/{sid}")
        assert got.status_code == 200 and got.json()["steps"] == 3  # nothing acknowledged lost
        _, after = run_episode(_poster(h), world, start={
            "id": sid, "next_action": got.json()["next_action"]})
        assert got.json()["next_action"] == session["next_action"]
        events = h.get(f"/v1/sessions/{sid}/events").json()["events"]
    assert [comparable(v) for v in before + after] == [comparable(v) for v in expected]
    assert len(events) == len(expected)


def test_fifty_sessions_in_parallel_match_one_by_one(server: Server) -> None:
    def one(i: int) -> list[dict[str, Any]]:
        with httpx.Client(base_url=server.url, timeout=120) as h:
            world = CupWorld(cup=f"cup_{i}", drop_at=3 if i % 2 else None)
            _, verdicts = run_episode(_poster(h), world)
        return [comparable(v) for v in verdicts]

    sequential = [one(i) for i in range(50)]
    with ThreadPoolExecutor(max_workers=50) as pool:
        parallel = list(pool.map(one, range(50)))
    assert parallel == sequential
    assert sum(any(v["status"] == "failure" for v in vs) for vs in parallel) == 25


def test_one_session_hammered_by_many_threads_keeps_a_consistent_log(server: Server) -> None:
    """Concurrent posts to one session are serialised: steps numbered 1..n, no gap."""
    with httpx.Client(base_url=server.url, timeout=60) as h:
        sid = h.post("/v1/sessions", json={"task": task(), "observation":
                                           CupWorld().observation()}).json()["id"]

        def nav(_: int) -> int:
            r = h.post(f"/v1/sessions/{sid}/steps", json={
                "action": "navigate_to_obj(cup_4)", "observation": CupWorld().observation()})
            assert r.status_code == 200, r.text
            return int(r.json()["step"])

        with ThreadPoolExecutor(max_workers=16) as pool:
            steps = sorted(pool.map(nav, range(32)))
        assert steps == list(range(1, 33))
        assert [e["seq"] for e in h.get(f"/v1/sessions/{sid}/events").json()["events"]] == \
            list(range(1, 33))


HOSTILE = ["'),halt,('", "shell('touch /tmp/recover-pwned')", "ü☕\u202e", "x" * 255,
           "a\"b'c`d", "Mug|+01.20|+00.90|-00.30"]


def test_hostile_input_over_http_is_4xx_or_verbatim(server: Server) -> None:
    with httpx.Client(base_url=server.url, timeout=60) as h:
        for bad in HOSTILE:
            world = CupWorld(cup=bad)
            r = h.post("/v1/sessions", json={"task": {**task(bad), "name": bad},
                                              "observation": world.observation()})
            assert r.status_code == 201, r.text
            s = r.json()
            assert s["task"]["name"] == bad
            v = h.post(f"/v1/sessions/{s['id']}/steps", json={
                "action": s["next_action"], "observation": world.observation()})
            assert v.status_code == 200 and v.json()["next_action"]["args"] == [bad]
            for field in ("class", "sound", "action"):
                body: dict[str, Any] = {"action": s["next_action"],
                                        "observation": world.observation()}
                if field == "class":
                    body["observation"]["objects"][0]["class"] = bad
                elif field == "sound":
                    body["sound"] = bad
                else:
                    body["action"] = bad
                r = h.post(f"/v1/sessions/{s['id']}/steps", json=body)
                assert 400 <= r.status_code < 500, (field, bad, r.text)
        huge = h.post("/v1/sessions", content=b"[" * 2_000_000,
                      headers={"content-type": "application/json"})
        assert huge.status_code == 413
        deep = h.post("/v1/sessions", content=b"[" * 200_000 + b"]" * 200_000,
                      headers={"content-type": "application/json"})
        assert 400 <= deep.status_code < 500
        assert h.get("/healthz").json()["status"] == "ok"
    assert not Path("/tmp/recover-pwned").exists()
