"""/v1/sessions/{id}/steps and /observations: the online verdicts.

The routes are coroutines that run the (blocking) session service in the thread pool: FastAPI
then validates the response on the event loop instead of in a second pool round trip, one
thread hop less per step (docs/PERFORMANCE.md).
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Depends
from starlette.concurrency import run_in_threadpool

from recover.api import schemas
from recover.api.deps import ServiceDep, SessionId, require_api_key
from recover.api.routers import errors

router = APIRouter(
    prefix="/v1/sessions/{session_id}",
    tags=["steps"],
    dependencies=[Depends(require_api_key)],
    responses=errors(401, 404, 409, 413, 422, 503),
)


@router.post("/steps", response_model=schemas.VerdictOut, operation_id="post_step",
             summary="Report an executed action and the observation after it")
async def post_step(
    session_id: SessionId,
    body: Annotated[schemas.StepIn, Body(openapi_examples=schemas.EXAMPLE_STEPS)],
    service: ServiceDep,
) -> dict:
    """Answers before the robot's next action: `status`, the `failures` (class,
    categories, explanation, evidence), the `recovery` (its plan is now the session's
    remaining plan), `next_action`, `remaining_plan` and `done`. With `seq` a resent
    request gets its stored answer (409 `seq_mismatch` when the seq is taken by another
    request or ahead of the session)."""
    return await run_in_threadpool(service.step, session_id, body)


@router.post("/observations", response_model=schemas.VerdictOut,
             operation_id="post_observation",
             summary="Report an observation with no action (monitoring, e.g. safety)")
async def post_observation(
    session_id: SessionId,
    body: Annotated[schemas.ObservationStepIn, Body(openapi_examples={
        "after the drop": {"summary": "The cup lies on the floor",
                           "value": schemas.ObservationStepIn.model_config["json_schema_extra"]
                           ["examples"][0]},
    })],
    service: ServiceDep,
) -> dict:
    return await run_in_threadpool(service.observe, session_id, body)
