"""Reliability (issue 11): bounded work per request, fast refusals, honest health, 4xx/503.

Each test reproduces one numbered item of the issue with small limits (through settings),
so none of them waits for the old 60–150 s. The Prolog worker is process-wide: tests that
occupy it do so with a job of their own that they always release.
"""

from __future__ import annotations

import itertools
import json
import sqlite3
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from api_support import CupWorld, child_env, make_settings, run_episode, scene, task
from recover import bridge as bridge_mod
from recover.api.app import create_app
from recover.scene_graph import TooManyTriples, observation_from_thor
from recover.settings import Settings
from recover.store import DatabaseUnusable


# ---------------------------------------------------------------------------- helpers
@pytest.fixture(scope="module")
def app_client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    tmp = tmp_path_factory.mktemp("reliability")
    settings = make_settings(tmp, max_objects=200, max_triples=300, prolog_queue_max=1)
    with TestClient(create_app(settings)) as c:
        yield c


def _bridge(c: TestClient) -> Any:
    return c.app.state.service.kb.bridge  # type: ignore[attr-defined]


class Blocker:
    """Occupies the Prolog worker with a Python job until released (or ``seconds``)."""

    def __init__(self, bridge: Any, *, seconds: float = 10.0, deadline_s: float | None = None,
                 wait: bool = True) -> None:
        self.release = threading.Event()
        self.started = threading.Event()
        self.future: Future[Any] = Future()
        limit = deadline_s if deadline_s is not None else seconds

        def run(engine: Any, left: float) -> None:
            self.started.set()
            self.release.wait(seconds)

        job = bridge_mod._Job(run, self.future, time.monotonic() + limit, limit, op="test_block")
        bridge._worker.submit(job, max_pending=None)
        if wait:
            assert self.started.wait(10), "the worker did not start the blocking job"

    def done(self) -> None:
        self.release.set()
        try:
            self.future.result(timeout=10)
        except Exception:  # noqa: BLE001 - clean-up: the test already checked the outcome
            pass


def _thor(n: int, *, spread: float = 0.0, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    objs = [{"objectId": f"Apple|{i}", "objectType": "Apple", "pickupable": True,
             "position": {"x": spread * i, "y": 0.9, "z": 0.0}} for i in range(n)]
    if extra:
        objs[0].update(extra)
    return {"objects": objs, "agent": {"position": {"x": 0, "y": 0.9, "z": -1},
                                        "rotation": {"y": 0}}}


def _session(c: TestClient, cup: str = "cup_7") -> dict[str, Any]:
    r = c.post("/v1/sessions", json={"task": task(cup), "observation": CupWorld(cup).observation()})
    assert r.status_code == 201, r.text
    return r.json()


def _step(c: TestClient, sid: str, action: Any, observation: dict[str, Any],
          **kw: Any) -> Any:
    return c.post(f"/v1/sessions/{sid}/steps",
                  json={"action": action, "observation": observation, **kw})


# ------------------------------------------------------------ 1. oversized thor observations
def test_oversized_thor_is_refused_on_the_raw_metadata_at_once(app_client: TestClient) -> None:
    sid = _session(app_client)["id"]
    t0 = time.perf_counter()
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", {"thor": _thor(6000)})
    took = time.perf_counter() - t0
    assert r.status_code == 422, r.text
    err = r.json()["error"]
    assert err["code"] == "limit_exceeded"
    assert err["details"]["field"] == "body.observation.thor.objects"
    assert err["details"]["got"] == 6000
    assert took < 3.0, f"refusing 6,000 objects took {took:.1f}s (64-81 s before)"


def test_thor_triples_are_capped_while_converting(app_client: TestClient) -> None:
    """150 objects piled together: 11,175 `near` pairs; the conversion stops at the cap."""
    sid = _session(app_client)["id"]
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", {"thor": _thor(150)})
    assert r.status_code == 422, r.text
    assert r.json()["error"]["code"] == "limit_exceeded"
    assert "300 triples" in r.json()["error"]["message"]


def test_scene_graph_stops_at_max_triples() -> None:
    t0 = time.perf_counter()
    with pytest.raises(TooManyTriples):
        observation_from_thor(_thor(3000), max_triples=1000)
    assert time.perf_counter() - t0 < 2.0
    spread = observation_from_thor(_thor(10, spread=2.0), max_triples=1000)
    assert not [t for t in spread["triples"] if t[1] == "near"]


# ------------------------------------------------------------ 2. one worker, bounded queue
def test_full_queue_answers_busy_with_retry_after_and_healthz_does_not_wait(
        app_client: TestClient) -> None:
    sid = _session(app_client)["id"]
    bridge = _bridge(app_client)
    running = Blocker(bridge, seconds=10)
    queued = Blocker(bridge, seconds=10, wait=False)  # the one pending slot (queue max 1)
    try:
        t0 = time.perf_counter()
        r = _step(app_client, sid, "navigate_to_obj(cup_7)", CupWorld("cup_7").observation())
        took = time.perf_counter() - t0
        assert r.status_code == 503, r.text
        assert r.json()["error"]["code"] == "busy"
        assert int(r.headers["Retry-After"]) >= 1
        assert took < 1.0, f"a refusal must not wait ({took:.2f}s)"
        for _ in range(3):  # the blockers hold the worker for 10 s; the probe must not wait
            t0 = time.perf_counter()
            h = app_client.get("/healthz")
            took = time.perf_counter() - t0
            assert h.status_code == 200 and h.json()["knowledge_base"] is True, h.text
            assert took < 1.0, f"/healthz waited {took * 1000:.0f} ms for the Prolog queue"
    finally:
        running.done()
        queued.done()
    # the refused step changed nothing: the same step is now accepted and judged
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", CupWorld("cup_7").observation())
    assert r.status_code == 200, r.text
    assert r.json()["step"] == 1


def test_a_job_whose_caller_gave_up_is_never_run(app_client: TestClient) -> None:
    bridge = _bridge(app_client)
    cancelled = bridge._worker.cancelled
    blocker = Blocker(bridge, seconds=10)
    try:
        ran = threading.Event()
        fut: Future[Any] = Future()
        job = bridge_mod._Job(lambda engine, left: ran.set(), fut, time.monotonic() + 0.2, 0.2)
        bridge._worker.submit(job, max_pending=None)
        time.sleep(0.4)
    finally:
        blocker.done()
    with pytest.raises(bridge_mod.PrologLimitExceeded) as err:
        fut.result(timeout=5)
    assert err.value.state_unchanged is True
    assert not ran.is_set()
    assert bridge._worker.cancelled == cancelled + 1


def test_work_ahead_that_would_use_up_the_time_limit_is_refused(app_client: TestClient) -> None:
    bridge = _bridge(app_client)
    worker = bridge._worker
    blocker = Blocker(bridge, seconds=10)
    old = dict(worker.run_time)
    try:
        worker.run_time["test_block"] = 60.0  # the job running is known to take long
        with pytest.raises(bridge_mod.PrologBusy) as err:
            bridge.submit("ping", limit=1.0)
        assert err.value.retry_after_s >= 1.0
    finally:
        worker.run_time.clear()
        worker.run_time.update(old)
        blocker.done()


def test_healthz_reports_a_stuck_or_stopped_worker(app_client: TestClient,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    bridge = _bridge(app_client)
    monkeypatch.setattr(bridge, "GRACE_S", 0.0)
    stuck = Blocker(bridge, seconds=10, deadline_s=0.05)  # ignores its deadline
    try:
        time.sleep(1.2)
        h = app_client.get("/healthz")
        assert h.status_code == 503 and h.json()["knowledge_base"] is False, h.text
    finally:
        stuck.done()
    assert app_client.get("/healthz").status_code == 200
    dead = threading.Thread(target=lambda: None)
    dead.start()
    dead.join()
    monkeypatch.setattr(bridge._worker, "thread", dead)
    h = app_client.get("/healthz")
    assert h.status_code == 503 and h.json()["knowledge_base"] is False
    sid_r = app_client.post("/v1/sessions", json={"task": task("cup_8")})
    assert sid_r.status_code == 503 and sid_r.json()["error"]["code"] == "kb_unavailable"


def test_fractional_time_limits_reach_prolog_unrounded(app_client: TestClient,
                                                       tmp_path: Path) -> None:
    """The limit reaches Prolog as a float through the C interface the bridge calls
    (pyswip's own conversion handled only ints: 0.3 s used to become 1 s, 1.4 s 1 s), and
    the text comes back: a predicate of the same shape as ``api_call/3`` spins under the
    limit and answers how long it ran."""
    bridge = _bridge(app_client)
    if bridge.backend != "pyswip":
        pytest.skip("janus passes floats itself")
    spin = tmp_path / "spin.pl"
    spin.write_text(
        "spin_limit(Text, S, Out) :- get_time(T0),\n"
        "    catch(call_with_time_limit(S, (repeat, fail)), time_limit_exceeded, true),\n"
        "    get_time(T1), D is T1 - T0, format(string(Out), '~s ~4f', [Text, D]).\n")

    def run(engine: Any, left: float) -> str:
        engine._call_pyswip("consult", 1, str(spin), module=engine._user)
        answer = bridge_mod._DirectCall(b"user", b"spin_limit")(b"took", 0.3)
        assert answer is not None
        return answer.decode()

    fut: Future[str] = Future()
    bridge._worker.submit(bridge_mod._Job(run, fut, time.monotonic() + 10, 10), max_pending=None)
    word, took_text = fut.result(timeout=10).split()
    took = float(took_text)
    assert word == "took"
    assert 0.25 < took < 0.8, f"a 0.3 s limit stopped the goal after {took:.2f}s"


# ------------------------------------------------------------ 3. non-finite numbers
@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_non_finite_numbers_in_echoed_fields_are_422(app_client: TestClient, literal: str) -> None:
    sid = _session(app_client)["id"]
    obs = json.dumps(CupWorld("cup_7").observation())
    body = ('{"action": "navigate_to_obj(cup_7)", "action_success": ' + literal
            + ', "observation": ' + obs + '}')
    r = app_client.post(f"/v1/sessions/{sid}/steps", content=body,
                        headers={"content-type": "application/json"})
    assert r.status_code == 422, r.text
    err = r.json()["error"]
    assert err["details"]["errors"][0]["field"] == "body.action_success"
    r = app_client.post("/v1/sessions", content='{"task": {"name": ' + literal + ', "plan": []}}',
                        headers={"content-type": "application/json"})
    assert r.status_code == 422, r.text


@pytest.mark.parametrize("value, word", [
    ("1e200", "out of range"), ("NaN", "not a finite number"), ("1" * 400, "out of range"),
    ("-1e999", "not a finite number")])
def test_overflowing_thor_coordinates_are_422_with_the_field(app_client: TestClient,
                                                             value: str, word: str) -> None:
    sid = _session(app_client)["id"]
    thor = json.dumps(_thor(3)).replace('"x": 0.0', f'"x": {value}', 1)
    body = '{"action": "navigate_to_obj(cup_7)", "observation": {"thor": ' + thor + '}}'
    r = app_client.post(f"/v1/sessions/{sid}/steps", content=body,
                        headers={"content-type": "application/json"})
    assert r.status_code == 422, r.text
    err = r.json()["error"]
    assert err["details"]["field"] == "body.observation.thor.objects.0.position.x"
    assert word in err["message"]


# ------------------------------------------------------------ 5. the store
def test_full_disk_is_503_store_unavailable_and_unhealthy(tmp_path: Path) -> None:
    with TestClient(create_app(make_settings(tmp_path))) as c:
        store = c.app.state.store  # type: ignore[attr-defined]
        with store._lock:
            pages = store._conn.execute("PRAGMA page_count").fetchone()[0]
            store._conn.execute(f"PRAGMA max_page_count={pages}")
        body = {"task": {**task("cup_5"), "goal": "x" * 9000},
                "observation": CupWorld("cup_5").observation()}
        r = c.post("/v1/sessions", json=body)
        assert r.status_code == 503, r.text
        assert r.json()["error"]["code"] == "store_unavailable"
        assert "full" in r.json()["error"]["details"]["reason"]
        h = c.get("/healthz")
        assert h.status_code == 503 and h.json()["store"] is False, h.text
        with store._lock:
            store._conn.execute("PRAGMA max_page_count=1073741823")
        h = c.get("/healthz")
        assert h.status_code == 200 and h.json()["store"] is True, h.text
        assert c.post("/v1/sessions", json=body).status_code == 201


def test_corrupt_database_is_a_one_line_startup_error(tmp_path: Path) -> None:
    db = tmp_path / "broken.db"
    db.write_bytes(b"this is not a database " * 400)
    with pytest.raises(DatabaseUnusable) as err:
        create_app(Settings(db=str(db)))
    assert str(db) in str(err.value) and "backup" in str(err.value)
    assert isinstance(err.value, SystemExit)
    proc = subprocess.run(
        [sys.executable, "-m", "recover_client.cli", "serve", "--port", "1"],
        env=child_env(RECOVER_DB=str(db)), capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert len(lines) == 1 and str(db) in lines[0], proc.stderr[-2000:]


def test_read_only_database_is_a_startup_error(tmp_path: Path) -> None:
    import os

    if os.geteuid() == 0:
        pytest.skip("root writes read-only files")
    db = tmp_path / "ro.db"
    sqlite3.connect(db).close()
    db.chmod(0o444)
    tmp_path.chmod(0o555)
    try:
        with pytest.raises(DatabaseUnusable):
            create_app(Settings(db=str(db)))
    finally:
        tmp_path.chmod(0o755)


def test_a_corrupt_row_is_skipped_when_listing(tmp_path: Path) -> None:
    with TestClient(create_app(make_settings(tmp_path))) as c:
        good = _session(c)["id"]
        store = c.app.state.store  # type: ignore[attr-defined]
        with store._lock:
            store._conn.execute(
                "INSERT INTO sessions(id, created_at, updated_at, seq, doc, state) "
                "VALUES ('bad', 1, 1, 0, '{not json', '{}')")
        r = c.get("/v1/sessions")
        assert r.status_code == 200, r.text
        assert [s["id"] for s in r.json()["sessions"]] == [good]


def test_a_database_url_is_refused_instead_of_becoming_a_directory(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch
                                                                  ) -> None:
    from pydantic import ValidationError

    monkeypatch.chdir(tmp_path)
    # postgresql:// selects the PostgreSQL store (tests/store); any other URL is refused.
    with pytest.raises(ValidationError, match="SQLite file path or to postgresql://"):
        Settings(db="mysql://user@db/recover")
    assert not (tmp_path / "mysql:").exists()


# ------------------------------------------------------------ 6. refusals keep the session
def test_reserved_ids_are_refused_in_python_and_keep_the_session(app_client: TestClient) -> None:
    sid = _session(app_client)["id"]
    service = app_client.app.state.service  # type: ignore[attr-defined]
    assert sid in service._live
    for action in ("pick_up(none)", "pick_up(nothing)", "navigate_to_obj(robot_gripper)"):
        r = _step(app_client, sid, action, CupWorld("cup_7").observation())
        assert r.status_code == 422, r.text
        assert r.json()["error"]["details"]["field"] == "body.action.args.0"
        assert sid in service._live, "a refused request dropped the session's Prolog state"
    obs = CupWorld("cup_7").observation()
    obs["objects"].append({"id": "none", "class": "Cup", "states": []})
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", obs)
    assert r.status_code == 422 and "reserved" in r.json()["error"]["message"]
    assert sid in service._live


@pytest.mark.parametrize("body, field", [
    ({"task": {"name": "x", "plan": [], "success": {"states": {"none": ["clean"]}}}},
     "body.task.success.states"),
    ({"task": {"name": "x", "plan": [], "success": {"triples": [["none", "inside", "sinkbasin_1"]]}}},
     "body.task.success.triples.0"),
    ({"task": {"name": "x", "plan": []}, "humans": [{"id": "robot_gripper", "classes": []}]},
     "body.humans.0.id"),
])
def test_reserved_ids_in_a_new_session_are_422(app_client: TestClient, body: dict[str, Any],
                                               field: str) -> None:
    r = app_client.post("/v1/sessions", json=body)
    assert r.status_code == 422, r.text
    assert r.json()["error"]["details"]["field"] == field


def test_an_empty_gripper_stays_a_valid_goal(app_client: TestClient) -> None:
    body = {"task": {"name": "x", "plan": [],
                     "success": {"triples": [["nothing", "inside", "robot_gripper"]]}}}
    assert app_client.post("/v1/sessions", json=body).status_code == 201


def test_a_refusal_reported_by_prolog_does_not_drop_the_session(
        app_client: TestClient, monkeypatch: pytest.MonkeyPatch) -> None:
    sid = _session(app_client)["id"]
    service = app_client.app.state.service  # type: ignore[attr-defined]

    def refused(*a: Any, **k: Any) -> Any:
        exc = bridge_mod.PrologBadRequest("object ids are reserved")
        exc.state_unchanged = True  # as the bridge marks every error Prolog reports
        raise exc

    monkeypatch.setattr(service.kb, "step", refused)
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", CupWorld("cup_7").observation())
    assert r.status_code == 422
    assert sid in service._live

    def lost(*a: Any, **k: Any) -> Any:  # Python stopped waiting: the job may still finish
        raise bridge_mod.PrologLimitExceeded("the knowledge base did not answer in time")

    monkeypatch.setattr(service.kb, "step", lost)
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", CupWorld("cup_7").observation())
    assert r.status_code == 503 and r.json()["error"]["code"] == "kb_timeout"
    assert sid not in service._live  # rebuilt from the log next time
    monkeypatch.undo()
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", CupWorld("cup_7").observation())
    assert r.status_code == 200 and r.json()["step"] == 1


# ------------------------------------------------------------ 7. impossible scenes
def _obs(triples: list[list[str]], states: dict[str, list[str]] | None = None) -> dict[str, Any]:
    base = scene("cup_7", None, None)
    base["objects"].append({"id": "bowl_2", "class": "Bowl", "states": []})
    for o in base["objects"]:
        o["states"] = (states or {}).get(o["id"], o["states"])
    base["triples"] = [["sinkbasin_1", "near", "diningtable_1"], *triples]
    return base


IMPOSSIBLE = {
    "inside itself": (_obs([["cup_7", "inside", "cup_7"]]), "itself"),
    "containment cycle": (_obs([["cup_7", "inside", "bowl_2"], ["bowl_2", "inside", "cup_7"]]),
                          "cycle"),
    "two places": (_obs([["cup_7", "on_top_of", "diningtable_1"],
                         ["cup_7", "inside", "sinkbasin_1"]]), "two places"),
    "two in the gripper": (_obs([["cup_7", "inside", "robot_gripper"],
                                 ["bowl_2", "inside", "robot_gripper"]]), "one object"),
    "held and empty": (_obs([["cup_7", "inside", "robot_gripper"],
                             ["nothing", "inside", "robot_gripper"]]), "empty"),
    "dining table in the gripper": (_obs([["diningtable_1", "inside", "robot_gripper"]]),
                                    "cannot be picked"),
    "open and closed": (_obs([], {"bowl_2": ["open", "closed"]}), "contradict"),
    "gripper on a table": (_obs([["robot_gripper", "on_top_of", "diningtable_1"]]), "gripper"),
}


@pytest.mark.parametrize("name", sorted(IMPOSSIBLE))
def test_impossible_scenes_are_422_with_the_field(app_client: TestClient, name: str) -> None:
    sid = _session(app_client)["id"]
    obs, word = IMPOSSIBLE[name]
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", obs)
    assert r.status_code == 422, r.text
    err = r.json()["error"]
    assert err["details"]["field"].startswith("body.observation."), err
    assert "impossible scene" in err["message"] and word in err["message"], err["message"]


def test_a_possible_scene_with_a_stack_is_accepted(app_client: TestClient) -> None:
    sid = _session(app_client)["id"]
    obs = _obs([["cup_7", "inside", "bowl_2"], ["bowl_2", "on_top_of", "diningtable_1"]],
               {"bowl_2": ["clean"]})
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", obs)
    assert r.status_code == 200, r.text


def test_an_object_seen_in_a_bowl_and_on_the_table_under_it_is_one_place(app_client: TestClient) -> None:
    # perception often reports both the dish and the surface under it: one place, not two
    sid = _session(app_client)["id"]
    obs = _obs([["cup_7", "inside", "bowl_2"], ["bowl_2", "on_top_of", "diningtable_1"],
                ["cup_7", "on_top_of", "diningtable_1"]], {"bowl_2": ["clean"]})
    r = _step(app_client, sid, "navigate_to_obj(cup_7)", obs)
    assert r.status_code == 200, r.text


# ------------------------------------------------------------ explanations in words
def test_explanations_and_reasons_are_words_not_terms(app_client: TestClient) -> None:
    """Every explanation and recovery reason of a dropped-cup episode reads as text."""
    import re

    def post(path: str, body: dict[str, Any]) -> dict[str, Any]:
        r = app_client.post(path, json=body)
        assert r.status_code < 300, r.text
        return r.json()

    _, verdicts = run_episode(post, CupWorld("cup_9", drop_at=3))
    term = re.compile(r"\b[a-z_]+\([a-z0-9_, ]*\)|on_top_of")
    assert any(v["status"] == "failure" for v in verdicts)
    for v in verdicts:
        assert not term.search(v["explanation"]), v["explanation"]
        for f in v["failures"]:
            assert not re.fullmatch(r"[a-z_]+\(.*\)", f["explanation"]), f["explanation"]


# ------------------------------------------------------------ 4. LLM mode has a deadline
def test_llm_recovery_deadline_and_reply_caps_through_the_api(tmp_path: Path) -> None:
    """A hanging LLM endpoint costs one step at most RECOVER_LLM_DEADLINE_S (then the
    symbolic recovery answers); in llm_unvalidated a 20,000-line reply neither becomes a
    plan longer than RECOVER_MAX_PLAN_LEN nor a 22 MB event, and the session goes on."""
    import recover.llm.client  # noqa: F401 - sets LITELLM_LOCAL_MODEL_COST_MAP before litellm loads

    pytest.importorskip("litellm", reason="the llm extra is not installed")
    from recover.testing import FakeLLMServer, FakeReply

    with FakeLLMServer() as fake:
        settings = make_settings(tmp_path, llm_api_base=fake.url, llm_model="openai/gpt-4o",
                                 llm_timeout_s=30, llm_retries=2, llm_deadline_s=2.0,
                                 max_plan_len=20)
        with TestClient(create_app(settings)) as c:
            def post(path: str, body: dict[str, Any]) -> dict[str, Any]:
                r = c.post(path, json=body)
                assert r.status_code < 300, r.text
                return r.json()

            fake.push(*[FakeReply.timeout(20, "navigate_to_obj(cup_3)")] * 9)
            world = CupWorld("cup_3", drop_at=3)
            session = post("/v1/sessions", {"task": task("cup_3"), "mode": "llm",
                                            "observation": world.observation()})
            t0 = time.perf_counter()
            _, verdicts = run_episode(post, world, start=session, stop_after=3)
            took = time.perf_counter() - t0
            failed = [v for v in verdicts if v["status"] == "failure"]
            assert failed and failed[0]["recovery"]["source"] == "symbolic"
            assert failed[0]["recovery"]["adopted"] is True
            assert took < 10.0, f"three steps with a hanging LLM took {took:.1f}s (96 s a step before)"

            fake.reset()  # the hanging replies the deadline left unread
            fake.push("\n".join(["navigate_to_obj(cup_2)", "pick_up(cup_2)"] * 10_000))
            world = CupWorld("cup_2", drop_at=3)
            session = post("/v1/sessions", {"task": task("cup_2"), "mode": "llm_unvalidated",
                                            "observation": world.observation()})
            t0 = time.perf_counter()
            sid, verdicts = run_episode(post, world, start=session, stop_after=3)
            assert time.perf_counter() - t0 < 20.0
            failed = [v for v in verdicts if v["status"] == "failure"]
            assert failed and len(failed[0]["remaining_plan"]) <= 20
            assert "more than the 20" in failed[0]["recovery"]["reason"]
            events = c.get(f"/v1/sessions/{sid}/events")
            assert events.status_code == 200 and len(events.content) < 300_000
            # the session is not bricked: the next step is judged
            obs, _, _ = world.act({"name": "navigate_to_obj", "args": ["floor_1"]})
            r = c.post(f"/v1/sessions/{sid}/steps",
                       json={"action": "navigate_to_obj(floor_1)", "observation": obs})
            assert r.status_code == 200, r.text


# ------------------------------------------------------------ 2. fairness and load
def test_the_worker_serves_the_session_that_used_least_prolog_time_first(
        app_client: TestClient) -> None:
    bridge = _bridge(app_client)
    worker = bridge._worker
    worker._charge("session:greedy", 30.0)  # it has just used the engine a lot
    order: list[str] = []
    blocker = Blocker(bridge, seconds=10)
    futures = []
    try:
        for key in ("greedy", "greedy", "greedy", "quiet"):
            fut: Future[Any] = Future()
            worker.submit(bridge_mod._Job(lambda e, left, k=key: order.append(k), fut,
                                          time.monotonic() + 10, 10, key=f"session:{key}"),
                          max_pending=None)
            futures.append(fut)
    finally:
        blocker.done()
    for fut in futures:
        fut.result(timeout=10)
    assert order[0] == "quiet", order


def test_a_job_passed_over_for_cheaper_ones_goes_first_once_it_has_waited(
        app_client: TestClient) -> None:
    """Aging (bridge.FAIR_AGING): a slightly dearer job (its session used 40 ms of Prolog
    lately: 10 ms of rank) is passed over by fresh jobs only until its wait has earned
    that back, not for as long as fresh ones keep coming (that was a p99 of 1-2 s at 100
    sessions)."""
    bridge = _bridge(app_client)
    worker = bridge._worker
    worker._charge("session:busy", 0.04)
    wait_s = 0.01 * 1.5 / bridge_mod.FAIR_AGING  # 1.5 times the wait that earns 10 ms back
    order: list[str] = []

    def job(key: str, queued: float) -> Future[Any]:
        fut: Future[Any] = Future()
        j = bridge_mod._Job(lambda e, left, k=key: order.append(k), fut,
                            time.monotonic() + 10, 10, key=f"session:{key}")
        j.queued = queued
        worker.submit(j, max_pending=None)
        return fut

    blocker = Blocker(bridge, seconds=10)
    try:
        now = time.monotonic()
        futures = [job("busy", now - wait_s), job("fresh-1", now), job("fresh-2", now)]
        # the same session charge, queued just now: the fresh ones go first, as before
        futures += [job("busy", now)]
    finally:
        blocker.done()
    for fut in futures:
        fut.result(timeout=10)
    assert order == ["busy", "fresh-1", "fresh-2", "busy"], order


def _heavy_session(n: int = 150) -> dict[str, Any]:
    """A session whose plan check is expensive: 150 mugs, a 480-step plan into a closed
    cabinet (every step must be projected, then repaired)."""
    mugs = [f"beaker_{i}" for i in range(n)]
    objects = [{"id": m, "class": "Mug", "states": ["clean", "empty"]} for m in mugs] + [
        {"id": "countertop_1", "class": "CounterTop", "states": []},
        {"id": "cabinet_1", "class": "Cabinet", "states": ["closed"]}]
    triples = [[m, "on_top_of", "countertop_1"] for m in mugs] + [
        [a, "near", b] for a, b in itertools.pairwise(mugs)]
    plan: list[str] = []
    for m in mugs[:120]:
        plan += [f"navigate_to_obj({m})", f"pick_up({m})", "navigate_to_obj(cabinet_1)",
                 f"put_in({m}, cabinet_1)"]
    return {"task": {"name": "Stow the beakers", "plan": plan,
                     "success": {"triples": [[m, "inside", "cabinet_1"] for m in mugs[:40]]}},
            "observation": {"objects": objects, "triples": triples}}


@pytest.mark.heavy
def test_load_four_explosive_senders_do_not_starve_another_session(tmp_path: Path) -> None:
    """While 4 clients send expensive sessions, another session's steps answer in < 1 s
    and /healthz in < 100 ms (a real server; timing-sensitive, hence heavy)."""
    import httpx

    from api_support import Server

    with Server(tmp_path / "load.db", RECOVER_PROLOG_TIME_LIMIT_S="0.5") as srv:
        heavy = _heavy_session()
        stop = threading.Event()
        codes: list[int] = []
        world = CupWorld("cup_6")
        with httpx.Client(base_url=srv.url, timeout=30) as h:
            r = h.post("/v1/sessions", json={"task": task("cup_6"),
                                             "observation": world.observation()})
            assert r.status_code == 201, r.text
            sid = r.json()["id"]

        def flood() -> None:
            with httpx.Client(base_url=srv.url, timeout=30) as h:
                while not stop.is_set():
                    codes.append(h.post("/v1/sessions", json=heavy).status_code)

        threads = [threading.Thread(target=flood, daemon=True) for _ in range(4)]
        for t in threads:
            t.start()
        step_times: list[float] = []
        health_times: list[float] = []
        try:
            time.sleep(2.0)  # the flood is under way
            with httpx.Client(base_url=srv.url, timeout=30) as h:
                assert h.get("/healthz").status_code == 200  # a probe polls: it has a result
                for _ in range(10):
                    t0 = time.perf_counter()
                    hz = h.get("/healthz")
                    health_times.append(time.perf_counter() - t0)
                    assert hz.status_code == 200, hz.text
                    obs, _, _ = world.act({"name": "navigate_to_obj", "args": ["cup_6"]})
                    t0 = time.perf_counter()
                    s = h.post(f"/v1/sessions/{sid}/steps",
                               json={"action": "navigate_to_obj(cup_6)", "observation": obs})
                    step_times.append(time.perf_counter() - t0)
                    assert s.status_code == 200, s.text
        finally:
            stop.set()
            for t in threads:
                t.join(timeout=30)
        assert codes, "the flood sent nothing"
        assert max(health_times) < 0.1, health_times
        assert max(step_times) < 1.0, step_times


# ------------------------------------------------------------ 8. upload body timeout
def test_a_trickled_body_gets_408_instead_of_holding_the_connection() -> None:
    import asyncio

    from recover.api.app import BodyTimeout

    reached: list[bool] = []

    async def app(scope: Any, receive: Any, send: Any) -> None:
        while (await receive()).get("more_body"):
            pass
        reached.append(True)

    async def trickle() -> dict[str, Any]:
        await asyncio.sleep(0.05)
        return {"type": "http.request", "body": b"x", "more_body": True}

    sent: list[dict[str, Any]] = []

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    async def run() -> float:
        t0 = time.perf_counter()
        await BodyTimeout(app, seconds=0.3)({"type": "http"}, trickle, send)
        return time.perf_counter() - t0

    took = asyncio.run(run())
    assert 0.25 < took < 2.0
    assert not reached and sent[0]["status"] == 408
    assert json.loads(sent[1]["body"])["error"]["code"] == "request_timeout"


def test_a_normal_body_passes_the_timeout(app_client: TestClient) -> None:
    assert app_client.post("/v1/sessions", json={"task": task("cup_1")}).status_code == 201


def test_a_kb_behind_the_log_catches_up_incrementally(app_client: TestClient,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """When the log is ahead of this process's Prolog state (another replica appended), only
    the missing events are replayed, and the verdicts are those of an uninterrupted run."""
    import dataclasses

    from api_support import comparable

    def post(path: str, body: dict[str, Any]) -> dict[str, Any]:
        r = app_client.post(path, json=body)
        assert r.status_code < 300, r.text
        return r.json()

    _, reference = run_episode(post, CupWorld("cup_2", drop_at=3))
    world = CupWorld("cup_2", drop_at=3)
    sid, first = run_episode(post, world, stop_after=3)
    service = app_client.app.state.service  # type: ignore[attr-defined]
    rec = service.store.get_session(sid)
    assert rec.seq == 3 and service._live[sid] == 3
    service._forget(sid)  # rebuild this process's KB as it was after event 1 only
    service._ensure_live(dataclasses.replace(rec, seq=1))
    assert service._live[sid] == 1
    replayed: list[str] = []
    real_step = service.kb.step

    def counting_step(*a: Any, **k: Any) -> Any:
        if k.get("recover") is False:
            replayed.append(k["action"]["name"])
        return real_step(*a, **k)

    monkeypatch.setattr(service.kb, "step", counting_step)
    start = {"id": sid, "next_action": first[-1]["next_action"]}
    _, rest = run_episode(post, world, start=start)
    assert len(replayed) == 2, replayed  # events 2 and 3, not the whole log
    assert [comparable(v) for v in first + rest] == [comparable(v) for v in reference]


def test_a_long_replay_is_spread_over_requests_within_its_budget(tmp_path: Path) -> None:
    """After a restart the first step replays the log; with RECOVER_REPLAY_BUDGET_S tiny,
    each request replays at least one event, answers 503 'replaying' with Retry-After, and
    keeps its progress, until the step itself is judged like in an uninterrupted run."""
    from api_support import comparable

    with TestClient(create_app(make_settings(tmp_path, replay_budget_s=1e-6))) as c:
        def post(path: str, body: dict[str, Any]) -> dict[str, Any]:
            r = c.post(path, json=body)
            assert r.status_code < 300, r.text
            return r.json()

        _, reference = run_episode(post, CupWorld("cup_8", drop_at=3))
        world = CupWorld("cup_8", drop_at=3)
        sid, first = run_episode(post, world, stop_after=4)
        service = c.app.state.service  # type: ignore[attr-defined]
        service._forget(sid)  # as after a restart: nothing of it in Prolog
        action = first[-1]["next_action"]
        act = {"name": action["name"], "args": action["args"]}
        obs, ok, sound = world.act(act)
        body = {"action": act, "action_success": ok, "observation": obs,
                **({"sound": sound} if sound else {})}
        refusals = []
        for _ in range(10):
            r = c.post(f"/v1/sessions/{sid}/steps", json=body)
            if r.status_code != 503:
                break
            assert r.json()["error"]["code"] == "replaying" and r.headers["Retry-After"] == "1"
            refusals.append(r.json()["error"]["details"]["replayed"])
        assert r.status_code == 200, r.text
        assert refusals == [1, 2, 3], refusals  # one event per request, progress kept
        assert comparable(r.json()) == comparable(reference[len(first)])


def test_the_baseline_verifier_and_recovery_share_one_llm_deadline(tmp_path: Path) -> None:
    """llm_baseline asks the LLM twice per failed step (verify, then re-plan): both together
    stay within RECOVER_LLM_DEADLINE_S."""
    import recover.llm.client  # noqa: F401 - sets LITELLM_LOCAL_MODEL_COST_MAP before litellm loads

    pytest.importorskip("litellm", reason="the llm extra is not installed")
    from recover.testing import FakeLLMServer, FakeReply

    with FakeLLMServer() as fake:
        settings = make_settings(tmp_path, llm_api_base=fake.url, llm_model="openai/gpt-4o",
                                 llm_timeout_s=30, llm_retries=0, llm_deadline_s=3.0)
        with TestClient(create_app(settings)) as c:
            world = CupWorld("cup_1")
            r = c.post("/v1/sessions", json={"task": task("cup_1"), "mode": "llm_baseline",
                                             "observation": world.observation()})
            assert r.status_code == 201, r.text
            sid = r.json()["id"]
            fake.push(FakeReply(content="No. The robot did not reach the cup.", delay_s=2.5),
                      FakeReply.timeout(20, "navigate_to_obj(cup_1)"))
            obs, _, _ = world.act({"name": "navigate_to_obj", "args": ["cup_1"]})
            t0 = time.perf_counter()
            v = c.post(f"/v1/sessions/{sid}/steps",
                       json={"action": "navigate_to_obj(cup_1)", "observation": obs})
            took = time.perf_counter() - t0
            assert v.status_code == 200, v.text
            assert v.json()["status"] == "failure"  # the verifier said No
            assert took < 4.5, f"verify + recovery took {took:.1f}s with a 3 s deadline"
