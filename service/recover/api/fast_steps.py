"""The hot routes, ``POST /v1/sessions/{id}/steps``, ``…/observations`` and
``POST /v1/sessions``, on a short path.

Why: a robot posts a step after every action and starts a session for every task, so these
routes carry nearly all the traffic, and FastAPI's per-request machinery (its router, the
dependency solver, the body/response field wrappers) cost about as much CPU as the route's
own Python work (docs/PERFORMANCE.md, "Round 4"). This module answers the *ordinary*
request itself and hands every other one to the FastAPI route unchanged:

* the short path takes a request only when nothing about it is unusual: the service is up,
  the body is ``application/json`` and parses to an object that the route's pydantic model
  accepts, the session id is within the route's length limit, and the API key (when one is
  set) is offered and right;
* anything else — a validation error, a missing key, another content type, bad JSON, a
  ``root_path`` — goes on to FastAPI with the body replayed, so every such answer is the
  one FastAPI gives, byte for byte;
* the answer is validated against the same response model (``VerdictOut``, ``SessionOut``)
  and serialised
  by pydantic's core exactly as FastAPI does (``by_alias``, nothing excluded); exceptions of
  the session service propagate to the app's error handlers like the route's do.

``tests/api/test_fast_steps.py`` checks that answers, errors and the log are identical with
and without it; ``RECOVER_STEP_FAST_PATH=false`` turns it off (for that comparison, and for
benchmarks: ``bench/http_bench.py``).

The OpenAPI document and ``/docs`` describe the FastAPI routes, which also serve the
requests the short path declines: one contract, two ways through.
"""

from __future__ import annotations

import hmac
import json
import re
from typing import Any

from pydantic import BaseModel, TypeAdapter, ValidationError
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.types import ASGIApp, Receive, Scope, Send

from recover.api.middleware import replay_body
from recover.api.schemas import ObservationStepIn, SessionIn, SessionOut, StepIn, VerdictOut

__all__ = ["FastSteps"]

#: The session id's length limit of the FastAPI routes (recover.api.deps.SessionId).
MAX_SESSION_ID = 200

_VERDICT: TypeAdapter[VerdictOut] = TypeAdapter(VerdictOut)
_SESSION: TypeAdapter[SessionOut] = TypeAdapter(SessionOut)


def _is_json(content_type: bytes | None) -> bool:
    """``application/json`` with any parameters (``; charset=utf-8``), nothing else: other
    types (``+json`` suffixes included) are the FastAPI route's to judge."""
    if content_type is None:
        return False
    media = content_type.split(b";", 1)[0].strip().lower()
    return media == b"application/json"


def _offered_keys(headers: list[tuple[bytes, bytes]]) -> list[bytes]:
    """The API keys a request offers (``Authorization: Bearer KEY``, ``X-API-Key: KEY``)."""
    keys: list[bytes] = []
    for name, value in headers:
        if name == b"authorization":
            scheme, _, credentials = value.partition(b" ")
            if scheme.lower() == b"bearer" and credentials.strip():
                keys.append(credentials.strip())
        elif name == b"x-api-key" and value:
            keys.append(value)
    return keys


#: The paths of the short path: the session id (none when a session is created), and
#: which route.
_PATH = re.compile(r"^/v1/sessions(?:/([^/]+)/(steps|observations))?$")
#: Route → (body model, session service method, response model's adapter, status).
_ROUTES: dict[str | None, tuple[type[BaseModel], str, TypeAdapter[Any], int]] = {
    "steps": (StepIn, "step", _VERDICT, 200),
    "observations": (ObservationStepIn, "observe", _VERDICT, 200),
    None: (SessionIn, "create", _SESSION, 201)}


class FastSteps:
    """ASGI middleware in front of FastAPI's router: the short path (module docstring).

    It sits inside the body size limit and timeout (the body arrives buffered and bounded)
    and outside FastAPI's exception middleware, so it maps the session service's exceptions
    with the app's own handler table (``app.exception_handlers``, nearest class in the
    exception's MRO first), as Starlette does.
    """

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if (scope["type"] != "http" or scope.get("method") != "POST"
                or scope.get("root_path")):
            await self.app(scope, receive, send)
            return
        match = _PATH.match(scope.get("path", ""))
        if match is None:
            await self.app(scope, receive, send)
            return
        chunks: list[bytes] = []
        while True:  # already buffered and bounded by BodySizeLimit: one message
            message = await receive()
            if message["type"] != "http.request":
                return  # the client went away
            chunks.append(message.get("body", b""))
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        session_id, route = match.group(1), match.group(2)
        model, method, out, status = _ROUTES[route]
        ready = self._accept(scope, session_id or "", model, body)
        if ready is None:
            await self.app(scope, replay_body(body, receive), send)
            return
        service, parsed = ready
        args = (parsed,) if session_id is None else (session_id, parsed)
        try:
            result = await run_in_threadpool(getattr(service, method), *args)
            content = out.dump_json(out.validate_python(result), by_alias=True)
        except Exception as exc:
            handler = _handler(scope.get("app"), exc)
            if handler is None:
                raise
            response = await handler(Request(scope), exc)
            await response(scope, receive, send)
            return
        await send({"type": "http.response.start", "status": status, "headers": [
            (b"content-length", str(len(content)).encode()),
            (b"content-type", b"application/json")]})
        await send({"type": "http.response.body", "body": content})

    @staticmethod
    def _accept(scope: Scope, session_id: str, model: type[BaseModel],
                body: bytes) -> tuple[Any, BaseModel] | None:
        """(service, validated body) when the short path may answer, else None."""
        state = getattr(scope.get("app"), "state", None)
        service = getattr(state, "service", None)
        settings = getattr(state, "settings", None)
        if service is None or settings is None or not settings.step_fast_path:
            return None
        if len(session_id) > MAX_SESSION_ID:
            return None
        headers: list[tuple[bytes, bytes]] = scope.get("headers", [])
        content_type = next((v for n, v in headers if n == b"content-type"), None)
        if not _is_json(content_type):
            return None
        expected = settings.api_key_value()
        if expected is not None:
            key = expected.encode()
            # compare_digest: the time to reject must not tell how much of a guess was right
            if not any(hmac.compare_digest(k, key) for k in _offered_keys(headers)):
                return None
        try:
            data = json.loads(body)
        except (ValueError, RecursionError):
            return None
        if not isinstance(data, dict):
            return None
        try:
            parsed = model.model_validate(data)
        except (ValidationError, RecursionError):
            return None
        return service, parsed


def _handler(app: Any, exc: Exception) -> Any:
    """The app's exception handler for ``exc``: the nearest class in its MRO."""
    handlers = getattr(app, "exception_handlers", None) or {}
    for cls in type(exc).__mro__:
        if cls in handlers:
            return handlers[cls]
    return None
