"""/v1/sessions: create, list, read, delete a session, and read its event log."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Depends, status
from starlette.concurrency import run_in_threadpool

from recover.api import schemas
from recover.api.deps import Limit, Offset, ServiceDep, SessionId, require_api_key
from recover.api.routers import errors

router = APIRouter(
    prefix="/v1/sessions",
    tags=["sessions"],
    dependencies=[Depends(require_api_key)],
    responses=errors(401, 422),
)


@router.post(
    "",
    status_code=status.HTTP_201_CREATED,
    response_model=schemas.SessionOut,
    operation_id="create_session",
    summary="Start an episode (the plan is checked when an observation is given)",
    responses=errors(413, 503),
)
async def create_session(
    body: Annotated[schemas.SessionIn, Body(openapi_examples={
        "cup to the sink": {"summary": "Carry a cup to the sink (then post the step examples)",
                            "value": schemas.EXAMPLE_SESSION},
    })],
    service: ServiceDep,
) -> dict:
    """Store the task and, with an initial `observation`, project the plan: `plan_check`
    lists the failures predicted before execution and the repaired plan the session
    adopts. Take `id` and `next_action`, execute it, then post a step."""
    return await run_in_threadpool(service.create, body)


@router.get("", response_model=schemas.SessionListOut, operation_id="list_sessions",
            summary="List sessions, newest first")
def list_sessions(service: ServiceDep, limit: Limit = 50, offset: Offset = 0) -> dict:
    return service.list(limit=limit, offset=offset)


@router.get("/{session_id}", response_model=schemas.SessionDetailOut, operation_id="get_session",
            summary="A session: task, plan, timeline of verdicts, recoveries, cost",
            responses=errors(404, 503))
def get_session(session_id: SessionId, service: ServiceDep) -> dict:
    return service.get(session_id)


@router.get("/{session_id}/events", response_model=schemas.EventsOut,
            operation_id="list_session_events",
            summary="The session's event log (every step and observation with its verdict)",
            responses=errors(404))
def list_events(session_id: SessionId, service: ServiceDep) -> dict:
    return service.events(session_id)


@router.delete("/{session_id}", response_model=schemas.DeletedOut, operation_id="delete_session",
               summary="Delete a session and its log", responses=errors(404))
def delete_session(session_id: SessionId, service: ServiceDep) -> dict:
    return service.delete(session_id)
