"""The FastAPI application: ``create_app()`` and the lifespan that owns the resources.

Nothing heavy happens at import time. The lifespan starts the knowledge base (it may compile
the ontology and load Prolog: about a second), opens the session store, builds the session
service, and closes both on shutdown. Tests enter it with ``with TestClient(create_app(s))``.

``/docs`` is Swagger UI served from ``recover/static`` (vendored swagger-ui-dist), so the
playground works with no internet access; the validator badge, which would call out, is off.
"""

from __future__ import annotations

import logging
import os
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.openapi.docs import get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse, RedirectResponse
from fastapi.staticfiles import StaticFiles

from recover.api import ui, vocabulary
from recover.api.errors import install_error_handlers
from recover.api.fast_steps import FastSteps
from recover.api.metrics import Metrics
from recover.api.middleware import BodySizeLimit, BodyTimeout, native_telemetry
from recover.api.openapi_ux import tidy_openapi
from recover.api.routers import health, ontology, sessions, steps
from recover.api.version import VERSION
from recover.sessions.service import SessionService
from recover.settings import Settings, get_settings
from recover.store import DatabaseUnusable, Store, open_store

log = logging.getLogger("recover.api")

STATIC_DIR = Path(__file__).resolve().parent.parent / "static"

DESCRIPTION = """
Online failure detection and recovery for manipulation robots (RECOVER: OntoThor +
SWI-Prolog). After every action the robot reports what it did, heard and now sees; the
service answers — before the next action — whether the step succeeded, which failure
classes it inferred (with an explanation and the facts that prove it), and a validated
recovery plan.

### Try an episode (in this page, top to bottom)

1. **POST /v1/sessions** → *Try it out* → *Execute* with the example "cup to the sink"
   (a task, its plan, and the initial observation). Copy the `id` from the answer;
   `plan_check.failures` is empty: the plan is sound.
2. **POST /v1/sessions/{session_id}/steps**, paste the id, and execute the examples in
   order: *1 navigate*, *2 pick up*, *3 drop*. The third observation shows the cup on the
   floor: the answer has `status: failure`, a `DroppingObjFailure` with its explanation and
   evidence, and a `recovery` whose plan (walk back, pick it up, carry on) is now the
   `remaining_plan`; `next_action` is its first action.
3. **GET /v1/sessions/{session_id}** shows the timeline with every verdict, the recoveries
   and the cost (LLM calls, tokens, US$, latency).

Actions are `"put_in(mug_1, sinkbasin_1)"` or `{"name": "put_in", "args": [...]}` and come
back as `{name, args, text}`. Observations are `{objects, triples}` or `{"thor": metadata}`.
Vocabulary: `GET /v1/ontology/failures`, `/sounds`, `/actions` (preconditions and effects
in words), `/states`, `/relations`. Every error has the body
`{"error": {"code", "message", "details"}}`. When the server runs with `RECOVER_API_KEY`,
use *Authorize* (bearer token or `X-API-Key`).

**Timeline pages** (HTML, for people): [/ui/](/ui/) lists the sessions and
`/ui/sessions/{session_id}` shows one: every step with its verdict, failures with their
evidence, recoveries, cost, and the scene graph of a chosen step as a picture.
"""

TAGS = [
    {"name": "sessions", "description": "Episodes: task, plan, plan check, timeline."},
    {"name": "steps", "description": "Online verdicts for executed actions and observations."},
    {"name": "ontology", "description": "OntoThor: failure taxonomy, classes, sounds, "
                                 "actions (in words), states, relations."},
    {"name": "health", "description": "Probes and Prometheus metrics."},
]


def _start_kb(settings: Settings) -> Any:
    """Start the knowledge base (blocking: compiles if stale, loads Prolog)."""
    from recover.kb import KnowledgeBase  # heavy import: only when an app starts

    return KnowledgeBase.start(settings)


def _close(resource: Any) -> None:
    for name in ("close", "stop", "shutdown"):
        method = getattr(resource, name, None)
        if callable(method):
            method()
            return


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    """Own the knowledge base and the store for the lifetime of the app."""
    settings: Settings = app.state.settings
    kb = await run_in_threadpool(_start_kb, settings)
    configure = getattr(getattr(kb, "bridge", None), "configure", None)
    if callable(configure):  # the queue bound is a service setting, unknown to kb.start
        configure(time_limit_s=settings.prolog_time_limit_s,
                  max_pending=settings.prolog_queue_max)
    store: Store | None = None
    try:
        try:
            store = await run_in_threadpool(
                lambda: open_store(settings.db, synchronous=settings.db_synchronous))
        except DatabaseUnusable as exc:
            log.critical("%s", exc)
            raise
        service = await run_in_threadpool(
            lambda: SessionService(kb=kb, store=store, settings=settings,
                                   metrics=app.state.metrics)
        )
        app.state.kb, app.state.store, app.state.service = kb, store, service
        app.state.metrics.up.set(1)
        yield
    finally:
        app.state.metrics.up.set(0)
        app.state.service = None
        if store is not None:
            await run_in_threadpool(store.close)
        await run_in_threadpool(_close, kb)


def check_database(settings: Settings) -> None:
    """Open the session database once, before anything starts.

    A corrupt, read-only or foreign file — or, for a PostgreSQL URL, a bad URL, an
    unreachable server or refused credentials — raises :class:`DatabaseUnusable`, which is
    also a ``SystemExit`` carrying one line (the database and what to do): ``recover serve``
    then stops with that line instead of a traceback from inside the ASGI lifespan.
    """
    if settings.db == ":memory:":
        return
    open_store(settings.db, synchronous=settings.db_synchronous).close()


def create_app(settings: Settings | None = None) -> FastAPI:
    """Build the RECOVER app. ``settings`` default to the environment (``RECOVER_*``).

    With no ``settings`` and no ``RECOVER_DB`` in the environment the session log is kept in
    memory: ``RecoverClient(app=create_app())`` is an embedded, throw-away service and must not
    leave a ``./recover.db`` in whatever directory a script runs from. ``recover serve`` passes
    its settings explicitly, so a server keeps its file default (``./recover.db``).
    """
    if settings is None:
        settings = get_settings()
        if "RECOVER_DB" not in os.environ:
            settings = settings.model_copy(update={"db": ":memory:"})
    check_database(settings)
    app = FastAPI(
        title="RECOVER",
        version=VERSION,
        summary="Online robot failure detection and recovery",
        description=DESCRIPTION,
        openapi_tags=TAGS,
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
        swagger_ui_oauth2_redirect_url="/docs/oauth2-redirect",
        **native_telemetry(),  # FastAPI's OpenTelemetry wrapper: only with a provider
    )
    app.state.settings = settings
    app.state.metrics = Metrics()
    app.state.service = None
    install_error_handlers(app)
    app.add_middleware(FastSteps)  # innermost: ordinary steps past FastAPI's router
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_body_bytes)
    app.add_middleware(BodyTimeout, seconds=settings.body_timeout_s)  # outermost: times the upload
    for module in (sessions, steps, ontology, health):
        app.include_router(module.router)
    app.include_router(vocabulary.router)  # /v1/ontology/actions|states|relations
    app.include_router(ui.router)  # /ui: the human-readable timeline pages (recover.api.ui)
    tidy_openapi(app)  # no lock icons in /docs unless RECOVER_API_KEY is set
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")

    @app.get("/docs", include_in_schema=False)
    def swagger_ui(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "").rstrip("/")
        return get_swagger_ui_html(
            openapi_url=f"{root}{app.openapi_url}",
            title="RECOVER — API playground",
            swagger_js_url=f"{root}/static/swagger-ui-bundle.js",
            swagger_css_url=f"{root}/static/swagger-ui.css",
            swagger_favicon_url=f"{root}/static/favicon-32x32.png",
            oauth2_redirect_url=f"{root}/docs/oauth2-redirect",
            swagger_ui_parameters={"validatorUrl": None, "tryItOutEnabled": True,
                                   "displayRequestDuration": True},
        )

    @app.get("/docs/oauth2-redirect", include_in_schema=False)
    def swagger_redirect() -> HTMLResponse:
        return get_swagger_ui_oauth2_redirect_html()

    @app.get("/", include_in_schema=False)
    def root() -> RedirectResponse:
        return RedirectResponse("/docs")

    return app
