"""/v1/ontology: the failure taxonomy with its recovery strategies, classes, sounds."""

from __future__ import annotations

import difflib
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Path

from recover.api.deps import ServiceDep, require_api_key
from recover.api.errors import ClassNotFound
from recover.api.routers import errors

router = APIRouter(
    prefix="/v1/ontology",
    tags=["ontology"],
    dependencies=[Depends(require_api_key)],
    responses=errors(401, 422, 503),
)


@router.get("/failures", operation_id="get_failure_taxonomy",
            summary="The failure taxonomy, each class with its recovery strategies")
def failures(service: ServiceDep) -> Any:
    return service.taxonomy()


@router.get("/classes/{name}", operation_id="get_class",
            summary="One ontology class: superclasses, properties, comment",
            responses=errors(404))
def class_info(
    name: Annotated[str, Path(description="Class name, e.g. Mug or DroppingObjFailure.")],
    service: ServiceDep,
) -> Any:
    try:
        return service.class_info(name)
    except ClassNotFound as exc:  # did you mean …? (Mugg → Mug)
        raise _with_suggestions(exc, name, service) from None


def _with_suggestions(exc: ClassNotFound, name: str, service: Any) -> ClassNotFound:
    """The same 404 with the closest class names of the ontology, when there are any."""
    try:
        vocab = service.kb.vocabulary()
    except Exception:  # noqa: BLE001 - the suggestion is a nicety: the 404 stands without it
        return exc
    names = sorted({str(n) for key in ("object_classes", "failure_classes", "human_classes",
                                       "sounds") for n in vocab.get(key) or []})
    by_lower = {n.lower(): n for n in names}
    close = difflib.get_close_matches(name[:100].lower(), list(by_lower), n=3, cutoff=0.75)
    if not close:
        return exc
    found = [by_lower[c] for c in close]
    return ClassNotFound(f"{exc.message}; did you mean {' or '.join(found)}?",
                         details={**exc.details, "did_you_mean": found})


@router.get("/sounds", operation_id="list_sounds", summary="Sound labels the service accepts")
def sounds(service: ServiceDep) -> Any:
    return service.sounds()
