"""The short path for steps and observations (recover.api.fast_steps) answers exactly as
FastAPI's routes do, takes the ordinary requests, and hands every unusual one on.

Each test runs the same requests against two apps, one with the short path
(``step_fast_path=True``, the default) and one without, and compares status, content type
and body (the random session ids and the measured latency aside). A spy counts the requests
the short path answered, so a comparison cannot pass by both apps taking the FastAPI route.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from api_support import make_settings
from recover.api import fast_steps
from recover.api.app import create_app
from recover_client import Controller, RecoverClient
from recover_client.injection import inject
from recover_client.kitchen import EmbeddedKitchen
from recover_client.tasks import load_task

KEY = "s3cret-key"


@pytest.fixture
def answered(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The paths the short path answered itself (it declined the others)."""
    seen: list[str] = []
    real = fast_steps.FastSteps._accept

    def spy(scope: Any, session_id: str, model: Any, body: bytes) -> Any:
        out = real(scope, session_id, model, body)
        if out is not None:
            seen.append(scope["path"])
        return out

    monkeypatch.setattr(fast_steps.FastSteps, "_accept", staticmethod(spy))
    return seen


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[TestClient, TestClient]]:
    """(short path on, short path off), each on its own database, with an API key."""
    tmp: Path = tmp_path_factory.mktemp("fast")
    (tmp / "on").mkdir()
    (tmp / "off").mkdir()
    with TestClient(create_app(make_settings(tmp / "on", api_key=KEY))) as on, \
            TestClient(create_app(make_settings(tmp / "off", api_key=KEY,
                                                step_fast_path=False))) as off:
        yield on, off


AUTH = {"Authorization": f"Bearer {KEY}"}


def _scene(where: list[str] | None, held: str | None) -> dict[str, Any]:
    triples = [["sinkbasin_1", "near", "diningtable_1"]]
    if where:
        triples.append(["cup_1", *where])
    triples.append([held or "nothing", "inside", "robot_gripper"])
    return {"objects": [{"id": "cup_1", "class": "Cup", "states": ["clean", "empty"]},
                        {"id": "diningtable_1", "class": "DiningTable", "states": []},
                        {"id": "sinkbasin_1", "class": "SinkBasin", "states": []},
                        {"id": "floor_1", "class": "Floor", "states": []}],
            "triples": triples}


SESSION = {"task": {"name": "Cup to the sink",
                    "success": {"triples": [["cup_1", "inside", "sinkbasin_1"]]},
                    "plan": ["navigate_to_obj(cup_1)", "pick_up(cup_1)",
                             "navigate_to_obj(sinkbasin_1)", "put_in(cup_1, sinkbasin_1)"]},
           "observation": _scene(["on_top_of", "diningtable_1"], None)}


def _same(a: Any, b: Any, *, sid_a: str = "", sid_b: str = "") -> None:
    """Equal answers: status, content type, and the body with ids and latency aside."""
    assert a.status_code == b.status_code, (a.text, b.text)
    assert a.headers["content-type"] == b.headers["content-type"]

    def scrub(v: Any) -> Any:  # what differs between any two runs: clocks
        if isinstance(v, dict):
            return {k: scrub(x) for k, x in v.items()
                    if k not in ("latency_ms", "at", "at_iso", "created_at", "created_at_iso")}
        if isinstance(v, list):
            return [scrub(x) for x in v]
        return v

    def norm(r: Any, sid: str) -> Any:
        return scrub(json.loads(r.text.replace(sid, "SID") if sid else r.text))

    assert norm(a, sid_a) == norm(b, sid_b)


def _sessions(pair: tuple[TestClient, TestClient], answered: list[str] | None = None,
              session: dict[str, Any] = SESSION) -> tuple[str, str]:
    """A new session on each app: the same answer both ways, the short path's own on `on`
    (the spy then forgets it, so that a test counts only what it posts afterwards)."""
    on, off = pair
    a = on.post("/v1/sessions", json=session, headers=AUTH)
    b = off.post("/v1/sessions", json=session, headers=AUTH)
    assert a.status_code == 201, a.text
    _same(a, b, sid_a=a.json()["id"], sid_b=b.json()["id"])
    if answered is not None:
        assert answered == ["/v1/sessions"], answered
        answered.clear()
    return a.json()["id"], b.json()["id"]


def test_an_episode_with_a_failure_gets_the_same_answers(pair, answered) -> None:  # type: ignore[no-untyped-def]
    """Steps, a deviating drop with its recovery, an observation, a retried seq and a
    wrong seq: the same answers both ways, and the short path answered the ordinary ones."""
    on, off = pair
    sid_on, sid_off = _sessions(pair, answered)
    held = _scene(None, "cup_1")
    bodies: list[tuple[str, dict[str, Any]]] = [
        ("steps", {"action": "navigate_to_obj(cup_1)", "action_success": True,
                   "observation": _scene(["on_top_of", "diningtable_1"], None), "seq": 1}),
        ("steps", {"action": "pick_up(cup_1)", "action_success": True, "sound": "PickUpObjectSound",
                   "observation": held, "seq": 2}),
        ("steps", {"action": "pick_up(cup_1)", "action_success": True, "sound": "PickUpObjectSound",
                   "observation": held, "seq": 2}),  # a retry: the stored answer
        ("steps", {"action": "navigate_to_obj(sinkbasin_1)", "action_success": True,
                   "observation": _scene(["on_top_of", "floor_1"], None)}),  # dropped
        ("observations", {"observation": _scene(["on_top_of", "floor_1"], None)}),
        ("steps", {"action": "navigate_to_obj(cup_1)", "observation": held, "seq": 99}),
    ]
    answers = []
    for route, body in bodies:
        a = on.post(f"/v1/sessions/{sid_on}/{route}", json=body, headers=AUTH)
        b = off.post(f"/v1/sessions/{sid_off}/{route}", json=body, headers=AUTH)
        _same(a, b, sid_a=sid_on, sid_b=sid_off)
        answers.append(a)
    assert [a.status_code for a in answers] == [200, 200, 200, 200, 200, 409]
    drop = answers[3].json()
    assert drop["status"] == "failure" and drop["recovery"], drop  # a drop, with a recovery
    assert len(answered) == len(bodies)  # every one of them on the short path
    # and the logs agree
    _same(on.get(f"/v1/sessions/{sid_on}/events", headers=AUTH),
          off.get(f"/v1/sessions/{sid_off}/events", headers=AUTH), sid_a=sid_on, sid_b=sid_off)


@pytest.mark.parametrize("case", [
    "no key", "wrong key", "x-api-key", "unknown session", "long id", "not json",
    "json list", "bad field", "extra field", "text/plain", "no content type", "unknown action",
])
def test_unusual_requests_get_the_same_answer(pair, answered, case: str) -> None:  # type: ignore[no-untyped-def]
    on, off = pair
    sid_on, sid_off = _sessions(pair, answered)
    ok = {"action": "navigate_to_obj(cup_1)", "observation": _scene(["on_top_of", "diningtable_1"], None)}
    headers: dict[str, str] = {**AUTH, "content-type": "application/json"}
    raw: bytes = json.dumps(ok).encode()
    sids = (sid_on, sid_off)
    short = False  # whether the short path should answer it itself
    if case == "no key":
        headers.pop("Authorization")
    elif case == "wrong key":
        headers["Authorization"] = "Bearer nope"
    elif case == "x-api-key":
        headers.pop("Authorization")
        headers["X-API-Key"] = KEY
        short = True
    elif case == "unknown session":
        sids = ("no-such-session", "no-such-session")
        short = True  # valid request; the service's 404 through the app's handler
    elif case == "long id":
        sids = ("x" * 201, "x" * 201)
    elif case == "not json":
        raw = b'{"action": '
    elif case == "json list":
        raw = b"[1, 2]"
    elif case == "bad field":
        raw = json.dumps({**ok, "action_success": "yes"}).encode()
    elif case == "extra field":
        raw = json.dumps({**ok, "colour": "red"}).encode()
    elif case == "text/plain":
        headers["content-type"] = "text/plain"
    elif case == "no content type":
        headers.pop("content-type")
    elif case == "unknown action":
        raw = json.dumps({**ok, "action": "grab(cup_1)"}).encode()
        short = True  # the model accepts it; the service's vocabulary check refuses it
    a = on.post(f"/v1/sessions/{sids[0]}/steps", content=raw, headers=headers)
    b = off.post(f"/v1/sessions/{sids[1]}/steps", content=raw, headers=headers)
    _same(a, b, sid_a=sid_on, sid_b=sid_off)
    assert a.status_code != 500
    assert bool(answered) == short, (case, a.status_code, a.text)


def test_a_paper_episode_runs_the_same_through_the_client(tmp_path: Path, answered) -> None:  # type: ignore[no-untyped-def]
    """T2 with a dropped-and-broken mug, driven by the robot controller over the embedded
    kitchen: every verdict the same with and without the short path."""
    runs = []
    for fast in (True, False):
        episode = inject(load_task("T2"), "DroppingAndBreakingObjFailure", seed=1)
        settings = make_settings(tmp_path / str(fast), step_fast_path=fast)
        with RecoverClient(app=create_app(settings)) as client:
            result = Controller(client, EmbeddedKitchen(faults=episode.faults, seed=1)).run(
                episode.task)
        steps = [{k: v for k, v in s.response.items() if k not in ("latency_ms", "session_id")}
                 for s in result.steps]
        runs.append((steps, result.detected, result.recovered, result.completed))
    assert runs[0] == runs[1]
    assert runs[0][1] and runs[0][3]  # detected and completed
    # the fast run's session and steps, all on the short path
    assert answered == ["/v1/sessions"] + [p for p in answered if p.endswith("/steps")]
    assert len(answered) == 1 + len(runs[0][0])


def test_a_plan_check_with_a_repair_gets_the_same_answer(pair, answered) -> None:  # type: ignore[no-untyped-def]
    """Session creation on the short path: a plan missing its pick-up, checked and
    repaired at creation, answers as FastAPI's route does (plan check, repaired plan,
    next action)."""
    broken = json.loads(json.dumps(SESSION))
    broken["task"]["plan"].remove("pick_up(cup_1)")
    sid_on, _ = _sessions(pair, answered, session=broken)
    on, _ = pair
    detail = on.get(f"/v1/sessions/{sid_on}", headers=AUTH).json()
    assert detail["plan_check"]["failures"] and detail["plan_check"]["adopted"], detail
    assert "pick_up(cup_1)" in [a["text"] for a in detail["plan"]], detail["plan"]


@pytest.mark.parametrize("case", ["no key", "bad field", "not json", "unknown action",
                                  "extra field"])
def test_unusual_session_creations_get_the_same_answer(pair, answered, case: str) -> None:  # type: ignore[no-untyped-def]
    on, off = pair
    headers = {**AUTH, "content-type": "application/json"}
    body: Any = json.loads(json.dumps(SESSION))
    short = False
    if case == "no key":
        headers.pop("Authorization")
    elif case == "bad field":
        body["task"]["plan"] = "navigate_to_obj(cup_1)"
    elif case == "unknown action":
        body["task"]["plan"] = ["grab(cup_1)"]
        short = True  # the model accepts it; the service's vocabulary check refuses it
    elif case == "extra field":
        body["colour"] = "red"
    raw = b'{"task": ' if case == "not json" else json.dumps(body).encode()
    a = on.post("/v1/sessions", content=raw, headers=headers)
    b = off.post("/v1/sessions", content=raw, headers=headers)
    assert a.status_code in (401, 422), a.text
    _same(a, b)
    assert bool(answered) == short, (case, a.status_code, a.text)
