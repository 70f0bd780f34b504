"""The one place RECOVER calls an LLM: a small synchronous wrapper over litellm.

Why a wrapper and not litellm directly:

* **Determinism and the paper's setting.** Temperature 0 (REFLECT's and the paper's), a
  bounded ``max_tokens``, one explicit timeout per attempt.
* **Retries we can count.** litellm and the OpenAI SDK both retry internally; those hidden
  retries would make timeouts unbounded and the call count in the cost report a lie. They are
  switched off (``num_retries=0``, ``max_retries=0``) and :class:`LLMClient` retries itself,
  only on transient errors (timeout, connection, HTTP 429/5xx, a garbled reply), with a short
  exponential back-off. Authentication and bad-request errors are not retried.
* **Cost that never needs the network.** ``LITELLM_LOCAL_MODEL_COST_MAP=True`` is set before
  litellm is first imported, so litellm reads the price table bundled with the pinned release
  instead of fetching it. ``litellm.completion_cost`` then prices every reply. A model that
  table does not know (a local Ollama/vLLM model, a fake server's ``fake-model``) costs
  US$ 0.0 and the reply says so (``cost_known=False`` and a ``note``), instead of failing.
* **The per-session budget (default US$ 5, the paper's cap).** :class:`Budget` refuses a call
  with :class:`BudgetExceeded` once the session has spent its limit. The check is before each
  attempt, so one call may overshoot the cap by at most its own price (bounded by
  ``max_tokens``); the paper's baseline likewise stopped *after* passing US$ 5.

Everything here is blocking. The service calls it from a worker thread, never from the event
loop. litellm is imported lazily (it takes seconds), so importing this module is cheap and
works without the ``llm`` extra; the first call raises :class:`LLMExtraMissing` with an install
hint when litellm is absent.
"""

from __future__ import annotations

import os
import threading
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

# Must happen before litellm is imported anywhere in the process: litellm reads it at import
# time to decide whether to fetch its model price map from GitHub.
os.environ["LITELLM_LOCAL_MODEL_COST_MAP"] = "True"

__all__ = [
    "Budget",
    "BudgetExceeded",
    "CallRecord",
    "LLMCallFailed",
    "LLMClient",
    "LLMConfig",
    "LLMError",
    "LLMExtraMissing",
    "LLMReply",
    "Message",
    "Usage",
    "UsageTotals",
    "DEFAULT_BUDGET_USD",
    "INSTALL_HINT",
]

DEFAULT_BUDGET_USD = 5.0
INSTALL_HINT = "install the LLM extra: pip install 'recover[llm]' (litellm, sentence-transformers, torch CPU)"

Message = Mapping[str, Any]
MockResponse = str | Sequence[str] | Callable[[list[dict[str, Any]]], str]


# --- errors ---------------------------------------------------------------------------------
class LLMError(Exception):
    """Base class of everything this package raises about LLM use."""


class LLMExtraMissing(LLMError, ImportError):
    """litellm or sentence-transformers is not installed (the ``llm`` extra is missing)."""

    def __init__(self, what: str) -> None:
        super().__init__(f"{what} is not installed; {INSTALL_HINT}")


class BudgetExceeded(LLMError):
    """The session's LLM budget is used up: the call was refused and nothing was spent."""

    def __init__(self, spent_usd: float, budget_usd: float) -> None:
        super().__init__(
            f"LLM budget exhausted: US$ {spent_usd:.4f} spent of US$ {budget_usd:.2f}"
        )
        self.spent_usd = spent_usd
        self.budget_usd = budget_usd


class LLMCallFailed(LLMError):
    """Every attempt failed (timeouts, HTTP errors, unusable replies).

    ``kind`` classifies the last error: ``timeout``, ``rate_limit``, ``server_error``,
    ``connection``, ``bad_response``, ``auth``, ``bad_request``, ``deadline`` or ``error``.
    """

    def __init__(self, message: str, *, kind: str, attempts: int) -> None:
        super().__init__(message)
        self.kind = kind
        self.attempts = attempts


# --- value types ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Usage:
    """Token counts of one reply, as the provider reported them."""

    prompt_tokens: int = 0
    completion_tokens: int = 0

    @property
    def total_tokens(self) -> int:
        return self.prompt_tokens + self.completion_tokens

    def to_dict(self) -> dict[str, int]:
        return {"prompt_tokens": self.prompt_tokens, "completion_tokens": self.completion_tokens}


@dataclass(frozen=True)
class LLMReply:
    """The text of a completion with what it cost."""

    text: str
    usage: Usage
    cost_usd: float
    cost_known: bool
    model: str
    latency_s: float
    attempts: int
    note: str | None = None


@dataclass(frozen=True)
class CallRecord:
    """One attempt as recorded for the cost report: billed replies and failures alike."""

    purpose: str
    ok: bool
    model: str
    prompt_tokens: int
    completion_tokens: int
    cost_usd: float
    cost_known: bool
    latency_s: float
    error: str | None = None
    note: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "purpose": self.purpose, "ok": self.ok, "model": self.model,
            "prompt_tokens": self.prompt_tokens, "completion_tokens": self.completion_tokens,
            "cost_usd": self.cost_usd, "cost_known": self.cost_known,
            "latency_s": round(self.latency_s, 4), "error": self.error, "note": self.note,
        }


@dataclass(frozen=True)
class LLMConfig:
    """How to reach the LLM. Built from the service settings by :meth:`from_settings`.

    ``model`` is a litellm model string (``gpt-4o``, ``ollama/llama3``, ``openai/<name>`` with
    ``api_base`` for any OpenAI-compatible server). ``mock_response`` makes litellm answer
    offline without any HTTP (its built-in mock): a string, a sequence used in order (the last
    one repeats), or ``f(messages) -> str``; meant for tests and demos.
    """

    model: str
    api_base: str | None = None
    api_key: str | None = None
    timeout_s: float = 30.0
    max_retries: int = 2
    retry_backoff_s: float = 0.5
    temperature: float = 0.0
    max_tokens: int | None = 1024
    budget_usd: float = DEFAULT_BUDGET_USD
    mock_response: MockResponse | None = None

    @classmethod
    def from_settings(cls, settings: object, **overrides: Any) -> LLMConfig:
        """Read ``llm_*`` fields of :class:`recover.settings.Settings` (missing ones default).

        Fields read: ``llm_model``, ``llm_api_base``, ``llm_api_key``, ``llm_timeout_s``,
        ``llm_retries``, ``llm_budget_usd``. Only the ones that exist are used, so the settings
        class can grow without this code changing.
        """
        def get(name: str, default: Any) -> Any:
            value = getattr(settings, name, default)
            if hasattr(value, "get_secret_value"):
                value = value.get_secret_value()
            return default if value is None and default is not None else value

        values: dict[str, Any] = {
            "model": get("llm_model", "gpt-4o-mini"),
            "api_base": get("llm_api_base", None),
            "api_key": get("llm_api_key", None),
            "timeout_s": float(get("llm_timeout_s", 30.0)),
            "max_retries": int(get("llm_retries", 2)),
            "budget_usd": float(get("llm_budget_usd", DEFAULT_BUDGET_USD)),
        }
        values.update(overrides)
        return cls(**values)


class Budget:
    """US$ spent by one session against its cap; thread-safe.

    The caller (the service) owns the running total per session and hands the amount spent so
    far to a fresh Budget for each recovery; the orchestrator charges it call by call.
    """

    def __init__(self, limit_usd: float = DEFAULT_BUDGET_USD, spent_usd: float = 0.0) -> None:
        if limit_usd < 0:
            raise ValueError("a budget cannot be negative")
        self.limit_usd = float(limit_usd)
        self._spent = float(spent_usd)
        self._lock = threading.Lock()

    @property
    def spent_usd(self) -> float:
        with self._lock:
            return self._spent

    @property
    def remaining_usd(self) -> float:
        with self._lock:
            return max(0.0, self.limit_usd - self._spent)

    @property
    def exhausted(self) -> bool:
        """True once the spending reached the cap: no further call is allowed."""
        with self._lock:
            return self._spent >= self.limit_usd

    def check(self) -> None:
        """Raise :class:`BudgetExceeded` if no further call is allowed."""
        with self._lock:
            if self._spent >= self.limit_usd:
                raise BudgetExceeded(self._spent, self.limit_usd)

    def charge(self, cost_usd: float) -> None:
        with self._lock:
            self._spent += max(0.0, float(cost_usd))


# --- litellm, imported lazily ---------------------------------------------------------------
_litellm: ModuleType | None = None
_litellm_lock = threading.Lock()


def _import_litellm() -> ModuleType:
    """Import litellm once, quietly, with the local price map and no telemetry."""
    global _litellm
    if _litellm is not None:
        return _litellm
    with _litellm_lock:
        if _litellm is None:
            os.environ["LITELLM_LOCAL_MODEL_COST_MAP"] = "True"
            # litellm's lazily imported provider modules make pydantic warn about their own
            # TypedDicts; that noise is not ours to show (a targeted, thread-safe filter).
            warnings.filterwarnings("ignore", message=r".*using the `ReadOnly` qualifier",
                                    category=UserWarning)
            warnings.filterwarnings("ignore", message=r"The opentelemetry\._logs module is deprecated",
                                    category=DeprecationWarning)
            try:
                import litellm
            except ImportError as exc:
                raise LLMExtraMissing("litellm") from exc
            litellm.suppress_debug_info = True  # no "Provider List" banners in logs
            litellm.telemetry = False
            litellm.drop_params = True  # providers without e.g. temperature still work
            _litellm = litellm
    return _litellm


def _classify(exc: BaseException, litellm: ModuleType) -> tuple[str, bool]:
    """(kind, retryable) for an exception raised by litellm.completion."""
    def isa(*names: str) -> bool:
        types = tuple(t for n in names if isinstance(t := getattr(litellm, n, None), type))
        return bool(types) and isinstance(exc, types)

    if isa("Timeout") or isinstance(exc, TimeoutError):
        return "timeout", True
    if isa("RateLimitError"):
        return "rate_limit", True
    if isa("AuthenticationError", "PermissionDeniedError"):
        return "auth", False
    if isa("ContextWindowExceededError", "BadRequestError", "NotFoundError",
           "UnsupportedParamsError"):
        return "bad_request", False
    if isa("InternalServerError", "ServiceUnavailableError", "BadGatewayError"):
        return "server_error", True
    if isa("APIConnectionError") or isinstance(exc, ConnectionError):
        # litellm maps unparseable bodies to APIConnectionError/APIError as well.
        text = str(exc).lower()
        return ("bad_response" if "json" in text or "decode" in text else "connection"), True
    if isa("APIError", "APIResponseValidationError") or isinstance(exc, ValueError):
        status = getattr(exc, "status_code", None)
        if isinstance(status, int) and 400 <= status < 500 and status != 429:
            return "bad_request", False
        return ("server_error" if isinstance(status, int) and status >= 500 else "bad_response"), True
    return "error", True


class LLMClient:
    """Synchronous chat completion with retries, cost accounting and a budget.

    ``records`` lists every attempt (successful or not) made through this client, which is
    what the orchestrator reports per round; create one client per recovery or per session.
    """

    def __init__(self, config: LLMConfig, *, budget: Budget | None = None,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.config = config
        self.budget = budget if budget is not None else Budget(config.budget_usd)
        self.records: list[CallRecord] = []
        self._sleep = sleep
        self._mock_index = 0
        self._lock = threading.Lock()

    # public --------------------------------------------------------------------------------
    def complete(self, messages: Sequence[Message], *, purpose: str = "llm",
                 deadline: float | None = None) -> LLMReply:
        """Send ``messages`` and return the reply text with usage and cost.

        Raises :class:`BudgetExceeded` before any attempt once the budget is used up, and
        :class:`LLMCallFailed` when every attempt failed (never returns an empty reply for an
        error). An empty assistant message is a valid reply (text ``""``). ``deadline`` (a
        ``time.monotonic()`` instant) bounds the whole call, retries included: each attempt's
        timeout is cut to the time left, and no attempt starts after it (kind ``deadline``).
        """
        litellm = _import_litellm()
        msgs = [dict(m) for m in messages]
        attempts = 0
        last_kind, last_msg = "error", "no attempt made"
        for attempt in range(self.config.max_retries + 1):
            self.budget.check()
            timeout = self.config.timeout_s
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    last_kind, last_msg = "deadline", "the time limit was reached"
                    break
                timeout = min(timeout, left)
            attempts = attempt + 1
            t0 = time.perf_counter()
            try:
                response = litellm.completion(**self._kwargs(msgs, timeout))
                text = self._text_of(response)
            except Exception as exc:  # noqa: BLE001 - classified below; programming errors still propagate
                latency = time.perf_counter() - t0
                kind, retryable = _classify(exc, litellm)
                last_kind, last_msg = kind, f"{type(exc).__name__}: {_short(str(exc))}"
                self._record(CallRecord(purpose, False, self.config.model, 0, 0, 0.0, True,
                                        latency, error=f"{kind}: {last_msg}"))
                if not retryable:
                    break
                if attempt < self.config.max_retries and self.config.retry_backoff_s > 0:
                    pause = min(8.0, self.config.retry_backoff_s * 2**attempt)
                    if deadline is not None:
                        pause = min(pause, max(0.0, deadline - time.monotonic()))
                    self._sleep(pause)
                continue
            latency = time.perf_counter() - t0
            usage = self._usage_of(response)
            cost, known, note = self._cost_of(response, litellm, usage)
            self.budget.charge(cost)
            model = str(getattr(response, "model", None) or self.config.model)
            self._record(CallRecord(purpose, True, model, usage.prompt_tokens,
                                    usage.completion_tokens, cost, known, latency, note=note))
            return LLMReply(text, usage, cost, known, model, latency, attempts, note)
        raise LLMCallFailed(
            f"LLM call failed after {attempts} attempt(s): {last_msg}",
            kind=last_kind, attempts=attempts,
        )

    @property
    def cost_usd(self) -> float:
        return sum(r.cost_usd for r in self.records)

    # internals -------------------------------------------------------------------------------
    def _record(self, record: CallRecord) -> None:
        with self._lock:
            self.records.append(record)

    def _kwargs(self, msgs: list[dict[str, Any]], timeout: float) -> dict[str, Any]:
        cfg = self.config
        kwargs: dict[str, Any] = {
            "model": cfg.model,
            "messages": msgs,
            "temperature": cfg.temperature,
            "timeout": timeout,
            "num_retries": 0,  # we retry ourselves, visibly
            "max_retries": 0,  # ... and the OpenAI SDK must not retry behind our back
        }
        if cfg.max_tokens is not None:
            kwargs["max_tokens"] = cfg.max_tokens
        if cfg.api_base:
            kwargs["api_base"] = cfg.api_base
            # A local OpenAI-compatible server needs no key, but the OpenAI SDK insists on one.
            if cfg.api_key is None and not os.environ.get("OPENAI_API_KEY"):
                kwargs["api_key"] = "sk-no-key-needed"
        if cfg.api_key is not None:
            kwargs["api_key"] = cfg.api_key
        if cfg.mock_response is not None:
            kwargs["mock_response"] = self._next_mock(msgs)
        return kwargs

    def _next_mock(self, msgs: list[dict[str, Any]]) -> str:
        mock = self.config.mock_response
        if isinstance(mock, str):
            return mock
        if callable(mock):
            return str(mock(msgs))
        assert mock is not None
        items = list(mock)
        if not items:
            return ""
        with self._lock:
            i = min(self._mock_index, len(items) - 1)
            self._mock_index += 1
        return items[i]

    @staticmethod
    def _text_of(response: Any) -> str:
        try:
            content = response.choices[0].message.content
        except (AttributeError, IndexError, KeyError, TypeError) as exc:
            raise ValueError(f"reply has no message content: {_short(repr(response))}") from exc
        if content is None:
            return ""
        if not isinstance(content, str):
            raise ValueError(f"reply content is not text: {type(content).__name__}")
        return content

    @staticmethod
    def _usage_of(response: Any) -> Usage:
        usage = getattr(response, "usage", None)
        if usage is None:
            return Usage()
        get = usage.get if isinstance(usage, dict) else lambda k, d=0: getattr(usage, k, d)
        return Usage(int(get("prompt_tokens", 0) or 0), int(get("completion_tokens", 0) or 0))

    def _cost_of(self, response: Any, litellm: ModuleType,
                 usage: Usage) -> tuple[float, bool, str | None]:
        """Price a reply from litellm's local cost map; unknown model → (0.0, False, note)."""
        try:
            cost = float(litellm.completion_cost(completion_response=response))
        except Exception:  # noqa: BLE001 - litellm raises anything for a model it cannot price
            cost = 0.0
        if cost > 0:
            return cost, True, None
        if usage.total_tokens == 0:
            return 0.0, True, None
        # Zero for a non-empty reply: either a free model the map knows or one it does not.
        for name in (self.config.model, str(getattr(response, "model", "") or "")):
            if not name:
                continue
            try:
                info = litellm.get_model_info(model=name)
            except Exception:  # noqa: BLE001 - litellm raises anything for a model it does not know
                continue
            if info:
                return 0.0, True, None
        return 0.0, False, (f"no price for model {self.config.model!r} in litellm's local cost "
                            "map; counted as US$ 0")


def _short(text: str, limit: int = 300) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


@dataclass
class UsageTotals:
    """Sum of call records in the public ``{calls, tokens, cost_usd}`` shape (DESIGN.md §5)."""

    calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    cost_usd: float = 0.0
    failed_attempts: int = 0
    unknown_cost: bool = False
    notes: list[str] = field(default_factory=list)

    @classmethod
    def of(cls, records: Sequence[CallRecord]) -> UsageTotals:
        totals = cls()
        for r in records:
            if not r.ok:
                totals.failed_attempts += 1
                continue
            totals.calls += 1
            totals.prompt_tokens += r.prompt_tokens
            totals.completion_tokens += r.completion_tokens
            totals.cost_usd += r.cost_usd
            if not r.cost_known:
                totals.unknown_cost = True
                if r.note and r.note not in totals.notes:
                    totals.notes.append(r.note)
        return totals

    @property
    def tokens(self) -> int:
        return self.prompt_tokens + self.completion_tokens

    def public(self) -> dict[str, Any]:
        """``{"calls", "tokens", "cost_usd"}``: billed calls only (failed attempts cost 0)."""
        return {"calls": self.calls, "tokens": self.tokens, "cost_usd": round(self.cost_usd, 8)}
