"""Bad input: the one error body, 4xx never 5xx, accepted values listed, nothing changed."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from api_support import CupWorld, make_settings, scene, task
from recover.api.app import create_app


def _error(r: Any, status: int, code: str | None = None) -> dict[str, Any]:
    assert r.status_code == status, f"expected {status}, got {r.status_code}: {r.text[:1000]}"
    body = r.json()
    assert set(body) == {"error"} and {"code", "message", "details"} <= set(body["error"])
    if code is not None:
        assert body["error"]["code"] == code, body
    return body["error"]


@pytest.fixture(scope="module")
def limited(module_tmp: Path) -> Iterator[TestClient]:
    """An app with small limits, so the limit checks are cheap to reach."""
    s = make_settings(module_tmp / "limited", max_body_bytes=4096, max_objects=3,
                      max_triples=4, max_plan_len=3, max_id_len=16)
    with TestClient(create_app(s)) as c:
        yield c


@pytest.fixture
def sid(client: TestClient) -> str:
    r = client.post("/v1/sessions", json={"task": task(), "observation": CupWorld().observation()})
    assert r.status_code == 201
    return str(r.json()["id"])


def _step(action: Any = "navigate_to_obj(cup_4)", **kw: Any) -> dict[str, Any]:
    return {"action": action, "observation": kw.pop("observation", CupWorld().observation()), **kw}


# ---------------------------------------------------------------------------- shape
def test_a_malformed_step_names_every_bad_field(client: TestClient, sid: str) -> None:
    e = _error(client.post(f"/v1/sessions/{sid}/steps",
                           json={"action": 12345, "observation": "not an observation"}),
               422, "validation_error")
    fields = {d["field"] for d in e["details"]["errors"]}
    assert fields == {"body.action", "body.observation"}
    assert e["message"].startswith("body.action")


def test_missing_fields_and_wrong_types(client: TestClient, sid: str) -> None:
    e = _error(client.post(f"/v1/sessions/{sid}/steps", json={}), 422)
    assert {d["field"] for d in e["details"]["errors"]} == {"body.action", "body.observation"}
    e = _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(action_success="yes")), 422)
    assert e["details"]["errors"][0]["field"] == "body.action_success"
    e = _error(client.post("/v1/sessions", json={"task": task(), "obsevation": {}}), 422)
    assert e["details"]["errors"][0]["field"] == "body.obsevation"  # typos are not ignored


def test_not_json_is_a_4xx(client: TestClient) -> None:
    r = client.post("/v1/sessions", content=b"{not json", headers={"content-type": "application/json"})
    assert 400 <= r.status_code < 500 and "error" in r.json()


def test_unknown_routes_and_methods(client: TestClient) -> None:
    _error(client.get("/v1/nothing-here"), 404, "not_found")
    _error(client.put("/v1/sessions"), 405, "method_not_allowed")


# ---------------------------------------------------------------------------- vocabulary
@pytest.mark.parametrize("mutate,field,kind,value", [
    (lambda o: o["triples"].append(["cup_4", "levitating_over", "floor_1"]),
     "body.observation.triples.3.1", "relation", "levitating_over"),
    (lambda o: o["objects"][0].update(states=["sparkly"]),
     "body.observation.objects.0.states.0", "state", "sparkly"),
    (lambda o: o["objects"][0].update({"class": "Mugg"}),
     "body.observation.objects.0.class", "class", "Mugg"),
])
def test_unknown_vocabulary_lists_the_accepted_values(client: TestClient, sid: str, mutate: Any,
                                                      field: str, kind: str, value: str) -> None:
    obs = CupWorld().observation()
    mutate(obs)
    e = _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(observation=obs)), 422,
               "unknown_vocabulary")
    d = e["details"]
    assert (d["field"], d["kind"], d["value"]) == (field, kind, value)
    assert len(d["accepted"]) > 5 and value not in d["accepted"]


def test_a_near_miss_gets_a_suggestion(client: TestClient, sid: str) -> None:
    obs = CupWorld().observation()
    obs["objects"][0]["class"] = "Mugg"
    d = _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(observation=obs)), 422)["details"]
    assert "Mug" in d["did_you_mean"]


def test_unknown_sound_action_and_human_class(client: TestClient, sid: str) -> None:
    d = _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(sound="BoomSound")), 422,
               "unknown_vocabulary")["details"]
    assert d["kind"] == "sound" and "ObjectDropSound" in d["accepted"]
    d = _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(action="teleport(cup_4)")),
               422, "unknown_vocabulary")["details"]
    assert "pick_up" in d["accepted"]
    d = _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(action="pick_up(a, b)")),
               422, "invalid_input")["details"]
    assert d["expected"] == ["object"]
    d = _error(client.post("/v1/sessions", json={"task": task(), "humans": [
        {"id": "h", "classes": ["Carnivore"]}]}), 422, "unknown_vocabulary")["details"]
    assert "Vegan" in d["accepted"]
    d = _error(client.post("/v1/sessions", json={"task": {**task(), "plan": ["fly(cup_4)"]}}),
               422)["details"]
    assert d["field"] == "body.task.plan.0"


def test_a_rejected_request_changes_nothing(client: TestClient, sid: str) -> None:
    before = client.get(f"/v1/sessions/{sid}").json()
    bad = CupWorld().observation()
    bad["triples"].append(["cup_4", "levitating_over", "floor_1"])
    for body in (_step(observation=bad), _step(sound="BoomSound"), _step(action="fly(x)"),
                 {"action": "pick_up(cup_4)", "observation": "x"}):
        assert client.post(f"/v1/sessions/{sid}/steps", json=body).status_code == 422
    after = client.get(f"/v1/sessions/{sid}").json()
    assert after == before
    # ... and the session goes on as if nothing had been posted
    v = client.post(f"/v1/sessions/{sid}/steps", json=_step()).json()
    assert v["step"] == 1 and v["status"] == "success" and not v["deviated"]


def test_a_rejected_session_is_not_created(client: TestClient) -> None:
    total = client.get("/v1/sessions").json()["total"]
    obs = CupWorld().observation()
    obs["objects"].append({"id": "cup_4", "class": "Cup", "states": []})  # duplicate id
    _error(client.post("/v1/sessions", json={"task": task(), "observation": obs}), 422)
    assert client.get("/v1/sessions").json()["total"] == total


def test_observation_forms_are_exclusive(client: TestClient, sid: str) -> None:
    obs = {**CupWorld().observation(), "thor": {"objects": []}}
    _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(observation=obs)), 422)


def test_thor_metadata_nested_too_deeply_is_refused(client: TestClient, sid: str) -> None:
    deep: Any = {}
    for _ in range(60):
        deep = {"x": deep}
    r = client.post(f"/v1/sessions/{sid}/steps", json=_step(observation={"thor": deep}))
    assert 400 <= r.status_code < 500


def test_unknown_class_lookup_is_404(client: TestClient) -> None:
    _error(client.get("/v1/ontology/classes/NoSuchClass"), 404, "class_not_found")
    _error(client.get("/v1/ontology/classes/" + "x" * 5000), 404, "class_not_found")


# ---------------------------------------------------------------------------- limits
def test_body_too_large_is_413(limited: TestClient) -> None:
    _error(limited.post("/v1/sessions", content=b"x" * 5000,
                        headers={"content-type": "application/json"}), 413, "payload_too_large")

    def chunks() -> Iterator[bytes]:  # no Content-Length: the limit still holds
        for _ in range(10):
            yield b" " * 1000

    _error(limited.post("/v1/sessions", content=chunks(),
                        headers={"content-type": "application/json"}), 413)


SHORT = {"name": "short", "plan": ["navigate_to_obj(cup_4)"]}


@pytest.mark.parametrize("body,field", [
    ({"task": {**task(), "plan": ["navigate_to_obj(cup_4)"] * 4}}, "body.task.plan"),
    ({"task": {**task(), "plan": ["pick_up(" + "c" * 17 + ")"]}}, "body.task.plan.0"),
    ({"task": SHORT, "observation": {"objects": [
        {"id": f"cup_{i}", "class": "Cup"} for i in range(4)]}}, "body.observation.objects"),
    ({"task": SHORT, "observation": {"triples": [["a", "near", "b"]] * 5}},
     "body.observation.triples"),
])
def test_structural_limits(limited: TestClient, body: dict[str, Any], field: str) -> None:
    e = limited.post("/v1/sessions", json=body).json()["error"]
    assert e["code"] in ("limit_exceeded", "invalid_input") and e["details"]["field"] == field


# ---------------------------------------------------------------------------- auth
def test_api_key_on_every_v1_route(tmp_path: Path) -> None:
    with TestClient(create_app(make_settings(tmp_path, api_key="s3cret"))) as c:
        assert c.get("/healthz").status_code == 200
        assert c.get("/metrics").status_code == 200
        routes = [("POST", "/v1/sessions"), ("GET", "/v1/sessions"), ("GET", "/v1/sessions/x"),
                  ("GET", "/v1/sessions/x/events"), ("DELETE", "/v1/sessions/x"),
                  ("POST", "/v1/sessions/x/steps"), ("POST", "/v1/sessions/x/observations"),
                  ("GET", "/v1/ontology/failures"), ("GET", "/v1/ontology/sounds"),
                  ("GET", "/v1/ontology/classes/Mug")]
        for method, path in routes:
            _error(c.request(method, path, json={}), 401, "unauthorized")
            _error(c.request(method, path, json={}, headers={"X-API-Key": "wrong"}), 401)
        assert c.get("/v1/sessions", headers={"X-API-Key": "s3cret"}).status_code == 200
        assert c.get("/v1/sessions", headers={"Authorization": "Bearer s3cret"}).status_code == 200
        r = c.post("/v1/sessions", json={"task": task()}, headers={"X-API-Key": "s3cret"})
        assert r.status_code == 201


# ---------------------------------------------------------------------------- hostile
HOSTILE = [
    "'),halt,('", "\"), halt, (\"", "shell('rm -rf /')", "a'b\"c", "x:- halt.", "ünïcødé_☕",
    "Mug|+01.20|+00.90|-00.30", "[1,2]", "{\"a\":1}", "\\", "%", "0", "_G123", "A",
    "l" * 250,
]


@pytest.mark.parametrize("hostile", HOSTILE)
def test_hostile_object_ids_are_stored_verbatim(client: TestClient, hostile: str) -> None:
    obs = scene(hostile, ["on_top_of", "diningtable_1"], None)
    body = {"task": {"name": hostile, "goal": hostile, "plan": [
        {"name": "navigate_to_obj", "args": [hostile]}, {"name": "pick_up", "args": [hostile]}]},
        "humans": [{"id": hostile, "classes": ["Vegan"]}], "observation": obs}
    r = client.post("/v1/sessions", json=body)
    assert r.status_code == 201, r.text
    s = r.json()
    assert s["task"]["name"] == hostile and s["next_action"]["args"] == [hostile]
    v = client.post(f"/v1/sessions/{s['id']}/steps",
                    json={"action": s["next_action"], "observation": obs})
    assert v.status_code == 200, v.text
    ev = client.get(f"/v1/sessions/{s['id']}/events").json()["events"][0]
    assert ev["action"]["args"] == [hostile]
    assert [hostile, "on_top_of", "diningtable_1"] in ev["observation"]["triples"]


@pytest.mark.parametrize("hostile", ["'),halt,('", "shell('ls')", "Mug'), halt, ('", "☕"])
def test_hostile_names_in_vocabulary_fields_are_rejected(client: TestClient, sid: str,
                                                         hostile: str) -> None:
    for obs_mut in ("class", "state", "relation"):
        obs = CupWorld().observation()
        if obs_mut == "class":
            obs["objects"][0]["class"] = hostile
        elif obs_mut == "state":
            obs["objects"][0]["states"] = [hostile]
        else:
            obs["triples"].append(["cup_4", hostile, "floor_1"])
        _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(observation=obs)), 422)
    _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(sound=hostile)), 422)
    _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(action=hostile)), 422)
    _error(client.post(f"/v1/sessions/{sid}/steps",
                       json=_step(action={"name": hostile, "args": ["cup_4"]})), 422)


def test_control_characters_and_lone_surrogates_are_rejected(client: TestClient, sid: str) -> None:
    obs = CupWorld().observation()
    obs["objects"][0]["id"] = "cup\x00_4"
    _error(client.post(f"/v1/sessions/{sid}/steps", json=_step(observation=obs)), 422)
    raw = json.dumps({"task": {**task(), "name": "PLACEHOLDER"}}).replace("PLACEHOLDER", "\\ud800")
    _error(client.post("/v1/sessions", content=raw.encode(),
                       headers={"content-type": "application/json"}), 422)


def test_deeply_nested_and_huge_json_leave_the_server_healthy(client: TestClient, sid: str) -> None:
    deep = "[" * 100_000 + "]" * 100_000
    r = client.post(f"/v1/sessions/{sid}/steps", content=deep.encode(),
                    headers={"content-type": "application/json"})
    assert 400 <= r.status_code < 500
    nested = '{"action": "pick_up(cup_4)", "observation": {"objects": ' + "[" * 500 + "]" * 500 + "}}"
    r = client.post(f"/v1/sessions/{sid}/steps", content=nested.encode(),
                    headers={"content-type": "application/json"})
    assert 400 <= r.status_code < 500
    huge = {"action": "pick_up(cup_4)", "observation": {"objects": [], "triples": [["a", "near", "b"]] * 200_000}}
    r = client.post(f"/v1/sessions/{sid}/steps", json=huge)
    assert r.status_code == 413
    assert client.get("/healthz").json()["status"] == "ok"
    assert client.post(f"/v1/sessions/{sid}/steps", json=_step()).status_code == 200
