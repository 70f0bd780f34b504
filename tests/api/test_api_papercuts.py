"""API papercuts a new user hit (issue 13, item 5), each checked against a real app."""

from __future__ import annotations

from datetime import datetime
from pathlib import Path
from typing import Any

from fastapi.testclient import TestClient
from test_ui import run_episode

from api_support import make_settings
from recover.api.app import create_app


def test_failure_step_is_the_step_it_happened_at(post: Any) -> None:
    _, verdicts = run_episode(post)
    drop = verdicts[2]
    assert drop["step"] == 3 and drop["failures"]
    assert all(f["step"] == 3 for f in drop["failures"])


def test_times_are_also_iso_8601(client: TestClient, post: Any) -> None:
    sid, _ = run_episode(post)
    detail = client.get(f"/v1/sessions/{sid}").json()
    for key in ("created_at", "updated_at"):
        iso = detail[f"{key}_iso"]
        assert iso.endswith("Z")
        assert abs(datetime.fromisoformat(iso.replace("Z", "+00:00")).timestamp()
                   - detail[key]) < 0.001
    assert all("at_iso" in e for e in detail["timeline"])
    assert all("at_iso" in e for e in client.get(f"/v1/sessions/{sid}/events").json()["events"])
    listed = client.get("/v1/sessions").json()["sessions"][0]
    assert "created_at_iso" in listed and "updated_at_iso" in listed


def test_evidence_is_typed_in_the_schema(client: TestClient) -> None:
    spec = client.get("/openapi.json").json()
    ev = spec["components"]["schemas"]["FailureOut"]["properties"]["evidence"]
    assert ev["type"] == "array"
    assert {"type": "object"} in [{"type": b.get("type")} for b in ev["items"]["anyOf"]]
    assert "triple" in ev["description"]


def test_no_lock_icons_without_a_key(client: TestClient) -> None:
    spec = client.get("/openapi.json").json()
    assert "securitySchemes" not in spec.get("components", {})
    for item in spec["paths"].values():
        for op in item.values():
            assert "security" not in op
            assert "401" not in op.get("responses", {})


def test_with_a_key_the_401_example_is_a_401(tmp_path: Path) -> None:
    with TestClient(create_app(make_settings(tmp_path, api_key="k3y"))) as c:
        spec = c.get("/openapi.json", headers={"X-API-Key": "k3y"}).json()
        assert spec["components"]["securitySchemes"]
        op = spec["paths"]["/v1/sessions"]["post"]
        assert op["security"]
        example = op["responses"]["401"]["content"]["application/json"]["example"]
        assert example["error"]["code"] == "unauthorized"
        assert "API key" in example["error"]["message"]
        assert "requires its API key" in spec["info"]["description"]


def test_did_you_mean(client: TestClient) -> None:
    r = client.get("/v1/ontology/classes/Mugg")
    assert r.status_code == 404
    err = r.json()["error"]
    assert "Mug" in err["details"]["did_you_mean"] and "did you mean" in err["message"]
    r = client.get("/v1/ontology/classes/droppingobjfailure")
    assert "DroppingObjFailure" in r.json()["error"]["details"]["did_you_mean"]
    r = client.get("/v1/ontology/classes/Zzzzqqq")
    assert r.status_code == 404 and "did_you_mean" not in r.json()["error"]["details"]


def test_json_decode_error_reads_as_a_body_problem(client: TestClient) -> None:
    r = client.post("/v1/sessions", content=b'{"task": {"name": "x",}}',
                    headers={"Content-Type": "application/json"})
    assert r.status_code == 422
    err = r.json()["error"]
    assert err["message"].startswith("body: the request body is not valid JSON")
    assert "at character" in err["message"]
    assert "JSON decode error" not in err["message"]


def test_example_names_say_what_they_do(client: TestClient) -> None:
    spec = client.get("/openapi.json").json()
    examples = spec["paths"]["/v1/sessions"]["post"]["requestBody"]["content"][
        "application/json"]["examples"]
    assert all("contract-check" not in e["summary"] for e in examples.values())


def test_metrics_count_failures_found_at_session_creation(client: TestClient, post: Any) -> None:
    def count(text: str, cls: str) -> float:
        for line in text.splitlines():
            if line.startswith(f'recover_failures_total{{failure_class="{cls}"}}'):
                return float(line.split()[-1])
        return 0.0

    before = count(client.get("/metrics").text, "EnclosedObjectFailure")
    scene = {"objects": [{"id": "apple_5", "class": "Apple", "states": []},
                         {"id": "fridge_4", "class": "Fridge", "states": ["closed"]}],
             "triples": [["apple_5", "inside", "fridge_4"], ["nothing", "inside", "robot_gripper"]]}
    s = post("/v1/sessions", {"task": {"name": "apple", "plan": [
        "navigate_to_obj(apple_5)", "pick_up(apple_5)"]}, "observation": scene})
    assert [f["class"] for f in s["plan_check"]["failures"]] == ["EnclosedObjectFailure"]
    assert count(client.get("/metrics").text, "EnclosedObjectFailure") == before + 1


def test_fallback_reason_does_not_repeat_itself() -> None:
    from recover.recovery.orchestrator import RecoveryContext, _symbolic_result

    ctx = RecoveryContext(kb=None, session_id="s", mode="llm", failures=[],
                          symbolic={"strategy": "PickUpDroppedObject", "plan": [
                              {"name": "pick_up", "args": ["cup_4"]}], "validated": True},
                          remaining_plan=[], task={}, humans=[], observation=None)
    text = _symbolic_result(ctx, reason="no LLM configured").reason
    assert text == "no LLM configured; fell back to the symbolic recovery (PickUpDroppedObject)"
