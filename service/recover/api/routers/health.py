"""/healthz and /metrics (unauthenticated: probes and scrapers carry no key).

``/healthz`` is an *async* route on purpose: the sync routes run in FastAPI's thread pool,
and a probe that queued behind 40 waiting steps would report an overloaded server as dead
(it took 63 s under load). Here nothing waits for that pool or for the Prolog queue:

* the knowledge base is probed with a ``ping`` that jumps the Prolog queue; while a job runs
  within its time limit the engine counts as alive (it is making bounded progress), and a
  stopped or stuck worker is reported down;
* the store is probed for *writability* (a write rolled back, on a private thread), so a
  full disk or a read-only file is reported, not just "the file opens".

Either one down gives 503 with ``status: degraded``.

A probe that has not answered within ``FAST_ANSWER_S`` (a store write being fsynced, a
loaded machine) is not waited for when its previous result was a success younger than
``FRESH_FOR_S``: that success is reported and the probe finishes in the background,
updating it (a part that was down is always probed to the end). Only one probe of each kind
runs at a time, however many probes arrive.
"""

from __future__ import annotations

import asyncio
import logging
import os
from typing import Any

from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse

from recover.api import schemas
from recover.api.metrics import CONTENT_TYPE, Metrics
from recover.api.version import VERSION as version
from recover.kb import KnowledgeBase

router = APIRouter(tags=["health"])
log = logging.getLogger("recover.api")

#: The store probe waits at most this long (its lock wait is bounded at 1 s itself).
STORE_PROBE_TIMEOUT_S = 1.5
#: How long /healthz waits for a probe before it reports the previous (fresh) result.
FAST_ANSWER_S = 0.01
#: How old a previous probe result may be to stand in for a slow probe.
FRESH_FOR_S = 5.0


async def _bounded(state: Any, name: str, start: Any) -> bool:
    """The result of probe ``name``: awaited briefly, else the fresh previous one."""
    probes: dict[str, Any] = state.__dict__.setdefault("_health_probes", {})
    last: dict[str, tuple[bool, float]] = state.__dict__.setdefault("_health_last", {})
    loop = asyncio.get_running_loop()
    task = probes.get(name)
    if task is None or task.done():
        task = asyncio.ensure_future(start())

        def remember(t: asyncio.Future[bool], name: str = name) -> None:
            if not t.cancelled() and t.exception() is None:
                last[name] = (bool(t.result()), loop.time())

        task.add_done_callback(remember)
        probes[name] = task
    done, _ = await asyncio.wait({task}, timeout=FAST_ANSWER_S)
    if task in done:
        return bool(task.result()) if task.exception() is None else False
    previous = last.get(name)
    if previous is not None and previous[0] and loop.time() - previous[1] <= FRESH_FOR_S:
        return True  # only a fresh *success* stands in: a part that was down is re-probed
    try:
        return bool(await asyncio.shield(task))
    except Exception:  # noqa: BLE001 - a probe that raised is a part that is down
        return False


async def probe_kb(kb: KnowledgeBase, timeout_s: float) -> bool:
    """Whether the knowledge base answers (or is busy within its limits), never waiting
    for the Prolog queue or the thread pool."""
    bridge = kb.bridge
    try:
        fut = bridge.probe(timeout_s)  # the bridge's queue-jumping ping (module doc)
        if fut is None:
            return True
        text = await asyncio.wait_for(asyncio.wrap_future(fut), timeout_s)
        return bool(bridge.decode(text).get("pong"))
    except Exception as exc:  # noqa: BLE001 - a timeout, a stopped worker, an error answer
        log.warning("knowledge base probe failed: %s", exc or type(exc).__name__)
        return False


async def probe_store(store: Any) -> bool:
    """Whether the store reads and writes, on a private thread with a bound."""
    try:
        return bool(await asyncio.wait_for(asyncio.to_thread(store.ping),
                                           STORE_PROBE_TIMEOUT_S))
    except Exception:  # noqa: BLE001 - a timeout or any store error: the store is down
        return False


@router.get("/healthz", response_model=schemas.HealthOut, operation_id="healthz",
            summary="Liveness and readiness", responses={503: {"model": schemas.HealthOut}})
async def healthz(request: Request) -> Response:
    service = getattr(request.app.state, "service", None)
    if service is None:
        kb_ok = store_ok = False
    else:
        settings = request.app.state.settings
        timeout = float(getattr(settings, "prolog_probe_timeout_s", 1.0))
        state = request.app.state
        kb_ok, store_ok = await asyncio.gather(
            _bounded(state, "kb", lambda: probe_kb(service.kb, timeout)),
            _bounded(state, "store", lambda: probe_store(service.store)))
    ok = kb_ok and store_ok
    body = schemas.HealthOut(status="ok" if ok else "degraded", version=version,
                             knowledge_base=kb_ok, store=store_ok, worker=os.getpid())
    return JSONResponse(body.model_dump(), status_code=200 if ok else 503)


@router.get("/metrics", operation_id="metrics", summary="Prometheus metrics",
            response_class=Response,
            responses={200: {"content": {"text/plain": {}}, "description": "Prometheus text"}})
def metrics(request: Request) -> Response:
    registry: Metrics = request.app.state.metrics
    return Response(registry.render(), media_type=CONTENT_TYPE)
