"""``seq`` on steps and observations (DESIGN §5): idempotent retries, in one process.

The in-process app is the whole HTTP stack (routing, validation, the SQLite store, Prolog);
the retry-racing-its-original cases across processes are in test_concurrent_appends.py.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from fastapi.testclient import TestClient
from http_bench import episode

from recover.api.app import create_app
from recover.settings import Settings
from recover_client.client import Conflict, InProcessTransport, RecoverClient

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> Any:
    return create_app(Settings(db=str(tmp_path_factory.mktemp("seq") / "seq.db")))


@pytest.fixture(scope="module")
def client(app: Any) -> Iterator[TestClient]:
    with TestClient(app) as c:
        yield c


def _session(client: TestClient, cup: str) -> tuple[str, list[dict[str, Any]]]:
    session, steps = episode(cup)
    r = client.post("/v1/sessions", json=session)
    assert r.status_code == 201, r.text
    return r.json()["id"], steps


def _events(client: TestClient, sid: str) -> list[dict[str, Any]]:
    events: list[dict[str, Any]] = client.get(f"/v1/sessions/{sid}/events").json()["events"]
    return events


def test_the_same_seq_and_body_is_answered_from_the_log(client: TestClient) -> None:
    sid, steps = _session(client, "cup_1")
    first = client.post(f"/v1/sessions/{sid}/steps", json={**steps[0], "seq": 1})
    assert first.status_code == 200, first.text
    # the same request spelled differently (an action as {name, args}) is the same request
    again = client.post(f"/v1/sessions/{sid}/steps", json={
        **steps[0], "action": {"name": "navigate_to_obj", "args": ["cup_1"]}, "seq": 1})
    assert again.status_code == 200 and again.json() == first.json()  # latency_ms included
    assert len(_events(client, sid)) == 1
    second = client.post(f"/v1/sessions/{sid}/steps", json={**steps[1], "seq": 2})
    assert second.status_code == 200 and second.json()["step"] == 2
    obs = client.post(f"/v1/sessions/{sid}/observations",
                      json={"observation": steps[1]["observation"], "seq": 3})
    assert obs.status_code == 200
    assert client.post(f"/v1/sessions/{sid}/observations", json={
        "observation": steps[1]["observation"], "seq": 3}).json() == obs.json()
    # an old seq, its own body: still the stored answer, however late the retry
    assert client.post(f"/v1/sessions/{sid}/steps",
                       json={**steps[0], "seq": 1}).json() == first.json()
    assert [e["seq"] for e in _events(client, sid)] == [1, 2, 3]


@pytest.mark.parametrize("change", ["body", "kind", "ahead"])
def test_a_mismatching_seq_is_409_and_changes_nothing(client: TestClient, change: str) -> None:
    sid, steps = _session(client, f"cup_{change}")
    assert client.post(f"/v1/sessions/{sid}/steps", json={**steps[0], "seq": 1}).status_code \
        == 200
    if change == "body":
        path, body = "steps", {**steps[0], "action_success": False, "seq": 1}
    elif change == "kind":
        path, body = "observations", {"observation": steps[0]["observation"], "seq": 1}
    else:
        path, body = "steps", {**steps[1], "seq": 3}
    r = client.post(f"/v1/sessions/{sid}/{path}", json=body)
    assert r.status_code == 409, r.text
    err = r.json()["error"]
    assert err["code"] == "seq_mismatch"
    assert err["details"] == {"session_id": sid, "seq": body["seq"], "current_seq": 1,
                              "expected_seq": 2, "step": 1}
    assert len(_events(client, sid)) == 1
    # the session goes on as if nothing happened
    r = client.post(f"/v1/sessions/{sid}/steps", json={**steps[1], "seq": 2})
    assert r.status_code == 200 and r.json()["step"] == 2 and not r.json()["deviated"]


@pytest.mark.parametrize("seq", [0, -1, "1", 1.0, True, 2**63])
def test_a_bad_seq_is_422(client: TestClient, seq: Any) -> None:
    sid, steps = _session(client, "cup_bad")
    r = client.post(f"/v1/sessions/{sid}/steps", json={**steps[0], "seq": seq})
    assert r.status_code == 422, r.text
    assert _events(client, sid) == []


class LoseAnswers(httpx.BaseTransport):
    """Delivers every request to the app, but the answer of the first ``lose`` POSTs to
    …/steps is lost on the way back (the robot sees a broken connection)."""

    def __init__(self, app: Any, lose: int) -> None:
        self.inner = InProcessTransport(app)
        self.lose, self.sent = lose, 0

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        response = self.inner.handle_request(request)
        if request.method == "POST" and request.url.path.endswith("/steps"):
            self.sent += 1
            if self.lose > 0:
                self.lose -= 1
                raise httpx.ReadError("connection reset by peer", request=request)
        return response

    def close(self) -> None:
        self.inner.close()


def test_the_client_resends_a_step_whose_answer_was_lost(tmp_path: Path) -> None:
    app = create_app(Settings(db=str(tmp_path / "lost.db")))
    transport = LoseAnswers(app, lose=2)
    with RecoverClient(transport=transport, backoff_s=0.01) as client:
        session, steps = episode("cup_5")
        sid = client.create_session(session["task"], observation=session["observation"])["id"]
        verdicts = [client.step(sid, s["action"], observation=s["observation"],
                                action_success=True, sound=s.get("sound")) for s in steps]
        assert transport.sent == len(steps) + 2  # the first step was sent three times
        events = client.events(sid)
        assert [e["seq"] for e in events] == [1, 2, 3, 4]
        assert [e["verdict"] for e in events] == verdicts
        assert verdicts[-1]["done"]


def test_the_client_raises_conflict_when_the_session_moved_on(app: Any) -> None:
    with RecoverClient(app=app) as a, RecoverClient(app=app) as b:
        session, steps = episode("cup_6")
        sid = a.create_session(session["task"], observation=session["observation"])["id"]
        a.step(sid, steps[0]["action"], observation=steps[0]["observation"])
        # b did not create it: it reads the session's seq first, then goes on from there
        assert b.step(sid, steps[1]["action"], observation=steps[1]["observation"])["step"] == 2
        with pytest.raises(Conflict) as info:  # a's idea of the session is one step old
            a.step(sid, steps[2]["action"], observation=steps[2]["observation"])
        assert info.value.code == "seq_mismatch" and info.value.details["current_seq"] == 2
        # after the conflict it reads the session again
        assert a.step(sid, steps[2]["action"], observation=steps[2]["observation"])["step"] == 3
        assert len(a.events(sid)) == 3


def test_the_client_waits_out_503_with_retry_after() -> None:
    calls: list[float] = []

    def handler(request: httpx.Request) -> httpx.Response:
        import time

        calls.append(time.monotonic())
        if len(calls) < 3:
            return httpx.Response(503, headers={"Retry-After": "0"},
                                  json={"error": {"code": "busy", "message": "busy"}})
        return httpx.Response(200, json={"status": "ok"})

    with RecoverClient("http://x", transport=httpx.MockTransport(handler),
                       backoff_s=0.01) as client:
        assert client.healthz() == {"status": "ok"}
    assert len(calls) == 3

    calls.clear()
    with RecoverClient("http://x", transport=httpx.MockTransport(
            lambda r: httpx.Response(503, json={"error": {"code": "busy", "message": "b"}})),
            retries=2, backoff_s=0.0) as client:
        from recover_client.client import ServiceUnavailable

        with pytest.raises(ServiceUnavailable):
            client.healthz()


def test_creating_a_session_is_not_resent_after_it_may_have_arrived() -> None:
    sent: list[str] = []

    def handler(request: httpx.Request) -> httpx.Response:
        sent.append(request.url.host)
        if request.url.host == "a":
            raise httpx.ReadError("reset", request=request)
        return httpx.Response(201, json={"id": "s1"})

    from recover_client.client import TransportError

    with RecoverClient(["http://a", "http://b"], transport=httpx.MockTransport(handler),
                       backoff_s=0.0) as client:
        with pytest.raises(TransportError):  # it may exist on a: never create it twice
            client.create_session({"name": "t", "plan": []})
        assert sent == ["a"]

    def refuse(request: httpx.Request) -> httpx.Response:
        sent.append(request.url.host)
        if request.url.host == "a":
            raise httpx.ConnectError("refused", request=request)
        return httpx.Response(201, json={"id": "s1"})

    sent.clear()
    with RecoverClient(["http://a", "http://b"], transport=httpx.MockTransport(refuse),
                       backoff_s=0.0) as client:
        assert client.create_session({"name": "t", "plan": []})["id"] == "s1"
        assert sent == ["a", "b"] and client.base_url == "http://b"
