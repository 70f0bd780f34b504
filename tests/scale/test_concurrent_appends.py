"""Two processes appending to one session at once, on one SQLite file and on PostgreSQL.

Each `recover serve` has its own Prolog and its own per-session locks: nothing but the store's
sequence check stands between two of them judging the same session at the same moment. What
must hold (issue #14): every accepted request is in the log exactly once, every answer a
client got is the verdict logged for it, no step is lost or judged twice, and a request
carrying ``seq`` is answered idempotently even when its retry races the original.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import httpx
import pytest
from http_bench import episode
from scale_support import Serve, logged

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _fire(calls: list[Callable[[], httpx.Response]]) -> list[httpx.Response]:
    """Run every call in its own thread, released at the same moment."""
    barrier = threading.Barrier(len(calls))
    out: list[httpx.Response | BaseException] = [RuntimeError("not run")] * len(calls)

    def run(i: int) -> None:
        barrier.wait()
        try:
            out[i] = calls[i]()
        except BaseException as exc:  # noqa: BLE001 - reported below, with the others
            out[i] = exc

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(calls))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    errors = [o for o in out if isinstance(o, BaseException)]
    assert not errors, errors
    return [o for o in out if isinstance(o, httpx.Response)]


def _post(url: str, path: str, body: dict[str, Any]) -> Callable[[], httpx.Response]:
    return lambda: httpx.post(url + path, json=body, timeout=120)


def _create(url: str, cup: str) -> tuple[str, list[dict[str, Any]]]:
    session, steps = episode(cup)
    r = httpx.post(url + "/v1/sessions", json=session, timeout=60)
    assert r.status_code == 201, r.text
    return r.json()["id"], steps


def _strip(verdict: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in verdict.items() if k != "latency_ms"}


def test_concurrent_requests_without_seq_are_each_logged_once(pair: list[Serve]) -> None:
    """12 observations of one session, from both processes at once: all accepted (a loser
    of the append race catches up and is judged again), 12 events, each answer logged.

    All 12 must be accepted, not merely answered: a request in one process loses a round
    only to an append of the other process (a process's own requests wait for its lock),
    so 6 requests on the other side make at most 6 lost rounds, under the service's
    APPEND_ATTEMPTS (8); past it a request would get 503 ``contended``."""
    a, b = pair
    sid, steps = _create(a.url, "cup_1")
    obs = steps[0]["observation"]
    calls = [_post((a, b)[i % 2].url, f"/v1/sessions/{sid}/observations",
                   {"observation": obs}) for i in range(12)]
    answers = _fire(calls)
    assert [r.status_code for r in answers] == [200] * 12, [r.text[:300] for r in answers]
    events = logged(b.url, sid)
    assert [e["seq"] for e in events] == list(range(1, 13))
    logged_verdicts = [e["verdict"] for e in events]
    for r in answers:  # each answer is exactly one logged verdict (the event ids differ)
        assert logged_verdicts.count(r.json()) == 1, r.json()


def test_the_same_seq_from_both_processes_is_judged_once(pair: list[Serve]) -> None:
    """Every step of an episode sent with its seq to both processes at the same moment (a
    retry racing its original): one event per seq, both answers the logged one."""
    a, b = pair
    sid, steps = _create(b.url, "cup_2")
    for seq, body in enumerate(steps, start=1):
        body = {**body, "seq": seq}
        answers = _fire([_post(s.url, f"/v1/sessions/{sid}/steps", body) for s in (a, b)])
        assert [r.status_code for r in answers] == [200, 200], [r.text[:300] for r in answers]
        assert _strip(answers[0].json()) == _strip(answers[1].json())
    events = logged(a.url, sid)
    assert [e["seq"] for e in events] == [1, 2, 3, 4]
    assert [e["verdict"]["step"] for e in events] == [1, 2, 3, 4]
    assert events[-1]["verdict"]["done"] is True
    assert all(e["verdict"]["status"] == "success" for e in events)


def test_different_requests_at_one_seq_one_wins(pair: list[Serve]) -> None:
    """Two different steps claiming the same seq at once: one is judged, the other is 409
    seq_mismatch with the current seq and step; the log has the winner only."""
    a, b = pair
    sid, steps = _create(a.url, "cup_3")
    first = {**steps[0], "seq": 1}
    other = {**steps[0], "action_success": False, "seq": 1}
    answers = _fire([_post(a.url, f"/v1/sessions/{sid}/steps", first),
                     _post(b.url, f"/v1/sessions/{sid}/steps", other)])
    codes = sorted(r.status_code for r in answers)
    assert codes == [200, 409], [r.text[:300] for r in answers]
    won = next(r for r in answers if r.status_code == 200).json()
    lost = next(r for r in answers if r.status_code == 409).json()["error"]
    assert lost["code"] == "seq_mismatch"
    assert lost["details"]["current_seq"] == 1 and lost["details"]["expected_seq"] == 2
    assert lost["details"]["step"] == 1
    events = logged(b.url, sid)
    assert len(events) == 1 and events[0]["verdict"] == won


def test_a_process_behind_the_log_catches_up(pair: list[Serve]) -> None:
    """Steps alternate between the processes: each one's Prolog copy is one event behind
    at every request and catches up from the log; the verdicts are a single server's."""
    a, b = pair
    sid, steps = _create(a.url, "cup_4")
    verdicts = []
    for i, body in enumerate(steps):
        r = httpx.post((a, b)[i % 2].url + f"/v1/sessions/{sid}/steps", json=body, timeout=60)
        assert r.status_code == 200, r.text
        verdicts.append(r.json())
    assert [v["status"] for v in verdicts] == ["success"] * 4
    assert [v["deviated"] for v in verdicts] == [False] * 4
    assert verdicts[-1]["done"] is True and verdicts[-1]["next_action"] is None
    assert [e["verdict"] for e in logged(b.url, sid)] == verdicts
