"""The session endpoints through the app (TestClient, real KnowledgeBase, temp SQLite)."""

from __future__ import annotations

from typing import Any

from fastapi.testclient import TestClient

from api_support import CupWorld, run_episode, scene, task


def _create(client: TestClient, **body: Any) -> dict[str, Any]:
    r = client.post("/v1/sessions", json={"task": task(), **body})
    assert r.status_code == 201, r.text
    return r.json()


def test_create_returns_id_plan_next_action_and_plan_check(client: TestClient) -> None:
    s = _create(client, observation=CupWorld().observation())
    assert isinstance(s["id"], str) and s["id"]
    assert [a["text"] for a in s["plan"]] == task()["plan"]
    assert s["next_action"] == {"name": "navigate_to_obj", "args": ["cup_4"],
                                "text": "navigate_to_obj(cup_4)"}
    assert s["plan_check"]["checked"] and s["plan_check"]["failures"] == []
    assert s["mode"] == "symbolic" and s["remaining_plan"] == s["plan"]


def test_without_an_observation_the_plan_is_not_checked(client: TestClient) -> None:
    s = _create(client)
    assert s["plan_check"] == {"failures": [], "repaired_plan": None, "recovery": None,
                               "adopted": False, "checked": False}


def test_a_repaired_plan_is_adopted(client: TestClient) -> None:
    t = task()
    t["plan"] = t["plan"][1:]  # pick_up without walking to the cup first
    r = client.post("/v1/sessions", json={"task": t, "observation": CupWorld().observation()})
    s = r.json()
    assert r.status_code == 201
    assert [f["class"] for f in s["plan_check"]["failures"]] == ["MissingNavigationFailure"]
    assert s["plan_check"]["adopted"] is True
    assert s["plan"] == s["plan_check"]["repaired_plan"]
    assert s["next_action"]["text"] == "navigate_to_obj(cup_4)"
    assert [a["text"] for a in s["task"]["plan"]] == t["plan"]  # the submitted plan is kept


def test_get_shows_timeline_recoveries_and_cost(client: TestClient, post) -> None:  # type: ignore[no-untyped-def]
    sid, verdicts = run_episode(post, CupWorld(drop_at=3))
    r = client.get(f"/v1/sessions/{sid}")
    assert r.status_code == 200
    g = r.json()
    assert g["steps"] == len(verdicts) and g["done"] is True
    assert [e["status"] for e in g["timeline"]] == [v["status"] for v in verdicts]
    assert len(g["recoveries"]) == 1 and g["recoveries"][0]["source"] == "symbolic"
    assert g["cost"]["llm_calls"] == 0 and g["cost"]["cost_usd"] == 0.0
    assert g["cost"]["budget_usd"] == 5.0 and g["cost"]["latency"]["count"] == len(verdicts)


def test_events_hold_each_request_and_its_verdict(client: TestClient, post) -> None:  # type: ignore[no-untyped-def]
    sid, verdicts = run_episode(post, CupWorld(), stop_after=2)
    r = client.get(f"/v1/sessions/{sid}/events")
    assert r.status_code == 200
    events = r.json()["events"]
    assert [e["seq"] for e in events] == [1, 2]
    assert [e["verdict"] for e in events] == verdicts  # exactly what was answered
    assert events[1]["action"]["text"] == "pick_up(cup_4)" and events[1]["sound"] == "PickUpObjectSound"
    assert ["cup_4", "inside", "robot_gripper"] in events[1]["observation"]["triples"]


def test_list_sessions_pages_newest_first(client: TestClient) -> None:
    ids = [_create(client)["id"] for _ in range(3)]
    r = client.get("/v1/sessions", params={"limit": 2})
    body = r.json()
    assert r.status_code == 200 and body["limit"] == 2 and body["total"] >= 3
    assert [s["id"] for s in body["sessions"]] == ids[::-1][:2]
    assert client.get("/v1/sessions", params={"limit": 0}).status_code == 422


def test_delete_then_404(client: TestClient) -> None:
    sid = _create(client)["id"]
    assert client.delete(f"/v1/sessions/{sid}").json() == {"id": sid, "deleted": True}
    for method, path in [("GET", f"/v1/sessions/{sid}"), ("GET", f"/v1/sessions/{sid}/events"),
                         ("DELETE", f"/v1/sessions/{sid}")]:
        r = client.request(method, path)
        assert r.status_code == 404 and r.json()["error"]["code"] == "session_not_found"
    r = client.post(f"/v1/sessions/{sid}/steps",
                    json={"action": "pick_up(cup_4)", "observation": scene("cup_4", None, "cup_4")})
    assert r.status_code == 404


def test_humans_and_mode_are_kept(client: TestClient) -> None:
    s = _create(client, humans=[{"id": "human_1", "classes": ["Vegan"]}], mode="llm")
    assert s["humans"] == [{"id": "human_1", "classes": ["Vegan"]}] and s["mode"] == "llm"


def test_a_whole_task_file_can_be_posted_as_the_task(client: TestClient) -> None:
    t = {**task(), "id": "T0", "category": "easy", "scene": {"objects": []}, "objects": ["cup_4"]}
    assert client.post("/v1/sessions", json={"task": t}).status_code == 201
