"""Recovery orchestration: which planner answers a failure, and how far it is trusted.

INTERNALS.md §7 is the contract; this module implements the LLM side of it.
``recover(ctx)`` takes a :class:`RecoveryContext` (built by the service from the knowledge
base's verdict) and returns a :class:`RecoveryResult`. The knowledge base has *always* computed
a symbolic recovery already; it is the fallback of every LLM path.

Modes:

``symbolic``
    The verdict's symbolic recovery, unchanged. No LLM, no model loaded.
``llm`` — RECOVER, with the LLM-Modulo lesson applied (Kambhampati et al. 2024)
    The ontology-enhanced prompt (:func:`recover.llm.prompts.replanner_messages`) → the reply
    is grounded line by line (:class:`recover.llm.grounding.Grounder`) → the plan is checked by
    the sound verifier ``kb.validate_plan`` → when it fails, the *specific* failed step and its
    unmet precondition go back to the LLM, for at most ``max_rounds`` LLM calls in total → if no
    round validates, or the LLM is unreachable or over budget, the symbolic recovery is
    returned and ``reason`` says why. ``validated`` is true only for a plan the KB accepted:
    an LLM plan is never returned as validated on the LLM's word.
``llm_unvalidated`` — the paper's Ont-RePl
    Same prompt, one call, grounded, *not* validated (``validated: false``). No symbolic
    fallback: this mode exists to measure the paper's pipeline, so an LLM that fails yields an
    empty plan with the reason rather than a plan it did not make.
``llm_baseline`` — the paper's LLM-only baseline (LLM-RePl)
    REFLECT-style prompt without ontology knowledge (no strategies, no success condition, no
    admissible list: just primitives and objects), one call, grounded against the same action
    pool (the robot can only execute those), not validated. :func:`verify_step` is its
    LLM sub-goal verifier (LLM-SGV), which replaces Prolog detection in that mode.

Accounting: every LLM attempt is recorded (``calls``; failed attempts cost nothing), and the
totals are in ``llm`` in the public ``{calls, tokens, cost_usd}`` shape. The caller adds them
to the session's running total and passes that total back as ``spent_usd`` next time, which is
how the per-session budget (:class:`recover.llm.client.Budget`) holds across recoveries.

Everything here blocks (HTTP to the LLM, the embedding model, Prolog through the KB); the
service calls it from a worker thread.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal, NamedTuple, Protocol

from recover.actions import ActionError, parse_action
from recover.sessions.modes import MODES, Mode, ModeName

from ..llm.client import (
    DEFAULT_BUDGET_USD,
    Budget,
    BudgetExceeded,
    LLMCallFailed,
    LLMClient,
    LLMConfig,
    LLMError,
    LLMExtraMissing,
    UsageTotals,
)
from ..llm.grounding import (
    DEFAULT_THRESHOLD,
    PROPERTY_CAPABILITIES,
    Embedder,
    Grounder,
    GroundingResult,
    learn_capabilities,
    scene_action_pool,
)
from ..llm.prompts import (
    baseline_replanner_messages,
    parse_yes_no,
    replanner_messages,
    validation_feedback,
    verifier_messages,
)

__all__ = [
    "MODES",
    "KnowledgeBaseLike",
    "RecoveryContext",
    "RecoveryResult",
    "StepCheck",
    "recover",
    "verify_step",
]

_EXCERPT_CHARS = 800
#: Caps of an LLM reply (settings ``llm_max_reply_lines`` / ``llm_max_reply_bytes``): a
#: recovery plan is tens of lines; 20,000 lines took 156 s to ground and 22 MB to store.
DEFAULT_MAX_REPLY_LINES = 200
DEFAULT_MAX_REPLY_BYTES = 32_000


class KnowledgeBaseLike(Protocol):
    """The part of ``recover.kb.KnowledgeBase`` (INTERNALS §5) the orchestrator uses.

    ``class_info(name)`` is used too when present (its ``properties`` give the objects'
    capabilities for the grounding pool); a KB without it still works.
    """

    def validate_plan(self, sid: str, plan: list[dict[str, Any]]) -> Mapping[str, Any]: ...

    def admissible_actions(self, sid: str) -> list[str]: ...

    def strategies(self, failure_class: str) -> list[Mapping[str, Any]]: ...


@dataclass
class RecoveryContext:
    """Everything one recovery (or one baseline step check) needs (INTERNALS §7).

    ``symbolic`` is the verdict's ``recovery`` dict (``{strategy, instruction, plan,
    validated, reason, substitutions}``) or None. ``task`` has ``name``, ``goal``, ``success``
    and, when known, the original ``plan``. ``spent_usd`` is what the session spent on LLM calls
    so far and ``budget_usd`` its cap. ``llm`` says how to reach the LLM (None: not configured,
    every LLM mode then falls back or reports it). ``max_rounds`` bounds the LLM calls of one
    ``llm``-mode recovery and ``time_limit_s`` (None: only the per-call timeouts) its wall
    time, retries included — the robot is waiting. ``action``, ``previous_observation``, ``sound`` and
    ``action_success`` describe the step just executed (used by :func:`verify_step` and shown
    to the re-planner). ``embedder`` replaces the process-wide embedding model (tests).
    """

    kb: KnowledgeBaseLike
    session_id: str
    mode: Mode | ModeName
    failures: Sequence[Mapping[str, Any]]
    symbolic: Mapping[str, Any] | None
    remaining_plan: list[Any]
    task: Mapping[str, Any]
    humans: list[Mapping[str, Any]] = field(default_factory=list)
    observation: Mapping[str, Any] | None = None
    spent_usd: float = 0.0
    budget_usd: float = DEFAULT_BUDGET_USD
    llm: LLMConfig | None = None
    max_rounds: int = 3
    grounding_threshold: float = DEFAULT_THRESHOLD
    time_limit_s: float | None = None
    action: Any = None
    previous_observation: Mapping[str, Any] | None = None
    sound: str | None = None
    action_success: bool | None = None
    embedder: Embedder | None = None
    #: A grounded LLM plan longer than this is refused in every mode (None: no cap).
    max_plan_len: int | None = None
    #: An LLM reply is cut to this many lines and bytes before grounding and storing.
    max_reply_lines: int = DEFAULT_MAX_REPLY_LINES
    max_reply_bytes: int = DEFAULT_MAX_REPLY_BYTES


@dataclass
class RecoveryResult:
    """What a recovery produced (INTERNALS §7), JSON-ready through :meth:`to_dict`.

    ``plan`` is the new remaining plan as ``{"name", "args"}`` dicts. ``source`` is who made
    it. ``validated`` is true only if the knowledge base accepted exactly this plan. ``reason``
    says in words what happened (including any fallback). ``llm`` is ``{calls, tokens,
    cost_usd}`` for this recovery; ``calls`` lists every attempt (purpose, tokens, cost, error);
    ``rounds`` the LLM rounds: prompt excerpt, raw reply, grounding, validation, feedback.
    """

    strategy: str | None
    plan: list[dict[str, Any]]
    source: Literal["symbolic", "llm"]
    validated: bool
    reason: str
    llm: dict[str, Any] = field(default_factory=lambda: UsageTotals().public())
    rounds: list[dict[str, Any]] = field(default_factory=list)
    calls: list[dict[str, Any]] = field(default_factory=list)
    instruction: str | None = None
    substitutions: dict[str, str] = field(default_factory=dict)
    fallback: bool = False

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class StepCheck(NamedTuple):
    """The LLM sub-goal verifier's answer: unpacks as ``(ok, explanation, usage)``."""

    ok: bool
    explanation: str
    usage: dict[str, Any]


# --- helpers ---------------------------------------------------------------------------------
def _action_dicts(plan: Sequence[Any]) -> list[dict[str, Any]]:
    out = []
    for step in plan:
        try:
            out.append(parse_action(step).to_dict())
        except ActionError:
            continue
    return out


def _symbolic_result(ctx: RecoveryContext, *, reason: str | None = None,
                     client: LLMClient | None = None,
                     rounds: list[dict[str, Any]] | None = None) -> RecoveryResult:
    """The verdict's symbolic recovery; ``reason`` (why the LLM was not used) is prefixed."""
    sym = ctx.symbolic or {}
    plan = [dict(a) if isinstance(a, Mapping) else a for a in sym.get("plan") or []]  # unchanged
    sym_reason = str(sym.get("reason") or ("symbolic recovery" if plan else "no recovery found"))
    if reason is None:
        text = sym_reason
    elif plan:
        # (its own reason, when it has one; never "…: symbolic recovery" twice over)
        strategy = sym.get("strategy")
        text = f"{reason}; fell back to the symbolic recovery" + (
            f": {sym['reason']}" if sym.get("reason") else f" ({strategy})" if strategy else "")
    else:
        text = f"{reason}; no symbolic recovery to fall back on: {sym_reason}"
    result = RecoveryResult(
        strategy=sym.get("strategy"),
        plan=plan,
        source="symbolic",
        validated=sym.get("validated") is True,
        reason=text,
        rounds=rounds or [],
        instruction=sym.get("instruction"),
        substitutions=dict(sym.get("substitutions") or {}),
        fallback=reason is not None,
    )
    _account(result, client)
    return result


def _account(result: RecoveryResult, client: LLMClient | None) -> None:
    if client is None:
        return
    totals = UsageTotals.of(client.records)
    result.llm = totals.public()
    result.calls = [r.to_dict() for r in client.records]
    if totals.unknown_cost and totals.notes:
        result.reason += f" (cost: {totals.notes[0]})"


def _classes(observation: Mapping[str, Any] | None) -> dict[str, str]:
    return {str(o["id"]): str(o.get("class") or "") for o in (observation or {}).get("objects") or []
            if isinstance(o, Mapping) and "id" in o}


def _focus(ctx: RecoveryContext) -> list[str]:
    """Ids the plan is about, most relevant first (remaining plan, failures, success)."""
    ids: list[str] = []
    for f in ctx.failures:  # evidence: triples, or dicts such as {"state": ["mug_1", "dirty"]}
        ids.extend(_strings_in(f.get("evidence") or []))
    for a in _action_dicts(ctx.remaining_plan):
        ids.extend(a["args"])
    success = ctx.task.get("success") or {}
    ids.extend(str(k) for k in (success.get("states") or {}))
    for t in success.get("triples") or []:
        ids.extend(str(x) for x in t)
    return list(dict.fromkeys(ids))


def _strings_in(value: Any, depth: int = 0) -> list[str]:
    """Object ids mentioned in a JSON value; action texts contribute their arguments."""
    if depth > 5:
        return []
    if isinstance(value, str):
        try:
            return list(parse_action(value).args)
        except ActionError:
            return [value]
    if isinstance(value, Mapping):
        return [s for v in value.values() for s in _strings_in(v, depth + 1)]
    if isinstance(value, Sequence):
        return [s for v in value for s in _strings_in(v, depth + 1)]
    return []


def _strategies(ctx: RecoveryContext) -> list[dict[str, Any]]:
    """The ontology's strategies for the failure classes, by priority (paper: the LLM's guide)."""
    out: list[dict[str, Any]] = []
    seen: set[str] = set()
    for f in ctx.failures:
        cls = str(f.get("class") or "")
        try:
            found = list(ctx.kb.strategies(cls)) if cls else []
        except Exception:  # noqa: BLE001 - a KB hiccup must not cost the recovery its prompt
            found = []
        for s in sorted(found, key=lambda s: (s.get("priority") is None, s.get("priority") or 0)):
            key = str(s.get("id") or s.get("instruction"))
            if key in seen:
                continue
            seen.add(key)
            out.append({**dict(s), "failure": cls})
    sym = ctx.symbolic or {}
    if not out and sym.get("instruction"):
        out.append({"id": sym.get("strategy"), "instruction": sym.get("instruction")})
    return out


def _excerpt(messages: Sequence[Mapping[str, Any]]) -> str:
    text = str(messages[-1].get("content") or "") if messages else ""
    return text if len(text) <= _EXCERPT_CHARS else text[: _EXCERPT_CHARS - 1] + "…"


def _round_record(n: int, messages: Sequence[Mapping[str, Any]], raw: str | None,
                  grounding: GroundingResult | None, validation: Mapping[str, Any] | None,
                  client: LLMClient, first_record: int) -> dict[str, Any]:
    totals = UsageTotals.of(client.records[first_record:])
    return {
        "round": n,
        "prompt_excerpt": _excerpt(messages),
        "raw": raw,
        "grounded": [s.to_dict() for s in grounding.steps] if grounding else [],
        "validation": dict(validation) if validation is not None else None,
        "usage": {"prompt_tokens": totals.prompt_tokens,
                  "completion_tokens": totals.completion_tokens,
                  "cost_usd": round(totals.cost_usd, 8), "calls": totals.calls,
                  "failed_attempts": totals.failed_attempts},
    }


def _cap_reply(text: str, ctx: RecoveryContext) -> tuple[str, str | None]:
    """The reply cut to ``max_reply_bytes`` (on a character boundary) and
    ``max_reply_lines``, and a note saying what was dropped (None if nothing)."""
    notes: list[str] = []
    raw = text.encode("utf-8", "surrogatepass")
    if len(raw) > ctx.max_reply_bytes:
        text = raw[: ctx.max_reply_bytes].decode("utf-8", "ignore")
        notes.append(f"the reply had {len(raw)} bytes; only the first {ctx.max_reply_bytes} were read")
    lines = text.splitlines()
    if len(lines) > ctx.max_reply_lines:
        text = "\n".join(lines[: ctx.max_reply_lines])
        notes.append(f"only its first {ctx.max_reply_lines} lines were read")
    return text, ("; ".join(notes) if notes else None)


def _too_long(plan: Sequence[Any], ctx: RecoveryContext) -> str | None:
    """Why ``plan`` is refused for its length (``max_plan_len``), or None."""
    if ctx.max_plan_len is not None and len(plan) > ctx.max_plan_len:
        return (f"the LLM plan has {len(plan)} actions, more than the {ctx.max_plan_len} "
                "a plan may have")
    return None


def _past(deadline: float | None) -> bool:
    return deadline is not None and time.monotonic() >= deadline


def _deadline(ctx: RecoveryContext) -> float | None:
    return None if ctx.time_limit_s is None else time.monotonic() + max(0.0, ctx.time_limit_s)


def _new_client(ctx: RecoveryContext) -> LLMClient | None:
    if ctx.llm is None:
        return None
    return LLMClient(ctx.llm, budget=Budget(ctx.budget_usd, ctx.spent_usd))


def _action_pool(ctx: RecoveryContext, executable_now: Sequence[str]) -> list[str]:
    """Every action the scene affords (see :func:`recover.llm.grounding.scene_action_pool`).

    Object capabilities come from the ontology through ``kb.class_info`` (its ``properties``)
    when the KB offers it, and from every action already known to be possible: executable now,
    in the remaining plan, the original plan and the symbolic recovery.
    """
    classes = _classes(ctx.observation)
    known = [*executable_now, *ctx.remaining_plan, *(ctx.task.get("plan") or []),
             *((ctx.symbolic or {}).get("plan") or [])]
    caps = learn_capabilities(known)
    class_info = getattr(ctx.kb, "class_info", None)
    if callable(class_info):
        props_of: dict[str, set[str]] = {}
        for cls in sorted({c for c in classes.values() if c}):
            try:
                info = class_info(cls)
            except Exception:  # noqa: BLE001 - an unknown class is just one without ontology capabilities
                continue
            props_of[cls] = {PROPERTY_CAPABILITIES[p] for p in (info or {}).get("properties") or []
                             if p in PROPERTY_CAPABILITIES}
        for obj, cls in classes.items():
            caps.setdefault(obj, set()).update(props_of.get(cls, set()))
    objects = list(classes) + sorted(set(caps) - set(classes))
    pool = [str(a) for a in scene_action_pool(objects, caps)]
    for step in known:  # anything known to be possible stays, even if its objects are unusual
        try:
            text = str(parse_action(step))
        except ActionError:
            continue
        if text not in pool:
            pool.append(text)
    return pool


def _grounder(ctx: RecoveryContext, pool: Sequence[str]) -> Grounder:
    return Grounder(pool, classes=_classes(ctx.observation), focus=_focus(ctx),
                    threshold=ctx.grounding_threshold, embedder=ctx.embedder)


# --- recover ---------------------------------------------------------------------------------
def recover(ctx: RecoveryContext) -> RecoveryResult:
    """Produce the recovery plan for ``ctx.failures`` in ``ctx.mode`` (see the module doc)."""
    if ctx.mode not in MODES:
        raise ValueError(f"unknown recovery mode {ctx.mode!r}; one of {', '.join(MODES)}")
    mode = Mode(ctx.mode)
    if mode is Mode.SYMBOLIC:
        return _symbolic_result(ctx)
    if mode is Mode.LLM:
        return _recover_validated(ctx)
    return _recover_unvalidated(ctx)


def _recover_validated(ctx: RecoveryContext) -> RecoveryResult:
    client = _new_client(ctx)
    if client is None:
        return _symbolic_result(ctx, reason="no LLM configured")
    if client.budget.exhausted:
        return _symbolic_result(
            ctx, client=client,
            reason=f"LLM budget exhausted (US$ {client.budget.spent_usd:.4f} of "
                   f"US$ {client.budget.limit_usd:.2f}), no LLM call made")
    try:
        now = list(ctx.kb.admissible_actions(ctx.session_id))
    except Exception as exc:  # noqa: BLE001 - a KB failure falls back to the symbolic recovery, with its reason
        return _symbolic_result(ctx, client=client,
                                reason=f"admissible actions unavailable ({exc})")
    pool = _action_pool(ctx, now)
    grounder = _grounder(ctx, pool)
    messages: list[dict[str, Any]] = replanner_messages(
        task=ctx.task, failures=ctx.failures, strategies=_strategies(ctx),
        observation=ctx.observation, remaining_plan=ctx.remaining_plan, admissible=pool,
        executable_now=now, humans=ctx.humans, last_action=ctx.action,
    )
    rounds: list[dict[str, Any]] = []
    max_rounds = max(1, int(ctx.max_rounds))
    deadline = _deadline(ctx)
    last_problem = "no round was run"
    for n in range(1, max_rounds + 1):
        first_record = len(client.records)
        try:
            reply = client.complete(messages, purpose=f"replan round {n}", deadline=deadline)
        except BudgetExceeded as exc:
            return _symbolic_result(ctx, client=client, rounds=rounds,
                                    reason=f"round {n}: {exc}")
        except LLMCallFailed as exc:
            rounds.append(_round_record(n, messages, None, None, None, client, first_record))
            return _symbolic_result(ctx, client=client, rounds=rounds,
                                    reason=f"round {n}: {exc} ({exc.kind})")
        except LLMExtraMissing as exc:
            return _symbolic_result(ctx, client=client, rounds=rounds, reason=str(exc))
        text, cut = _cap_reply(reply.text, ctx)
        try:
            grounding = grounder.ground(text)
        except LLMExtraMissing as exc:
            rounds.append(_round_record(n, messages, text, None, None, client, first_record))
            return _symbolic_result(ctx, client=client, rounds=rounds,
                                    reason=f"cannot ground free-text steps: {exc}")
        plan = grounding.plan
        rejected = [(s.text, s.reason or "no match") for s in grounding.rejected]
        validation: Mapping[str, Any] | None = None
        if (long := _too_long(plan, ctx)) is not None:
            rounds.append(_round_record(n, messages, text, grounding, None, client, first_record))
            return _symbolic_result(ctx, client=client, rounds=rounds,
                                    reason=f"round {n}: {long}")
        if _past(deadline):
            rounds.append(_round_record(n, messages, text, grounding, None, client, first_record))
            return _symbolic_result(
                ctx, client=client, rounds=rounds,
                reason=f"the LLM recovery time limit ({ctx.time_limit_s:g} s) was reached "
                       f"in round {n}")
        if plan:
            try:
                validation = ctx.kb.validate_plan(ctx.session_id, plan)
            except Exception as exc:  # noqa: BLE001 - the verifier failing is not the LLM's fault: stop
                rounds.append(_round_record(n, messages, text, grounding,
                                            {"valid": False, "error": str(exc)}, client,
                                            first_record))
                return _symbolic_result(ctx, client=client, rounds=rounds,
                                        reason=f"plan validation failed to run ({exc})")
        record = _round_record(n, messages, text, grounding, validation, client,
                               first_record)
        if cut:
            record["truncated"] = cut
        rounds.append(record)
        if validation is not None and validation.get("valid") is True:
            reason = f"LLM plan validated in round {n} of at most {max_rounds}"
            if rejected:
                reason += f"; {len(rejected)} line(s) matched no admissible action and were dropped"
            if cut:
                reason += f"; {cut}"
            result = RecoveryResult(
                strategy=_strategy_name(ctx), plan=plan, source="llm", validated=True,
                reason=reason, rounds=rounds, instruction=_instruction(ctx),
            )
            _account(result, client)
            return result
        if not plan:
            last_problem = f"no line of the reply grounded to an admissible action ({len(rejected)} rejected)"
        else:
            k = validation.get("failed_step") if validation else None
            last_problem = (f"step {k} invalid: " if k is not None else "invalid: ") + str(
                (validation or {}).get("reason") or "rejected by the validator")
        if n < max_rounds:
            feedback = validation_feedback(validation, plan, rejected=rejected, empty=not plan)
            record["feedback"] = feedback
            messages = [*messages, {"role": "assistant", "content": text},
                        {"role": "user", "content": feedback}]
    return _symbolic_result(
        ctx, client=client, rounds=rounds,
        reason=f"LLM plan not valid after {max_rounds} round(s) (last: {last_problem})")


def _recover_unvalidated(ctx: RecoveryContext) -> RecoveryResult:
    baseline = Mode(ctx.mode).llm_detects
    label = "llm_baseline (LLM-RePl)" if baseline else "llm_unvalidated (Ont-RePl)"
    strategy = None if baseline else _strategy_name(ctx)

    def empty(reason: str, client: LLMClient | None,
              rounds: list[dict[str, Any]] | None = None) -> RecoveryResult:
        result = RecoveryResult(strategy=strategy, plan=[], source="llm", validated=False,
                                reason=f"{label}: {reason}; no recovery plan", rounds=rounds or [])
        _account(result, client)
        return result

    client = _new_client(ctx)
    if client is None:
        return empty("no LLM configured", None)
    try:
        now = list(ctx.kb.admissible_actions(ctx.session_id))
    except Exception as exc:  # noqa: BLE001 - a KB failure is reported in the empty result
        return empty(f"admissible actions unavailable ({exc})", client)
    pool = _action_pool(ctx, now)
    if baseline:
        explanation = "; ".join(str(f.get("explanation")) for f in ctx.failures
                                if f.get("explanation")) or None
        messages = baseline_replanner_messages(
            task=ctx.task, observation=ctx.observation, remaining_plan=ctx.remaining_plan,
            failure_explanation=explanation, last_action=ctx.action)
    else:
        messages = replanner_messages(
            task=ctx.task, failures=ctx.failures, strategies=_strategies(ctx),
            observation=ctx.observation, remaining_plan=ctx.remaining_plan,
            admissible=pool, executable_now=now, humans=ctx.humans, last_action=ctx.action)
    try:
        reply = client.complete(messages, purpose="replan (unvalidated)", deadline=_deadline(ctx))
    except LLMError as exc:
        return empty(str(exc), client)
    text, cut = _cap_reply(reply.text, ctx)
    try:
        grounding = _grounder(ctx, pool).ground(text)
    except LLMExtraMissing as exc:
        return empty(f"cannot ground free-text steps: {exc}", client,
                     [_round_record(1, messages, text, None, None, client, 0)])
    rounds = [_round_record(1, messages, text, grounding, None, client, 0)]
    if cut:
        rounds[0]["truncated"] = cut
    plan = grounding.plan
    if not plan:
        return empty("no line of the reply grounded to an admissible action", client, rounds)
    if (long := _too_long(plan, ctx)) is not None:
        return empty(long, client, rounds)
    reason = f"{label}: LLM plan grounded, not validated"
    if cut:
        reason += f"; {cut}"
    if grounding.rejected:
        reason += f"; {len(grounding.rejected)} line(s) matched no admissible action and were dropped"
    result = RecoveryResult(strategy=strategy, plan=plan, source="llm", validated=False,
                            reason=reason, rounds=rounds,
                            instruction=None if baseline else _instruction(ctx))
    _account(result, client)
    return result


def _strategy_name(ctx: RecoveryContext) -> str | None:
    sym = ctx.symbolic or {}
    if sym.get("strategy"):
        return str(sym["strategy"])
    strategies = _strategies(ctx)
    return str(strategies[0].get("id")) if strategies and strategies[0].get("id") else None


def _instruction(ctx: RecoveryContext) -> str | None:
    sym = ctx.symbolic or {}
    if sym.get("instruction"):
        return str(sym["instruction"])
    strategies = _strategies(ctx)
    return str(strategies[0].get("instruction")) if strategies else None


# --- the baseline's sub-goal verifier -----------------------------------------------------------
def verify_step(ctx: RecoveryContext) -> StepCheck:
    """LLM-SGV: ask the LLM whether the step ``ctx.action`` achieved its sub-goal.

    Returns ``(ok, explanation, usage)`` with ``usage`` = ``{calls, tokens, cost_usd}``. When
    the LLM cannot answer (not configured, over budget, unreachable, neither Yes nor No) the
    step counts as a success and the explanation says why — the baseline then behaves like a
    verifier that missed the failure, which is what the paper measured; it never stalls the
    robot.
    """
    client = _new_client(ctx)
    if client is None:
        return StepCheck(True, "not verified: no LLM configured", UsageTotals().public())
    messages = verifier_messages(
        task=ctx.task, action=ctx.action, observation_before=ctx.previous_observation,
        observation_after=ctx.observation, sound=ctx.sound, action_success=ctx.action_success)
    try:
        reply = client.complete(messages, purpose="verify step", deadline=_deadline(ctx))
    except LLMError as exc:
        return StepCheck(True, f"not verified: {exc}", UsageTotals.of(client.records).public())
    usage = UsageTotals.of(client.records).public()
    ok, explanation = parse_yes_no(_cap_reply(reply.text, ctx)[0])
    if ok is None:
        short = " ".join(reply.text.split())[:120]
        return StepCheck(True, f"not verified: the verifier answered neither Yes nor No ({short!r})",
                         usage)
    if not explanation:
        explanation = "the sub-goal was achieved" if ok else "the sub-goal was not achieved"
    return StepCheck(ok, explanation, usage)
