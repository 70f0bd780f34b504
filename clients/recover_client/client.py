"""A typed, synchronous HTTP client for the RECOVER service (every endpoint of DESIGN.md §5).

Usage::

    from recover_client import RecoverClient

    with RecoverClient("http://127.0.0.1:8000", api_key=None) as client:
        session = client.create_session({"name": "...", "plan": [...]}, observation=obs)
        verdict = client.step(session["id"], "pick_up(mug_1)", observation=obs2)

**Retries and failover.** Every step and observation carries ``seq``, the number it expects
to get in the session's event log (the client knows it from the session it created and the
answers it got, or reads it from the session once). That makes resending it safe: the server
answers a request it already logged with the stored answer. So the client resends a step on
a broken connection, on 502/504 (a proxy that lost its replica) and on 503 (after the
``Retry-After`` the server asked for), a bounded number of times with exponential backoff.
Given several base URLs (``RecoverClient(["http://a:8000", "http://b:8000"])``) it moves to
the next one when one cannot be reached. A request that is not idempotent (creating or
deleting a session) is resent only when it surely did not arrive (the connection was never
made) or was refused with 503.

Answers are plain dicts described by the ``TypedDict``s below (what the JSON is, with no
second model layer to keep in step with the server). Errors are exceptions:

``RecoverError``
    ├── ``TransportError``            the server could not be reached / the connection broke
    └── ``APIError(status, code, message, details)``  the server answered 4xx/5xx
          ├── ``BadRequest`` (400)    ├── ``Unauthorized`` (401)   ├── ``NotFound`` (404)
          ├── ``Conflict`` (409)      ├── ``PayloadTooLarge`` (413)
          ├── ``ValidationFailed`` (422)
          └── ``ServerError`` (5xx) ── ``ServiceUnavailable`` (503)

**In-process mode** (``RecoverClient(app=create_app(...))``): the requests still go through
the full HTTP stack of the app (routing, validation, middleware, error bodies) but without a
socket. httpx's own ``ASGITransport`` is async-only, so a sync ``httpx.Client`` cannot use it
directly; :class:`InProcessTransport` is the small bridge: a private event loop in a
background thread (an anyio blocking portal) runs ``httpx.ASGITransport`` for each request,
and the app's lifespan (knowledge base, store) is entered with the client and left on
``close()``. This is how ``recover run`` works without ``--url``. (``fastapi.testclient``
would also do, but it is built on another HTTP library and would not raise httpx's types.)
"""

from __future__ import annotations

import email.utils
import os
import random
import threading
import time
import weakref
from collections.abc import Mapping, Sequence
from types import TracebackType
from typing import Any, TypedDict

import anyio.from_thread
import httpx

__all__ = [
    "APIError",
    "ActionLike",
    "InProcessTransport",
    "BadRequest",
    "Conflict",
    "NotFound",
    "PayloadTooLarge",
    "RecoverClient",
    "RecoverError",
    "ServerError",
    "ServiceUnavailable",
    "TransportError",
    "Unauthorized",
    "ValidationFailed",
]

DEFAULT_URL = "http://127.0.0.1:8000"


# ---------------------------------------------------------------------------- errors
class RecoverError(Exception):
    """Base of every error raised by this client."""


class TransportError(RecoverError):
    """The request did not get an HTTP answer (connection refused, reset, timed out)."""


class APIError(RecoverError):
    """The service answered with an error body ``{"error": {code, message, details}}``."""

    def __init__(self, status: int, code: str, message: str,
                 details: Mapping[str, Any] | None = None) -> None:
        super().__init__(f"{status} {code}: {message}")
        self.status = status
        self.code = code
        self.message = message
        self.details: dict[str, Any] = dict(details or {})


class BadRequest(APIError):
    """400: the body is not JSON, or a header is malformed."""


class Unauthorized(APIError):
    """401: the server requires an API key (``RECOVER_API_KEY``) and got none or another."""


class NotFound(APIError):
    """404: no such session, ontology class, or route."""


class Conflict(APIError):
    """409: the session changed under the request (retry after reading it)."""


class PayloadTooLarge(APIError):
    """413: the request body exceeds the server's ``RECOVER_MAX_BODY_BYTES``."""


class ValidationFailed(APIError):
    """422: the request is well-formed JSON but wrong (``details`` names the field and, for
    vocabulary, the accepted values)."""


class ServerError(APIError):
    """5xx: a problem on the server's side."""


class ServiceUnavailable(ServerError):
    """503: the knowledge base is starting, unavailable or timed out; retry later."""


_BY_STATUS: dict[int, type[APIError]] = {
    400: BadRequest, 401: Unauthorized, 404: NotFound, 409: Conflict, 413: PayloadTooLarge,
    422: ValidationFailed, 503: ServiceUnavailable,
}


def _raise_for(response: httpx.Response) -> None:
    if response.status_code < 400:
        return
    code, message = f"http_{response.status_code}", response.reason_phrase
    details: dict[str, Any] = {}
    try:
        err = response.json().get("error", {})
        code = str(err.get("code", code))
        message = str(err.get("message", message))
        details = err.get("details") or {}
    except (ValueError, AttributeError):
        message = response.text[:500] or message
    cls = _BY_STATUS.get(response.status_code)
    if cls is None:
        cls = ServerError if response.status_code >= 500 else APIError
    raise cls(response.status_code, code, message, details)


# ---------------------------------------------------------------------------- types
# The JSON of the server's response models (recover.api.schemas), key for key:
# tests/api/test_client_types.py fails when one side gains or loses a field.
class Action(TypedDict):
    name: str
    args: list[str]
    text: str


ActionLike = str | Mapping[str, Any]
"""``"put_in(mug_1, sinkbasin_1)"`` or ``{"name": "put_in", "args": [...]}`` (or an Action)."""


Failure = TypedDict(
    "Failure",
    {"class": str, "categories": list[str], "explanation": str, "evidence": Any,
     "step": int | None, "depth": int | None},
)
"""``depth``: 1 for a failure of the task plan, 2+ during a recovery (None in plan checks)."""


class LLMUsage(TypedDict):
    calls: int
    tokens: int
    cost_usd: float


class Recovery(TypedDict, total=False):
    strategy: str | None
    instruction: str | None
    plan: list[Action]
    source: str
    validated: bool
    reason: str | None
    substitutions: dict[str, str]
    llm: LLMUsage
    rounds: list[dict[str, Any]]
    adopted: bool


class PlanCheck(TypedDict, total=False):
    failures: list[Failure]
    repaired_plan: list[Action] | None
    recovery: Recovery | None
    adopted: bool
    checked: bool


class Session(TypedDict, total=False):
    id: str
    task: dict[str, Any]
    mode: str
    humans: list[dict[str, Any]]
    plan: list[Action]
    next_action: Action | None
    remaining_plan: list[Action]
    plan_check: PlanCheck
    created_at: float
    created_at_iso: str


class SessionDetail(Session, total=False):
    done: bool
    steps: int
    timeline: list[dict[str, Any]]
    recoveries: list[Recovery]
    cost: dict[str, Any]
    updated_at: float
    updated_at_iso: str


class Verdict(TypedDict, total=False):
    session_id: str
    event: str
    step: int
    status: str
    failures: list[Failure]
    recovery: Recovery | None
    next_action: Action | None
    remaining_plan: list[Action]
    done: bool
    deviated: bool
    explanation: str | None
    recovery_depth: int
    bindings: dict[str, str]
    latency_ms: float


def action_payload(action: ActionLike) -> str | dict[str, Any]:
    """The JSON to send for an action (a returned ``{name, args, text}`` is sent as-is)."""
    if isinstance(action, str):
        return action
    return {"name": action["name"], "args": list(action.get("args", []))}


# ---------------------------------------------------------------------------- transport
class InProcessTransport(httpx.BaseTransport):
    """A sync httpx transport that runs an ASGI app in this process (see the module doc).

    The app's lifespan starts here and ends in :meth:`close`, like a server's would; it is
    found as ``app.router.lifespan_context`` (FastAPI/Starlette apps); other ASGI apps run
    without one.
    """

    def __init__(self, app: Any) -> None:
        self._portal_cm: Any = anyio.from_thread.start_blocking_portal()
        # The portal's event-loop thread is not a daemon: a client that is never closed
        # (no ``with``, no ``close()``) would keep the interpreter waiting for it forever
        # at exit. Close it — lifespan included, so the store is closed cleanly — when the
        # interpreter starts shutting down, before it joins the non-daemon threads.
        _close_at_exit(self)
        self._portal = self._portal_cm.__enter__()
        self._asgi = httpx.ASGITransport(app=app)
        self._lifespan: Any = None
        try:
            lifespan = getattr(getattr(app, "router", None), "lifespan_context", None)
            if lifespan is not None:
                self._lifespan = self._portal.wrap_async_context_manager(lifespan(app))
                self._lifespan.__enter__()
        except BaseException:
            self._portal_cm.__exit__(None, None, None)
            raise

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        body = request.read()

        async def call() -> tuple[int, list[tuple[bytes, bytes]], bytes]:
            inner = httpx.Request(request.method, request.url, headers=request.headers,
                                  content=body)
            response = await self._asgi.handle_async_request(inner)
            content = await response.aread()
            return response.status_code, response.headers.raw, content

        status, headers, content = self._portal.call(call)
        return httpx.Response(status, headers=headers, content=content, request=request)

    def close(self) -> None:
        _OPEN.discard(self)
        if self._portal_cm is None:
            return
        try:
            if self._lifespan is not None:
                self._lifespan.__exit__(None, None, None)
        finally:
            portal_cm, self._portal_cm = self._portal_cm, None
            portal_cm.__exit__(None, None, None)


# ---------------------------------------------------------------------------- client
_OPEN: weakref.WeakSet[InProcessTransport] = weakref.WeakSet()
_AT_EXIT_REGISTERED = False
_AT_EXIT_LOCK = threading.Lock()


def _close_open_transports() -> None:
    for transport in list(_OPEN):
        try:
            transport.close()
        except Exception:  # noqa: BLE001 - exiting anyway: never turn the exit into a traceback
            pass


def _close_at_exit(transport: InProcessTransport) -> None:
    """Close ``transport`` at interpreter exit if it is still open.

    ``threading._register_atexit`` (what ``concurrent.futures`` uses) runs before the
    interpreter joins non-daemon threads; plain ``atexit`` runs after, which is too late.
    """
    global _AT_EXIT_REGISTERED
    _OPEN.add(transport)
    with _AT_EXIT_LOCK:
        if _AT_EXIT_REGISTERED:
            return
        register = getattr(threading, "_register_atexit", None)
        if register is None:  # pragma: no cover - every CPython since 3.9 has it
            import atexit

            atexit.register(_close_open_transports)
        else:
            register(_close_open_transports)
        _AT_EXIT_REGISTERED = True


#: Statuses that a request may be resent after: 503 (the server refused it and changed
#: nothing), and for idempotent requests 502/504 (a proxy in front lost the replica).
_RETRY_ALWAYS = frozenset({503})
_RETRY_IDEMPOTENT = frozenset({502, 503, 504})

#: Transport errors after which the request surely never reached a server.
_NOT_SENT = (httpx.ConnectError, httpx.ConnectTimeout, httpx.PoolTimeout)


def _retry_after(response: httpx.Response) -> float | None:
    """``Retry-After`` in seconds (a number or an HTTP date), or None."""
    value = response.headers.get("Retry-After")
    if not value:
        return None
    try:
        return max(0.0, float(value))
    except ValueError:
        pass
    try:
        when = email.utils.parsedate_to_datetime(value)
    except (TypeError, ValueError):
        return None
    return max(0.0, when.timestamp() - time.time())


class RecoverClient:
    """Synchronous client for RECOVER servers (or one in-process app).

    ``base_url`` is one URL or a list of them (replicas of one service: the client uses the
    first and moves to the next when one cannot be reached); it defaults to
    ``$RECOVER_URL`` or ``http://127.0.0.1:8000``. ``app`` runs an ASGI app in-process
    instead (see the module docstring); ``api_key`` is sent as both ``Authorization:
    Bearer`` and ``X-API-Key``. ``retries`` bounds the resends of one request (see the
    module doc), waiting ``backoff_s`` × 2ⁿ (with jitter) or the server's ``Retry-After``,
    never more than ``max_wait_s`` at a time. ``track_seq=False`` sends no ``seq`` unless a
    call passes one (then a step is not resent after a broken connection). Use it as a
    context manager or call :meth:`close`.
    """

    def __init__(self, base_url: str | Sequence[str] | None = None, *, app: Any = None,
                 api_key: str | None = None, timeout: float = 60.0,
                 transport: httpx.BaseTransport | None = None, retries: int = 4,
                 backoff_s: float = 0.2, max_wait_s: float = 10.0,
                 track_seq: bool = True) -> None:
        headers = {"Accept": "application/json", "User-Agent": "recover-client"}
        if api_key:
            headers["Authorization"] = f"Bearer {api_key}"
            headers["X-API-Key"] = api_key
        if retries < 0 or backoff_s < 0 or max_wait_s < 0:
            raise ValueError("retries, backoff_s and max_wait_s must be 0 or more")
        if app is not None:
            if base_url is not None or transport is not None:
                raise ValueError("pass either base_url/transport or app, not both")
            transport = InProcessTransport(app)
            urls = ["http://recover.in-process"]
        elif base_url is None or isinstance(base_url, str):
            urls = [(base_url or os.environ.get("RECOVER_URL") or DEFAULT_URL)]
        else:
            urls = [str(u) for u in base_url]
            if not urls:
                raise ValueError("base_url: give at least one URL")
        self.base_urls: list[str] = [u.rstrip("/") for u in urls]
        self._current = 0
        self.retries, self.backoff_s, self.max_wait_s = retries, backoff_s, max_wait_s
        self.track_seq = track_seq
        self._seq: dict[str, int] = {}  # session id -> the last event seq known
        self._seq_lock = threading.Lock()
        self._http = httpx.Client(headers=headers, timeout=timeout, transport=transport)

    @property
    def base_url(self) -> str:
        """The URL requests go to now (the first of ``base_urls`` until it fails)."""
        return self.base_urls[self._current]

    # -- lifecycle --------------------------------------------------------------------------
    def close(self) -> None:
        """Close the connection pool (and stop the in-process app)."""
        self._http.close()

    def __enter__(self) -> RecoverClient:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- plumbing ---------------------------------------------------------------------------
    def _wait(self, attempt: int, server_says: float | None = None) -> None:
        backoff = self.backoff_s * (2 ** attempt) * random.uniform(0.5, 1.0)
        time.sleep(min(self.max_wait_s, max(backoff, server_says or 0.0)))

    def _request(self, method: str, path: str, *, json: Any = None,
                 params: Mapping[str, Any] | None = None,
                 idempotent: bool | None = None) -> httpx.Response:
        """Send one request, resending it as the module doc says (bounded).

        ``idempotent`` defaults to True for GET: a request that may be sent twice (a GET,
        a step with its ``seq``)."""
        if idempotent is None:
            idempotent = method == "GET"
        retry_statuses = _RETRY_IDEMPOTENT if idempotent else _RETRY_ALWAYS
        attempt = 0
        while True:
            url = self.base_urls[self._current] + path
            try:
                response = self._http.request(method, url, json=json, params=params)
            except httpx.TransportError as exc:
                resend = idempotent or isinstance(exc, _NOT_SENT)
                if not resend or attempt >= self.retries:
                    raise TransportError(
                        f"{method} {path}: {type(exc).__name__}: {exc}") from exc
                failed = self._current
                self._current = (self._current + 1) % len(self.base_urls)
                if self._current == 0 or failed == self._current:
                    self._wait(attempt)  # every URL tried once more: back off first
                attempt += 1
                continue
            if response.status_code in retry_statuses and attempt < self.retries:
                if response.status_code != 503 and len(self.base_urls) > 1:
                    self._current = (self._current + 1) % len(self.base_urls)
                self._wait(attempt, _retry_after(response))
                attempt += 1
                continue
            _raise_for(response)
            return response

    def _json(self, method: str, path: str, **kw: Any) -> Any:
        return self._request(method, path, **kw).json()

    @staticmethod
    def _sid(session_id: str) -> str:
        from urllib.parse import quote

        return quote(session_id, safe="")

    # -- seq ----------------------------------------------------------------------------------
    def _known_seq(self, session_id: str) -> int:
        """The last event seq of a session: remembered, else read from the session."""
        with self._seq_lock:
            known = self._seq.get(session_id)
        if known is None:
            self.get_session(session_id)  # remembers it
            with self._seq_lock:
                known = self._seq.get(session_id, 0)
        return known

    def _remember_seq(self, session_id: str, seq: int | None) -> None:
        with self._seq_lock:
            if seq is None:
                self._seq.pop(session_id, None)
            else:
                self._seq[session_id] = seq

    def _post_event(self, session_id: str, what: str, body: dict[str, Any],
                    seq: int | None) -> Verdict:
        """POST a step or an observation with its ``seq`` (resent safely, see the module
        doc); the next one is ``seq + 1`` once it is answered."""
        if seq is None and self.track_seq:
            seq = self._known_seq(session_id) + 1
        if seq is not None:
            body["seq"] = seq
        try:
            result: Verdict = self._json(
                "POST", f"/v1/sessions/{self._sid(session_id)}/{what}", json=body,
                idempotent=seq is not None)
        except Conflict:
            self._remember_seq(session_id, None)  # the session moved on: read it again
            raise
        except (TransportError, ServerError):
            self._remember_seq(session_id, None)  # logged or not: the server knows
            raise
        if seq is not None:
            self._remember_seq(session_id, seq)
        return result

    # -- health -------------------------------------------------------------------------------
    def healthz(self) -> dict[str, Any]:
        """GET /healthz (raises ServiceUnavailable when degraded)."""
        result: dict[str, Any] = self._json("GET", "/healthz")
        return result

    def metrics(self) -> str:
        """GET /metrics: the Prometheus text."""
        return self._request("GET", "/metrics").text

    def openapi(self) -> dict[str, Any]:
        """GET /openapi.json."""
        result: dict[str, Any] = self._json("GET", "/openapi.json")
        return result

    # -- sessions -------------------------------------------------------------------------
    def create_session(self, task: Mapping[str, Any], *,
                       humans: Sequence[Mapping[str, Any]] | None = None,
                       observation: Mapping[str, Any] | None = None,
                       mode: str | None = None) -> Session:
        """POST /v1/sessions. ``task`` has ``name``, ``plan`` and optional ``goal``/``success``
        (extra keys of a task file are ignored by the server)."""
        body: dict[str, Any] = {"task": dict(task)}
        if "plan" in body["task"]:
            body["task"]["plan"] = [action_payload(a) for a in body["task"]["plan"]]
        if humans:
            body["humans"] = [dict(h) for h in humans]
        if observation is not None:
            body["observation"] = dict(observation)
        if mode is not None:
            body["mode"] = mode
        result: Session = self._json("POST", "/v1/sessions", json=body)
        self._remember_seq(result["id"], 0)  # a new session's log is empty
        return result

    def list_sessions(self, *, limit: int = 50, offset: int = 0) -> dict[str, Any]:
        """GET /v1/sessions: ``{sessions, total, limit, offset}``."""
        result: dict[str, Any] = self._json("GET", "/v1/sessions",
                                            params={"limit": limit, "offset": offset})
        return result

    def get_session(self, session_id: str) -> SessionDetail:
        """GET /v1/sessions/{id}: task, plan, timeline, recoveries, cost."""
        result: SessionDetail = self._json("GET", f"/v1/sessions/{self._sid(session_id)}")
        timeline = result.get("timeline") or []
        self._remember_seq(session_id, max((int(e["seq"]) for e in timeline), default=0))
        return result

    def events(self, session_id: str) -> list[dict[str, Any]]:
        """GET /v1/sessions/{id}/events: the logged events with their verdicts."""
        data = self._json("GET", f"/v1/sessions/{self._sid(session_id)}/events")
        events: list[dict[str, Any]] = data["events"]
        return events

    def delete_session(self, session_id: str) -> None:
        """DELETE /v1/sessions/{id}."""
        self._request("DELETE", f"/v1/sessions/{self._sid(session_id)}")
        self._remember_seq(session_id, None)

    # -- steps ------------------------------------------------------------------------------
    def step(self, session_id: str, action: ActionLike, *, observation: Mapping[str, Any],
             action_success: bool | None = None, sound: str | None = None,
             seq: int | None = None) -> Verdict:
        """POST /v1/sessions/{id}/steps: the verdict on an executed action.

        ``seq`` (default: the next one this client knows of) makes a resend safe."""
        body: dict[str, Any] = {"action": action_payload(action),
                                "observation": dict(observation)}
        if action_success is not None:
            body["action_success"] = action_success
        if sound is not None:
            body["sound"] = sound
        return self._post_event(session_id, "steps", body, seq)

    def observe(self, session_id: str, observation: Mapping[str, Any], *,
                sound: str | None = None, seq: int | None = None) -> Verdict:
        """POST /v1/sessions/{id}/observations: a verdict without an action (``seq`` as
        for :meth:`step`)."""
        body: dict[str, Any] = {"observation": dict(observation)}
        if sound is not None:
            body["sound"] = sound
        return self._post_event(session_id, "observations", body, seq)

    # -- ontology -------------------------------------------------------------------------
    def failures(self) -> Any:
        """GET /v1/ontology/failures: the failure taxonomy with recovery strategies."""
        return self._json("GET", "/v1/ontology/failures")

    def class_info(self, name: str) -> Any:
        """GET /v1/ontology/classes/{name}."""
        return self._json("GET", f"/v1/ontology/classes/{self._sid(name)}")

    def sounds(self) -> Any:
        """GET /v1/ontology/sounds."""
        return self._json("GET", "/v1/ontology/sounds")

    def actions(self) -> list[dict[str, Any]]:
        """GET /v1/ontology/actions: each action with its preconditions and effects in words."""
        return list(self._json("GET", "/v1/ontology/actions")["actions"])

    def states(self) -> list[dict[str, Any]]:
        """GET /v1/ontology/states."""
        return list(self._json("GET", "/v1/ontology/states")["states"])

    def relations(self) -> list[dict[str, Any]]:
        """GET /v1/ontology/relations."""
        return list(self._json("GET", "/v1/ontology/relations")["relations"])
