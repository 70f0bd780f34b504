"""The step pipeline: one step (or observation) of a session judged, and the next state.

:meth:`StepPipeline.judge` takes a stored session and one validated request and returns
a :class:`StepOutcome` — the verdict to answer, the session's next state and the event to
log — without touching the store: the session service (``service.py``) holds the lock,
brings the KB up to the log first and appends the outcome after. The stages, in order:

1. **plan**: an action equal to the head of the remaining plan pops it; any other action is
   a deviation (the plan is kept and the verdict says ``deviated``). Product names the
   session has bound are mapped to the perceived ids first.
2. **judge**: ``kb.step`` / ``kb.observe`` (one Prolog call) → a typed
   :class:`recover.kb.Verdict`; new product bindings rewrite the remaining plan.
3. **baseline detection** (``llm_baseline`` only): the LLM sub-goal verifier replaces the
   Prolog failures.
4. **recover** on failure (:data:`recover.sessions.modes.Mode`): the KB's symbolic recovery,
   or the orchestrator's for the LLM modes; a failure while a recovery runs is a nested one
   (depth + 1), bounded by ``max_recovery_depth``.
5. **explain**: a sentence for the person near the robot (LLM-phrased only for failures).
6. **next state**: remaining plan, counters, cost, latency, nesting, bindings.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from recover.actions import Action, action_view
from recover.api.errors import RecoverAPIError, kb_error
from recover.kb import FailureResult, Verdict
from recover.settings import Settings
from recover.store import SessionRecord

from . import views
from .modes import Mode
from .results import Recovery, Usage, add_usage

__all__ = ["StepInput", "StepOutcome", "StepPipeline", "Position", "advance", "call_kb",
           "initial_state", "next_state", "EXPLAIN_TIMEOUT_S"]

log = logging.getLogger("recover.api")

#: An LLM-phrased explanation of a failure waits at most this long (one attempt, no retry);
#: the template is used past it.
EXPLAIN_TIMEOUT_S = 5.0

T = TypeVar("T")


def call_kb(what: str, fn: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """Call the KB, turning its typed errors into API errors (``api/errors.py``'s table)."""
    try:
        return fn(*args, **kwargs)
    except RecoverAPIError:
        raise
    except Exception as exc:
        raise kb_error(what, exc) from exc


def initial_state(plan: list[dict[str, Any]], budget: float) -> dict[str, Any]:
    """The state of a new session (stored beside its log, updated by every event)."""
    return {
        "remaining": plan,
        "steps": 0,
        "done": False,
        "last_status": None,
        "failures": 0,
        "cost": {"llm_calls": 0, "tokens": 0, "cost_usd": 0.0, "budget_usd": budget},
        "latency": {"count": 0, "total_ms": 0.0, "max_ms": 0.0},
        "recovery": {"depth": 0, "left": 0},
    }


@dataclass(frozen=True)
class StepInput:
    """One validated request: a step (``action`` set) or an observation (``action`` None)."""

    kind: str
    action: Action | None
    action_success: bool | None
    sound: str | None
    observation: dict[str, Any]


@dataclass
class StepOutcome:
    """What a judged request produced: the answer, the next state and the event to log."""

    verdict: dict[str, Any]          # VerdictOut (views.verdict)
    state: dict[str, Any]            # the session's next state
    event_data: dict[str, Any]       # the log entry's data (the request and its verdict)
    failures: list[dict[str, Any]]
    recovery: dict[str, Any] | None
    usage: Usage | None
    latency_ms: float


def _bind_plan(plan: Sequence[dict[str, Any]], bindings: Mapping[str, str]) -> list[dict[str, Any]]:
    """The plan with product names replaced by the perceived ids they are bound to."""
    return [{"name": a["name"], "args": [bindings.get(x, x) for x in a["args"]]} for a in plan]


def _recovery_steps(new: Sequence[Any], old: Sequence[Any]) -> int:
    """How many steps of ``new`` come before it rejoins ``old`` (their common suffix):
    while they run, the robot is inside a recovery and a failure there is a nested one."""
    k = 0
    while k < min(len(new), len(old)) and new[len(new) - 1 - k] == old[len(old) - 1 - k]:
        k += 1
    return len(new) - k


def next_state(state: Mapping[str, Any], remaining: list[dict[str, Any]], steps: int,
               status: str, failures: int, usage: Usage | None, latency_ms: float,
               ) -> dict[str, Any]:
    """The counters, cost and latency after one more event."""
    cost = dict(state["cost"])
    if usage:
        cost["llm_calls"] += usage.calls
        cost["tokens"] += usage.tokens
        cost["cost_usd"] = round(cost["cost_usd"] + usage.cost_usd, 8)
    lat = dict(state["latency"])
    lat["count"] += 1
    lat["total_ms"] = round(lat["total_ms"] + latency_ms, 3)
    lat["max_ms"] = round(max(lat["max_ms"], latency_ms), 3)
    return {
        "remaining": remaining, "steps": steps,
        "done": not remaining and status == "success", "last_status": status,
        "failures": state["failures"] + failures, "cost": cost, "latency": lat,
    }


@dataclass
class Position:
    """Where a request leaves the session's plan before the KB judges it (stage 1)."""

    action: dict[str, Any] | None     # the executed action, bound product names mapped
    remaining: list[dict[str, Any]]   # the remaining plan after it
    deviated: bool                    # it was not the head of the remaining plan
    steps: int                        # actions executed so far, this one included
    nesting: dict[str, int]           # {"depth", "left"}: the recovery the robot is inside
    in_recovery: bool                 # it was inside one when this request came
    bindings: dict[str, str]          # product bindings known so far


def advance(state: Mapping[str, Any], action: Action | None) -> Position:
    """Stage 1: an action equal to the head of the remaining plan pops it, any other is a
    deviation; a step taken inside a recovery counts down what is left of it."""
    remaining: list[dict[str, Any]] = list(state["remaining"])
    bound: dict[str, str] = dict(state.get("bindings") or {})
    act = action.to_dict() if action is not None else None
    deviated = False
    if act is not None and bound:
        # the client may still call a product by the plan's name for it
        act = {"name": act["name"], "args": [bound.get(x, x) for x in act["args"]]}
    if act is not None:
        if remaining and remaining[0] == act:
            remaining.pop(0)
        else:
            deviated = True
    steps = state["steps"] + (1 if act is not None else 0)
    # Nesting (DESIGN.md §1): inside a recovery plan, a failure is a nested one.
    nesting = dict(state.get("recovery") or {"depth": 0, "left": 0})
    in_recovery = nesting["left"] > 0
    if act is not None and in_recovery:
        nesting["left"] -= 1
    return Position(act, remaining, deviated, steps, nesting, in_recovery, bound)


class StepPipeline:
    """Judges one request of a session (blocking; the caller holds the session's lock)."""

    def __init__(self, *, kb: Any, settings: Settings,
                 previous_observation: Callable[[SessionRecord], dict[str, Any] | None]) -> None:
        self.kb = kb
        self.settings = settings
        self._previous_observation = previous_observation

    # -- the pipeline -----------------------------------------------------------------------
    def judge(self, rec: SessionRecord, inp: StepInput, t0: float,
              on_verdict: Callable[[], None] = lambda: None) -> StepOutcome:
        """Run the stages of the module doc; ``on_verdict`` is called once the KB has
        recorded the event (from then on a failure leaves the KB ahead of the log)."""
        sid, state = rec.id, rec.state
        mode = Mode(rec.doc["mode"])
        pos = advance(state, inp.action)
        act, remaining, bound, rstate = pos.action, pos.remaining, pos.bindings, pos.nesting
        steps, deviated, in_recovery = pos.steps, pos.deviated, pos.in_recovery

        kb_plan = list(remaining)   # as sent: a replay must bind the products again
        verdict: Verdict
        if act is not None:
            verdict = call_kb("step", self.kb.step, sid, action=act,
                              action_success=inp.action_success, sound=inp.sound,
                              observation=inp.observation, plan=remaining)
        else:
            verdict = call_kb("observe", self.kb.observe, sid, inp.observation, remaining)
        on_verdict()
        if verdict.bindings:
            # DESIGN §4: products the plan named are bound to what was perceived;
            # the plan the session follows uses the perceived ids from now on.
            bound.update(verdict.bindings)
            remaining = _bind_plan(remaining, verdict.bindings)
        # the KB says 0 for "now": the step it was judged at
        found = [dataclasses.replace(f, step=f.step or steps) for f in verdict.failures]
        note: str | None = None
        usage: Usage | None = None
        ctx_extra: dict[str, Any] = {
            "observation": inp.observation, "action": act, "sound": inp.sound,
            "action_success": inp.action_success,
            # one LLM deadline per step: the baseline's verifier and the recovery share it
            "llm_until": time.monotonic() + self.settings.llm_deadline_s}
        if mode.llm_detects and act is not None:
            ctx_extra["previous_observation"] = self._previous_observation(rec)
            found, note, usage = self._baseline_verify(rec, found, remaining, ctx_extra)
            ctx_extra["spent_now"] = usage.cost_usd if usage else 0.0

        recovery: Recovery | None = None
        new_remaining = remaining
        depth = rstate["depth"] if in_recovery else 0
        failures: list[dict[str, Any]] = []
        if found:
            depth += 1
            failures = [views.failure(f, depth=depth) for f in found]
            if depth > self.settings.max_recovery_depth:
                recovery = Recovery.none(
                    f"nested failure at depth {depth}: the recovery depth bound "
                    f"({self.settings.max_recovery_depth}) is reached")
            else:
                recovery, new_remaining, rec_usage = self._recover(
                    rec, mode, verdict, failures, remaining, ctx_extra, note)
                usage = add_usage(usage, rec_usage)
            if recovery.adopted:
                rstate = {"depth": depth, "left": _recovery_steps(new_remaining, remaining)}
        if rstate["left"] <= 0:
            rstate = {"depth": 0, "left": 0}
        recovery_out = views.recovery(recovery) if recovery is not None else None
        explanation, ex_usage = self._explanation(rec, act, failures, recovery_out,
                                                  inp.observation, usage)
        usage = add_usage(usage, ex_usage)
        latency_ms = (time.perf_counter() - t0) * 1000.0
        status = "failure" if failures else "success"
        finished = not new_remaining and (
            status == "success" or bool(recovery is not None and recovery.adopted))
        seq = rec.seq + 1
        out = {
            "session_id": sid,
            "event": verdict.event or f"e{seq}",
            "step": steps,
            "status": status,
            "failures": failures,
            "recovery": recovery_out,
            "next_action": action_view(new_remaining[0]) if new_remaining else None,
            "remaining_plan": views.actions(new_remaining),
            "done": finished,
            "deviated": deviated,
            "recovery_depth": depth,
            "explanation": explanation,
            "bindings": dict(verdict.bindings),
            "latency_ms": round(latency_ms, 3),
        }
        new_state = next_state(state, new_remaining, steps, status, len(failures), usage,
                               latency_ms)
        new_state["done"] = finished
        new_state["recovery"] = rstate
        if bound:
            new_state["bindings"] = bound
        data = {"action": act, "action_success": inp.action_success, "sound": inp.sound,
                "observation": inp.observation, "kb_plan": kb_plan, "verdict": out}
        return StepOutcome(out, new_state, data, failures, recovery_out, usage, latency_ms)

    # -- explanation --------------------------------------------------------------------------
    def _explanation(self, rec: SessionRecord, act: dict[str, Any] | None,
                     failures: list[dict[str, Any]], recovery: dict[str, Any] | None,
                     observation: Mapping[str, Any], usage: Usage | None,
                     ) -> tuple[str, Usage | None]:
        """A sentence for the person near the robot: a template (instant, free, never
        missing), rephrased by the LLM for a failure when configured. A success is never
        delayed by an LLM."""
        from recover.llm.explain import explain_failure, explain_step

        client = None
        if failures and self.settings.explain_with_llm and self.settings.llm_configured:
            from recover.llm.client import Budget, LLMClient, LLMConfig

            spent = float(rec.state["cost"]["cost_usd"]) + (usage.cost_usd if usage else 0.0)
            cfg = LLMConfig.from_settings(
                self.settings, max_retries=0,
                timeout_s=min(self.settings.llm_timeout_s, EXPLAIN_TIMEOUT_S))
            client = LLMClient(cfg, budget=Budget(float(self.settings.llm_budget_usd), spent))
        classes = {str(o.get("id")): str(o.get("class")) for o in observation.get("objects") or []
                   if isinstance(o, Mapping)}
        if failures:
            ex = explain_failure(failures[0], recovery=recovery, client=client)
        elif act is not None:
            ex = explain_step(act, classes=classes, client=client)
        else:
            return "All is well: nothing in this observation needs attention.", None
        return ex.text, (Usage.of(ex.llm) if ex.llm and ex.llm.get("calls") else None)

    # -- recovery ---------------------------------------------------------------------------
    def _recover(
        self, rec: SessionRecord, mode: Mode, verdict: Verdict, failures: list[dict[str, Any]],
        remaining: list[dict[str, Any]], ctx_extra: dict[str, Any], note: str | None,
    ) -> tuple[Recovery, list[dict[str, Any]], Usage | None]:
        """Pick the recovery: the KB's symbolic one, or the orchestrator's for LLM modes.

        Returns (the recovery, the new remaining plan, LLM usage of this recovery or None).
        """
        symbolic = verdict.recovery
        chosen: Any = symbolic
        fallback_reason: str | None = None
        if mode.uses_llm:
            chosen, fallback_reason = self._orchestrate(rec, mode, failures, verdict, remaining,
                                                        ctx_extra)
        if chosen is None:
            reason = "no recovery strategy applies"
            if fallback_reason:
                reason = f"{fallback_reason}; no symbolic recovery either"
            return Recovery.none(reason), remaining, None
        made = (Recovery.from_kb(chosen, adopted=False) if symbolic is not None and chosen is symbolic
                else Recovery.from_orchestrator(chosen, adopted=False))
        plan, validated = made.plan, made.validated
        # A validated recovery may be empty: nothing is left to do (the vegan's egg is left
        # out and what remains of the task already holds). It is adopted and ends the task.
        adoptable = validated or (bool(plan) and not mode.validates)
        reasons = [r for r in (made.reason, fallback_reason, note) if r]
        if not plan and validated and not reasons:
            reasons.append("nothing is left to do: the success condition holds without the "
                           "remaining steps")
        if not plan and not reasons:
            reasons.append("no recovery plan found")
        made = dataclasses.replace(made, adopted=adoptable,
                                   reason="; ".join(dict.fromkeys(reasons)) or None)
        plan_dicts = [a.to_dict() for a in plan]
        return made, (plan_dicts if adoptable else remaining), (made.llm or None)

    def _context(self, rec: SessionRecord, mode: Mode, failures: list[dict[str, Any]],
                 symbolic: Mapping[str, Any] | None, remaining: list[dict[str, Any]],
                 ctx_extra: dict[str, Any]) -> Any:
        """The orchestrator's RecoveryContext (INTERNALS.md §7)."""
        from recover.recovery import orchestrator  # lazy: optional LLM extras behind it

        llm = None
        if self.settings.llm_configured:
            from recover.llm.client import LLMConfig

            llm = LLMConfig.from_settings(self.settings)
        task = rec.doc["task"]
        return orchestrator.RecoveryContext(
            kb=self.kb, session_id=rec.id, mode=mode, failures=failures,
            symbolic=symbolic, remaining_plan=remaining,
            task={"name": task["name"], "goal": task.get("goal"), "success": task.get("success"),
                  "plan": task["plan"]},
            humans=rec.doc["humans"], observation=ctx_extra.get("observation"),
            spent_usd=float(rec.state["cost"]["cost_usd"]) + ctx_extra.get("spent_now", 0.0),
            budget_usd=float(self.settings.llm_budget_usd), llm=llm,
            max_rounds=self.settings.llm_max_rounds, action=ctx_extra.get("action"),
            time_limit_s=max(0.05, ctx_extra.get("llm_until", time.monotonic()
                                                 + self.settings.llm_deadline_s)
                             - time.monotonic()),
            max_plan_len=self.settings.max_plan_len,
            max_reply_lines=self.settings.llm_max_reply_lines,
            max_reply_bytes=self.settings.llm_max_reply_bytes,
            previous_observation=ctx_extra.get("previous_observation"),
            sound=ctx_extra.get("sound"), action_success=ctx_extra.get("action_success"),
        )

    def _orchestrate(self, rec: SessionRecord, mode: Mode, failures: list[dict[str, Any]],
                     verdict: Verdict, remaining: list[dict[str, Any]],
                     ctx_extra: dict[str, Any]) -> tuple[Any, str | None]:
        """Ask ``recover.recovery.orchestrator.recover``; fall back to symbolic if unusable.

        Returns (an orchestrator RecoveryResult, or the KB's RecoveryPlan on a fallback,
        or None; the reason of the fallback)."""
        symbolic = verdict.recovery
        try:
            from recover.recovery import orchestrator

            result = orchestrator.recover(self._context(
                rec, mode, failures, symbolic.to_dict() if symbolic is not None else None,
                remaining, ctx_extra))
        except ImportError as exc:
            return symbolic, (f"LLM recovery unavailable ({exc}): symbolic recovery used")
        except Exception as exc:  # an LLM-side bug must not cost the robot its recovery
            log.warning("LLM recovery failed: %s", exc, exc_info=True)
            return symbolic, f"LLM recovery failed ({type(exc).__name__}): symbolic recovery used"
        return result, None

    def _baseline_verify(
        self, rec: SessionRecord, found: list[FailureResult],
        remaining: list[dict[str, Any]], ctx_extra: dict[str, Any],
    ) -> tuple[list[FailureResult], str | None, Usage | None]:
        """llm_baseline: the LLM sub-goal verifier replaces the Prolog detection.

        Returns (failures, note, LLM usage). Without a usable verifier the Prolog verdict
        stands and the note says so.
        """
        mode = Mode(rec.doc["mode"])
        try:
            from recover.recovery import orchestrator

            ok, explanation, usage = orchestrator.verify_step(self._context(
                rec, mode, [views.failure(f) for f in found], None, remaining, ctx_extra))
        except (ImportError, AttributeError) as exc:
            return found, f"LLM verifier unavailable ({exc}): Prolog detection used", None
        except Exception as exc:
            log.warning("LLM verifier failed: %s", exc, exc_info=True)
            return (found, f"LLM verifier failed ({type(exc).__name__}): Prolog detection used",
                    None)
        used = Usage.of(usage) if usage else None
        if ok:
            return [], None, used
        return [FailureResult(cls="Failure", categories=(), explanation=str(explanation),
                              evidence=[], step=None)], None, used
