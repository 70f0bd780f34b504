"""Typed dependencies (``Annotated`` aliases) shared by the routers.

The resources live on ``app.state`` (put there by the lifespan), never in module globals,
so two apps in one process never share a knowledge base handle or a store by accident.

These dependencies are ``async def`` on purpose: they only read ``app.state`` and compare a
key (no I/O, nothing blocking), and a sync dependency would cost a thread-pool hop per
request for nothing. The routes themselves are sync ``def`` (they block on Prolog and SQLite)
and run in the thread pool.
"""

from __future__ import annotations

import hmac
from typing import Annotated

from fastapi import Depends, Path, Query, Request, Security
from fastapi.security import APIKeyHeader, HTTPAuthorizationCredentials, HTTPBearer

from recover.api.errors import ServiceUnavailable, Unauthorized
from recover.sessions.service import SessionService
from recover.settings import Settings


async def get_app_settings(request: Request) -> Settings:
    """The settings the app was created with."""
    settings: Settings = request.app.state.settings
    return settings


async def get_service(request: Request) -> SessionService:
    """The session service (the lifespan creates it; absent only while starting)."""
    service: SessionService | None = getattr(request.app.state, "service", None)
    if service is None:
        raise ServiceUnavailable("the service is starting")
    return service


SettingsDep = Annotated[Settings, Depends(get_app_settings)]
ServiceDep = Annotated[SessionService, Depends(get_service)]

_bearer = HTTPBearer(auto_error=False, description="RECOVER_API_KEY as a bearer token.")
_header = APIKeyHeader(name="X-API-Key", auto_error=False, description="RECOVER_API_KEY.")


async def require_api_key(
    settings: SettingsDep,
    bearer: Annotated[HTTPAuthorizationCredentials | None, Security(_bearer)],
    header: Annotated[str | None, Security(_header)],
) -> None:
    """401 unless the request carries the API key (only when RECOVER_API_KEY is set)."""
    expected = settings.api_key_value()
    if expected is None:
        return
    offered = [v for v in (bearer.credentials if bearer else None, header) if v]
    # compare_digest: the time to reject must not tell how much of a guess was right.
    if not any(hmac.compare_digest(v.encode(), expected.encode()) for v in offered):
        raise Unauthorized(
            "missing API key" if not offered else "invalid API key",
            details={"accepted": ["Authorization: Bearer KEY", "X-API-Key: KEY"]},
        )


SessionId = Annotated[
    str, Path(description="Session id returned by POST /v1/sessions.", max_length=200)
]
Limit = Annotated[int, Query(ge=1, le=1000, description="Page size.")]
Offset = Annotated[int, Query(ge=0, le=10**9, description="Items to skip.")]
