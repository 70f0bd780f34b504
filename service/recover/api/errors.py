"""Domain exceptions and the one table that maps them to HTTP answers.

Routes and the session service raise the exceptions below and never build an error
response themselves; :func:`install_error_handlers` registers one handler per family, all
producing the body of DESIGN.md §5::

    {"error": {"code": "session_not_found", "message": "...", "details": {...}}}

Validation errors of FastAPI/pydantic are reshaped into the same body with the path of
every bad field (``body.task.plan.0``), so a client never has to parse two error formats.
Anything unexpected becomes a 500 with code ``internal_error`` and no internals in the body
(the traceback goes to the log): bad *input* must never get there, which the test-suite
checks with hostile strings and schemathesis.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Callable, Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from recover.bridge import (
    PrologBadRequest,
    PrologBusy,
    PrologLimitExceeded,
    PrologNotFound,
    PrologUnavailable,
)
from recover.store import StoreWriteError

log = logging.getLogger("recover.api")


class RecoverAPIError(Exception):
    """Base of every error the API reports on purpose (status + code + message + details)."""

    status_code: int = 400
    code: str = "bad_request"

    def __init__(
        self,
        message: str,
        *,
        details: dict[str, Any] | None = None,
        code: str | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.details: dict[str, Any] = details or {}
        self.headers = headers
        if code is not None:
            self.code = code


class InvalidInput(RecoverAPIError):
    """Well-formed JSON whose content the service cannot accept (unknown class, limits...)."""

    status_code = 422
    code = "invalid_input"


class UnknownVocabulary(InvalidInput):
    """A relation, state, class, action or sound outside the ontology; details list the
    accepted values."""

    code = "unknown_vocabulary"


class LimitExceeded(InvalidInput):
    """Too many objects/triples/steps or an over-long id."""

    code = "limit_exceeded"


class PayloadTooLarge(RecoverAPIError):
    status_code = 413
    code = "payload_too_large"


class Unauthorized(RecoverAPIError):
    status_code = 401
    code = "unauthorized"

    def __init__(self, message: str = "a valid API key is required", **kw: Any) -> None:
        kw.setdefault("headers", {"WWW-Authenticate": "Bearer"})
        super().__init__(message, **kw)


class NotFound(RecoverAPIError):
    status_code = 404
    code = "not_found"


class SessionNotFound(NotFound):
    code = "session_not_found"

    def __init__(self, session_id: str) -> None:
        shown = session_id if len(session_id) <= 100 else session_id[:100] + "…"
        super().__init__(f"no session {shown!r}", details={"session_id": shown})


class ClassNotFound(NotFound):
    code = "class_not_found"


class Conflict(RecoverAPIError):
    """The session changed under the request (another replica or request appended first)."""

    status_code = 409
    code = "conflict"


class ServiceUnavailable(RecoverAPIError):
    """The knowledge base or the store cannot answer right now (retry later)."""

    status_code = 503
    code = "unavailable"


class Busy(ServiceUnavailable):
    """The knowledge base queue is full: retry after ``Retry-After`` seconds."""

    code = "busy"

    def __init__(self, message: str, *, retry_after_s: float = 1.0, **kw: Any) -> None:
        seconds = max(1, math.ceil(retry_after_s))
        kw.setdefault("headers", {"Retry-After": str(seconds)})
        kw.setdefault("details", {"retry_after_s": seconds})
        super().__init__(message, **kw)


class StoreUnavailable(ServiceUnavailable):
    """The session store cannot write (disk full, read-only, I/O error): nothing was
    acknowledged, the request can be retried once the operator freed the disk."""

    code = "store_unavailable"


class NotImplementedFeature(RecoverAPIError):
    status_code = 501
    code = "not_implemented"


class KnowledgeBaseError(RecoverAPIError):
    """The knowledge base failed on input that passed validation: a bug on our side."""

    status_code = 500
    code = "knowledge_base_error"


def _busy(what: str, exc: BaseException) -> RecoverAPIError:
    return Busy(f"the knowledge base is busy ({what}); retry shortly",
                retry_after_s=float(getattr(exc, "retry_after_s", 1.0)))


def _timeout(what: str, exc: BaseException) -> RecoverAPIError:
    return ServiceUnavailable(f"the knowledge base hit its time limit during {what}",
                              code="kb_timeout", details={"reason": str(exc)[:300]})


def _unavailable(what: str, exc: BaseException) -> RecoverAPIError:
    return ServiceUnavailable(f"the knowledge base is unavailable ({what})",
                              code="kb_unavailable")


def _not_found(what: str, exc: BaseException) -> RecoverAPIError:
    return NotFound(f"{what}: {str(exc)[:300]}", details={"kb_error": type(exc).__name__})


def _refused(what: str, exc: BaseException) -> RecoverAPIError:
    return InvalidInput(f"{what}: {str(exc)[:300]}", details={"kb_error": type(exc).__name__})


#: The knowledge base's errors (``recover.bridge``'s typed exceptions) → API errors, by
#: type, first match wins. The builtin bases after each bridge type cover a KB that is not
#: the Prolog one (a test double raising ``TimeoutError``, a ``ValueError`` from parsing).
#: Anything else is a bug on our side: :class:`KnowledgeBaseError` (500, logged).
KB_ERRORS: tuple[tuple[tuple[type[BaseException], ...],
                       Callable[[str, BaseException], RecoverAPIError]], ...] = (
    ((PrologBusy,), _busy),
    ((PrologLimitExceeded, TimeoutError), _timeout),
    ((PrologUnavailable,), _unavailable),
    ((PrologNotFound, LookupError), _not_found),
    ((PrologBadRequest, ValueError), _refused),
)


def kb_error(what: str, exc: BaseException) -> RecoverAPIError:
    """The API error for ``exc`` raised by the knowledge base during ``what``
    (:data:`KB_ERRORS`). Raise it ``from exc``: the cause keeps ``state_unchanged``."""
    for types, make in KB_ERRORS:
        if isinstance(exc, types):
            return make(what, exc)
    log.error("knowledge base failed during %s", what, exc_info=exc)
    return KnowledgeBaseError(f"the knowledge base failed during {what}",
                              details={"kb_error": type(exc).__name__})


class SafeJSONResponse(JSONResponse):
    """JSON that can always be encoded: a lone surrogate echoed from bad input falls back to
    ASCII escapes instead of failing the response with a UnicodeEncodeError (a 500)."""

    def render(self, content: Any) -> bytes:
        try:
            return super().render(content)
        except (UnicodeEncodeError, ValueError):  # a lone surrogate, a NaN, a huge int
            return json.dumps(_json_safe(content), ensure_ascii=True, allow_nan=False,
                              separators=(",", ":")).encode("ascii")


def _json_safe(value: Any, depth: int = 0) -> Any:
    """``value`` with every non-finite float and every over-long integer made a string,
    so an error that echoes ``NaN``, ``1e999`` or a 5,000-digit number can be sent."""
    if depth > 64:
        return "…"
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else repr(value)
    if isinstance(value, int):
        return value if value.bit_length() <= 64 else _clip(value)
    if isinstance(value, dict):
        return {str(k): _json_safe(v, depth + 1) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v, depth + 1) for v in value]
    return str(value)


def error_body(code: str, message: str, details: dict[str, Any] | None = None) -> dict[str, Any]:
    """The one error body of the API."""
    return {"error": {"code": code, "message": message, "details": details or {}}}


def _loc(loc: Sequence[int | str]) -> str:
    return ".".join(str(part) for part in loc)


def _clip(value: Any, limit: int = 200) -> Any:
    """Echo at most ``limit`` characters of a bad input back (a 1 MB string stays home).

    Non-finite floats (``NaN``, ``Infinity``, ``1e999``) are echoed as text: JSON has no
    such numbers, and encoding one would turn a 422 into a 500."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        digits = len(str(abs(value))) if value.bit_length() < 10_000 else None
        return f"<integer of {digits} digits>" if digits else "<integer too large>"
    text = value if isinstance(value, str) else repr(value)
    if len(text) > limit:
        return text[:limit] + "…"
    return value if isinstance(value, str | int | float | bool) or value is None else text


#: Names pydantic puts into an error location for the branches of a union
#: (``action`` is ``str | ActionIn``); they mean nothing to a client and are dropped.
_UNION_TAGS = frozenset({"str", "ActionIn", "function-after[_one_form(), ObservationIn]"})


def validation_details(errors: Sequence[Any]) -> list[dict[str, Any]]:
    """pydantic's error list as ``[{field, message, type}]`` (inputs clipped).

    Errors of the branches of one union land on the same field and are merged, so
    ``"action": 12345`` reads "body.action: Input should be a valid string or Input should
    be a valid dictionary" instead of two errors about fields named ``str`` and ``ActionIn``.
    """
    out: dict[str, dict[str, Any]] = {}
    for err in errors[:50]:
        field = _loc([p for p in err.get("loc", ()) if p not in _UNION_TAGS])
        message = str(err.get("msg", "invalid"))
        if err.get("type") == "json_invalid":  # loc is ("body", <character offset>)
            at = next((p for p in err.get("loc", ())[1:] if isinstance(p, int)), None)
            why = (err.get("ctx") or {}).get("error")
            field = "body"
            message = ("the request body is not valid JSON" + (f" ({why})" if why else "")
                       + (f" at character {at}" if at is not None else ""))
        if field in out:
            if message not in out[field]["message"]:
                out[field]["message"] += f" or {message[0].lower()}{message[1:]}"
            continue
        entry: dict[str, Any] = {
            "field": field,
            "message": message,
            "type": str(err.get("type", "value_error")),
        }
        if "input" in err and not isinstance(err["input"], dict | list):
            entry["input"] = _clip(err["input"])
        out[field] = entry
    return list(out.values())


async def _api_error(_: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RecoverAPIError)
    if exc.status_code >= 500:
        log.error("%s: %s %s", exc.code, exc.message, exc.details)
    return SafeJSONResponse(
        error_body(exc.code, exc.message, exc.details),
        status_code=exc.status_code,
        headers=exc.headers,
    )


async def _validation_error(_: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    fields = validation_details(exc.errors())
    if fields:
        first = fields[0]
        message = f"{first['field']}: {first['message']}"
        if len(fields) > 1:
            message += f" (and {len(fields) - 1} more)"
    else:
        message = "invalid request"
    return SafeJSONResponse(
        error_body("validation_error", message, {"errors": fields}), status_code=422
    )


_HTTP_CODES = {
    400: "bad_request",
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    405: "method_not_allowed",
    406: "not_acceptable",
    409: "conflict",
    413: "payload_too_large",
    415: "unsupported_media_type",
    422: "validation_error",
    429: "too_many_requests",
}


async def _http_error(_: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    code = _HTTP_CODES.get(exc.status_code, "http_error")
    detail = exc.detail if isinstance(exc.detail, str) else code.replace("_", " ")
    if exc.status_code == 400 and exc.__cause__ is not None:
        # FastAPI turns any body it cannot decode (e.g. JSON nested too deeply) into a 400.
        detail = "the request body could not be parsed as JSON"
    return SafeJSONResponse(
        error_body(code, detail), status_code=exc.status_code, headers=exc.headers
    )


async def _store_error(_: Request, exc: Exception) -> JSONResponse:
    """A write the store could not make (disk full, read-only file, I/O error)."""
    log.error("store unavailable: %s", exc)
    return SafeJSONResponse(
        error_body("store_unavailable", "the session store cannot write right now; nothing "
                   "was recorded, retry later", {"reason": str(exc)[:200]}),
        status_code=503, headers={"Retry-After": "5"},
    )


async def _unexpected(_: Request, exc: Exception) -> JSONResponse:
    # Not inside the except block that caught it: exc_info carries the traceback.
    log.error("unhandled error", exc_info=exc)
    return SafeJSONResponse(
        error_body("internal_error", "internal server error"), status_code=500
    )


#: The handler table: exception family → handler (most specific first is not needed:
#: Starlette picks the handler of the nearest class in the exception's MRO).
HANDLERS: dict[type[Exception], Callable[[Request, Exception], Any]] = {
    RecoverAPIError: _api_error,
    RequestValidationError: _validation_error,
    StarletteHTTPException: _http_error,
    StoreWriteError: _store_error,
    Exception: _unexpected,
}


def install_error_handlers(app: FastAPI) -> None:
    """Register :data:`HANDLERS` on ``app``."""
    for exc_class, handler in HANDLERS.items():
        app.add_exception_handler(exc_class, handler)
