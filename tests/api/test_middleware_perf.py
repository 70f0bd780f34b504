"""The per-request cuts of issue #14 change no behaviour: the body timeout still cuts a
trickle and passes a body sent in pieces, metric numbers are those of ``labels()``, and
FastAPI's OpenTelemetry wrapper is skipped only while no provider is configured."""

from __future__ import annotations

import asyncio
import time
from typing import Any

import pytest

from recover.api import middleware
from recover.api.metrics import Metrics
from recover.api.middleware import BodyTimeout


def _run_body_timeout(chunks: list[tuple[float, bytes, bool]], seconds: float
                      ) -> tuple[list[bytes], list[dict[str, Any]]]:
    got: list[bytes] = []
    sent: list[dict[str, Any]] = []

    async def app(scope: Any, receive: Any, send: Any) -> None:
        while True:
            message = await receive()
            got.append(message.get("body", b""))
            if not message.get("more_body"):
                break
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b"ok"})

    pieces = list(chunks)

    async def receive() -> dict[str, Any]:
        delay, body, more = pieces.pop(0)
        await asyncio.sleep(delay)
        return {"type": "http.request", "body": body, "more_body": more}

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    asyncio.run(BodyTimeout(app, seconds=seconds)({"type": "http"}, receive, send))
    return got, sent


def test_a_body_in_pieces_within_the_limit_reaches_the_app_whole() -> None:
    got, sent = _run_body_timeout([(0.01, b'{"a"', True), (0.02, b": 1}", False)], 2.0)
    assert b"".join(got) == b'{"a": 1}' and sent[0]["status"] == 200


def test_the_limit_covers_the_whole_body_not_each_piece() -> None:
    t0 = time.perf_counter()
    got, sent = _run_body_timeout([(0.1, b"x", True)] * 10 + [(0.0, b"", False)], 0.35)
    assert sent[0]["status"] == 408 and 0.3 < time.perf_counter() - t0 < 2.0
    # each piece came well within 0.35 s, yet the body as a whole did not: cut after ~3
    assert 1 <= len(got) <= 4


def test_cached_metric_children_count_like_labels() -> None:
    m = Metrics()
    for _ in range(3):
        m.verdict("step", [], None, None, 0.002)
    m.verdict("observation", [], None, None, 0.001)
    text = m.render().decode()
    assert 'recover_steps_total{kind="step"} 3.0' in text
    assert 'recover_steps_total{kind="observation"} 1.0' in text
    assert 'recover_verdicts_total{status="success"} 4.0' in text
    assert 'status="failure"' not in text  # a child appears once used, as before
    m.verdict("step", [{"class": "DroppingObjFailure"}], None, None, 0.003)
    text = m.render().decode()
    assert 'recover_verdicts_total{status="failure"} 1.0' in text
    assert 'recover_step_latency_seconds_count{kind="step"} 4.0' in text


def test_telemetry_is_skipped_only_while_every_provider_is_a_placeholder(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from opentelemetry import trace

    assert middleware.native_telemetry()["telemetry"]["exclude"] is \
        middleware._no_telemetry_exporter
    assert middleware._no_telemetry_exporter({}) is True  # nothing configured here

    class LabTracerProvider(trace.NoOpTracerProvider):
        """A provider someone configured (an SDK's, a vendor's)."""

    monkeypatch.setattr(trace, "get_tracer_provider", lambda: LabTracerProvider())
    assert middleware._no_telemetry_exporter({}) is False


def test_requests_work_with_and_without_a_provider(monkeypatch: pytest.MonkeyPatch,
                                                   tmp_path: Any) -> None:
    from fastapi.testclient import TestClient
    from opentelemetry import trace

    from api_support import make_settings
    from recover.api.app import create_app

    with TestClient(create_app(make_settings(tmp_path))) as c:
        assert c.get("/healthz").status_code == 200

        class LabTracerProvider(trace.NoOpTracerProvider):
            pass

        monkeypatch.setattr(trace, "get_tracer_provider", lambda: LabTracerProvider())
        assert c.get("/healthz").status_code == 200
        assert c.get("/v1/ontology/failures").status_code == 200
