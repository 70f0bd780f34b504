"""ASGI middleware: the request body size limit (413 before anything parses the body), the
body upload timeout (408), and when FastAPI's own OpenTelemetry wrapper runs
(:func:`native_telemetry`).

Pure ASGI rather than ``BaseHTTPMiddleware`` so that it costs one buffer copy, works for
chunked uploads without a Content-Length, and never lets an oversized body reach
FastAPI's JSON decoder.
"""

from __future__ import annotations

import asyncio
import json
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from recover.api.errors import error_body


async def _send_error(send: Send, status: int, code: str, message: str,
                      details: dict[str, Any] | None = None) -> None:
    body = json.dumps(error_body(code, message, details)).encode()
    await send({"type": "http.response.start", "status": status, "headers": [
        (b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
        (b"connection", b"close")]})
    await send({"type": "http.response.body", "body": body})


class BodySizeLimit:
    """Reject request bodies larger than ``max_bytes`` with 413 ``payload_too_large``."""

    def __init__(self, app: ASGIApp, *, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        details = {"max_bytes": self.max_bytes}
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    length = int(value)
                except ValueError:
                    await _send_error(send, 400, "bad_request", "invalid Content-Length")
                    return
                if length > self.max_bytes:
                    await _send_error(send, 413, "payload_too_large",
                                      f"request body larger than {self.max_bytes} bytes", details)
                    return
        # Buffer the body (bounded) so that a chunked upload is also cut at the limit.
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await _send_error(send, 413, "payload_too_large",
                                  f"request body larger than {self.max_bytes} bytes", details)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        await self.app(scope, replay_body(b"".join(chunks), receive), send)


def replay_body(body: bytes, receive: Receive) -> Receive:
    """A ``receive`` that gives the buffered ``body`` once, then the client's messages (a
    disconnect): for an app behind a middleware that has read the body already."""
    replayed = False

    async def replay() -> Message:
        nonlocal replayed
        if not replayed:
            replayed = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return replay


class _BodyTimedOut(Exception):
    """The client did not finish sending its body in time."""


async def _receive_by(receive: Receive, deadline: float) -> Message:
    """``await receive()``, or :class:`TimeoutError` at loop time ``deadline``.

    ``asyncio.timeout_at`` arms one timer on the current task. ``asyncio.wait_for``
    (Python 3.11) wraps every receive in a new task, scheduled by the event loop: half
    of this middleware's cost per request (0.02–0.03 ms here, docs/PERFORMANCE.md).
    """
    async with asyncio.timeout_at(deadline):
        return await receive()


class BodyTimeout:
    """408 ``request_timeout`` when a request body is not fully received within ``seconds``.

    A client that announces a body and then trickles it (or stops) would otherwise hold a
    connection and a buffer for as long as it likes. Pure ASGI: the clock starts at the
    first read of the body and covers all of it; what comes after the body (the
    disconnect notice) is passed through untimed.
    """

    def __init__(self, app: Any, *, seconds: float) -> None:
        self.app = app
        self.seconds = seconds

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        loop = asyncio.get_running_loop()
        deadline: float | None = None
        finished = False
        started = False

        async def timed_receive() -> Any:
            nonlocal deadline, finished
            if finished:
                return await receive()
            if deadline is None:
                deadline = loop.time() + self.seconds
            try:
                message = await _receive_by(receive, deadline)
            except TimeoutError:
                raise _BodyTimedOut() from None
            if message.get("type") != "http.request" or not message.get("more_body", False):
                finished = True
            return message

        async def tracked_send(message: Any) -> None:
            nonlocal started
            if message.get("type") == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, timed_receive, tracked_send)
        except _BodyTimedOut:
            if started:
                raise
            await _send_error(send, 408, "request_timeout",
                              f"the request body was not received within {self.seconds:g} s",
                              {"body_timeout_s": self.seconds})


# ----------------------------------------------------------------------------- telemetry
#: The OpenTelemetry API's own stand-ins, which export nothing: the global providers until
#: an SDK or a vendor sets real ones. (By class name: the logs API moved from
#: ``opentelemetry._logs`` to ``opentelemetry.logs``, and FastAPI 0.163 recognises only the
#: old module's proxy, so it counts the new one as configured.)
_PLACEHOLDER_PROVIDERS = frozenset({
    "ProxyTracerProvider", "NoOpTracerProvider", "_ProxyMeterProvider", "NoOpMeterProvider",
    "ProxyLoggerProvider", "NoOpLoggerProvider",
})


_otel_apis: tuple[Any, ...] = ()


def _global_providers() -> tuple[Any, ...]:
    """The global tracer, meter and logger providers (ImportError without the API)."""
    global _otel_apis
    if not _otel_apis:
        from opentelemetry import metrics, trace

        try:
            from opentelemetry import logs
        except ImportError:  # an opentelemetry-api before the logs API moved
            from opentelemetry import _logs as logs  # type: ignore[no-redef]
        _otel_apis = (trace, metrics, logs)
    trace, metrics, logs = _otel_apis
    return (trace.get_tracer_provider(), metrics.get_meter_provider(),
            logs.get_logger_provider())


def _no_telemetry_exporter(scope: Scope) -> bool:
    """True while every global OpenTelemetry provider is a placeholder: then FastAPI's
    telemetry would only build request records nobody receives (~0.04 ms a request)."""
    return all(type(p).__name__ in _PLACEHOLDER_PROVIDERS
               and type(p).__module__.startswith("opentelemetry.")
               for p in _global_providers())


def native_telemetry() -> dict[str, Any]:
    """Keyword arguments for ``FastAPI(...)``: its native OpenTelemetry wrapper skips a
    request while no provider is configured, and works as before once one is (checked
    per request, so a provider set after start-up is honoured).

    Empty (FastAPI's defaults) when this FastAPI or the OpenTelemetry API lacks it.
    """
    import inspect

    from fastapi import FastAPI

    if "telemetry" not in inspect.signature(FastAPI.__init__).parameters:
        return {}
    try:
        _global_providers()
    except ImportError:
        return {}
    return {"telemetry": {"exclude": _no_telemetry_exporter}}
