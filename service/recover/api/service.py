"""The session logic of the service (INTERNALS.md §7), between the routes and the KB.

The service owns each session's *remaining plan*:

* ``create``: validate, create the KB session, and when an initial observation is given run
  ``kb.plan_check``; a validated repaired plan is adopted (the session follows it).
* ``step``: an action equal to the head of the remaining plan pops it; any other action is a
  deviation (the plan is kept and the event says so). ``kb.step`` judges the step; on a
  failure the recovery plan (already spliced into what was left) *becomes* the remaining
  plan. ``next_action`` is its head, ``done`` means empty plan and a successful verdict.
* ``observe``: the same with no action.

Every accepted request is appended to the store together with the verdict it got *before*
the answer is returned. The KB's Prolog state is a cache of the log: after a restart a
session is rebuilt on first use by replaying its log through the KB with recovery switched
off (no LLM calls, deterministic verdicts); recoveries, LLM ones included, are read back
from the log, never recomputed.

Requests of one session are serialised by a per-session lock (two robots posting to the
same session at once would otherwise interleave); different sessions run concurrently and
meet only in the KB worker thread. Every method here is blocking: routes call it from
FastAPI's thread pool, never on the event loop.
"""

from __future__ import annotations

import logging
import threading
import time
import uuid
import weakref
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from recover.actions import Action, action_view, parse_action
from recover.api import schemas
from recover.api.errors import (
    Busy,
    ClassNotFound,
    Conflict,
    InvalidInput,
    KnowledgeBaseError,
    NotFound,
    RecoverAPIError,
    ServiceUnavailable,
    SessionNotFound,
)
from recover.api.metrics import Metrics
from recover.api.validation import MAX_GOAL_LEN, Checker, Vocabulary
from recover.vocabulary import install_vocabulary
from recover.settings import Settings
from recover.store import (
    EventRecord,
    SessionExistsError,
    SessionGoneError,
    SessionRecord,
    StaleSessionError,
    Store,
)

log = logging.getLogger("recover.api")

SOURCES = ("symbolic", "llm")

#: An LLM-phrased explanation of a failure waits at most this long (one attempt, no retry);
#: the template is used past it.
EXPLAIN_TIMEOUT_S = 5.0

#: Modes that consult the LLM orchestrator on a failure.
LLM_MODES = frozenset({"llm", "llm_unvalidated", "llm_baseline"})


def _get(obj: Any, key: str, default: Any = None) -> Any:
    """Read a field of a dict or of an object (dataclass, pydantic model)."""
    if isinstance(obj, Mapping):
        return obj.get(key, default)
    return getattr(obj, key, default)


def _plan_dicts(plan: Sequence[Any]) -> list[dict[str, Any]]:
    return [parse_action(a, max_id_len=10**6).to_dict() for a in plan]


def _views(plan: Sequence[Any]) -> list[dict[str, Any]]:
    return [action_view(a) for a in plan]


def _kb_unchanged(exc: BaseException) -> bool:
    """Whether ``exc`` (or its cause) is a refusal the KB reported after rolling its
    transaction back, so the session's Prolog state is still the log's."""
    seen = 0
    while exc is not None and seen < 5:
        if getattr(exc, "state_unchanged", False):
            return True
        exc = exc.__cause__  # type: ignore[assignment]
        seen += 1
    return False


def _failure_view(f: Mapping[str, Any]) -> dict[str, Any]:
    evidence = f.get("evidence", [])
    return {
        "class": str(f.get("class", "Failure")),
        "categories": [str(c) for c in (f.get("categories") or [])],
        "explanation": str(f.get("explanation") or f.get("class") or "failure"),
        "evidence": evidence if evidence is not None else [],
        "step": f.get("step") if isinstance(f.get("step"), int) else None,
    }


def _usage(value: Any) -> dict[str, Any]:
    return {
        "calls": int(_get(value, "calls", 0) or 0),
        "tokens": int(_get(value, "tokens", 0) or 0),
        "cost_usd": float(_get(value, "cost_usd", 0.0) or 0.0),
    }


def _recovery_view(rec: Any, *, source: str = "symbolic", adopted: bool) -> dict[str, Any]:
    """A KB recovery or an orchestrator RecoveryResult → the RecoveryOut dict."""
    plan = _get(rec, "plan") or []
    subs = _get(rec, "substitutions") or {}
    return {
        "strategy": _get(rec, "strategy"),
        "instruction": _get(rec, "instruction"),
        "plan": _views(plan),
        "source": given if (given := _get(rec, "source", source)) in SOURCES else source,
        "validated": bool(_get(rec, "validated", False)),
        "reason": _get(rec, "reason") or None,
        "substitutions": {str(k): str(v) for k, v in dict(subs).items()},
        "llm": _usage(_get(rec, "llm") or {}),
        "rounds": [dict(r) if isinstance(r, Mapping) else {"round": str(r)}
                   for r in (_get(rec, "rounds") or [])],
        "adopted": adopted,
    }


def _add_usage(a: dict[str, Any] | None, b: dict[str, Any] | None) -> dict[str, Any] | None:
    if a is None or b is None:
        return a or b
    return {"calls": a["calls"] + b["calls"], "tokens": a["tokens"] + b["tokens"],
            "cost_usd": a["cost_usd"] + b["cost_usd"]}


def _no_recovery(reason: str) -> dict[str, Any]:
    return {
        "strategy": None, "instruction": None, "plan": [], "source": "symbolic",
        "validated": False, "reason": reason, "substitutions": {},
        "llm": {"calls": 0, "tokens": 0, "cost_usd": 0.0}, "rounds": [], "adopted": False,
    }


def _initial_state(plan: list[dict[str, Any]], budget: float) -> dict[str, Any]:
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


def _explain(act: dict[str, Any] | None, failures: list[dict[str, Any]],
             recovery: dict[str, Any] | None, observation: Mapping[str, Any],
             client: Any = None) -> tuple[str, dict[str, Any] | None]:
    """A sentence for the person near the robot: a template (instant, free, never missing),
    rephrased by the LLM when ``client`` is given. Returns the text and the LLM usage."""
    from recover.llm.explain import explain_failure, explain_step

    classes = {str(o.get("id")): str(o.get("class")) for o in observation.get("objects") or []
               if isinstance(o, Mapping)}
    if failures:
        ex = explain_failure(failures[0], recovery=recovery, client=client)
    elif act is not None:
        ex = explain_step(act, classes=classes, client=client)
    else:
        return "All is well: nothing in this observation needs attention.", None
    return ex.text, (ex.llm if ex.llm and ex.llm.get("calls") else None)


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


class SessionService:
    """Sessions over a KnowledgeBase and a Store (all methods blocking, thread-safe)."""

    def __init__(self, *, kb: Any, store: Store, settings: Settings, metrics: Metrics) -> None:
        self.kb = kb
        self.store = store
        self.settings = settings
        self.metrics = metrics
        self.vocab = install_vocabulary(Vocabulary.from_kb(kb.vocabulary()))
        self.check = Checker(self.vocab, settings)
        self._locks: weakref.WeakValueDictionary[str, threading.RLock] = (
            weakref.WeakValueDictionary())
        self._locks_guard = threading.Lock()
        # Sessions whose Prolog state is loaded in this process, with the log seq it reflects.
        self._live: dict[str, int] = {}

    # -- plumbing -------------------------------------------------------------------------
    def _lock(self, sid: str) -> threading.RLock:
        with self._locks_guard:
            lock = self._locks.get(sid)
            if lock is None:
                lock = threading.RLock()
                self._locks[sid] = lock
            return lock

    def _kb(self, what: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """Call the KB, mapping its failures to API errors (input problems stay 4xx)."""
        try:
            return fn(*args, **kwargs)
        except RecoverAPIError:
            raise
        except Exception as exc:  # mapped by the bridge's typed errors (builtin bases)
            name = type(exc).__name__
            text = str(exc)[:300]
            if "Busy" in name:
                raise Busy(f"the knowledge base is busy ({what}); retry shortly",
                           retry_after_s=float(getattr(exc, "retry_after_s", 1.0))) from exc
            if isinstance(exc, TimeoutError) or "Timeout" in name:
                raise ServiceUnavailable(
                    f"the knowledge base hit its time limit during {what}", code="kb_timeout",
                    details={"reason": text}) from exc
            if "Unavailable" in name:
                raise ServiceUnavailable(
                    f"the knowledge base is unavailable ({what})", code="kb_unavailable"
                ) from exc
            if isinstance(exc, LookupError):
                raise NotFound(f"{what}: {text}", details={"kb_error": name}) from exc
            if isinstance(exc, ValueError):
                raise InvalidInput(f"{what}: {text}", details={"kb_error": name}) from exc
            log.exception("knowledge base failed during %s", what)
            raise KnowledgeBaseError(
                f"the knowledge base failed during {what}", details={"kb_error": name}
            ) from exc

    def _record(self, sid: str) -> SessionRecord:
        rec = self.store.get_session(sid)
        if rec is None:
            raise SessionNotFound(sid)
        return rec

    def _forget(self, sid: str) -> None:
        """Drop the KB's cached state of a session (it is rebuilt from the log on next use)."""
        self._live.pop(sid, None)
        try:
            self.kb.delete_session(sid)
        except Exception:  # a session the KB never had is fine
            log.debug("kb.delete_session(%s) failed", sid, exc_info=True)

    def _ensure_live(self, rec: SessionRecord) -> None:
        """Bring the KB state of a stored session up to its log.

        Up to date: nothing to do. Behind (another replica appended since): only the missing
        events are replayed (incremental catch-up). Unknown (after a restart, or after a
        failure that may have left the KB ahead of the log): the whole log is replayed.
        A request replays for at most ``replay_budget_s``: past it, it gets 503 ``replaying``
        and the progress is kept, so the next request continues where this one stopped.
        """
        at = self._live.get(rec.id)
        if at == rec.seq:
            return
        doc = rec.doc
        budget_end = time.monotonic() + self.settings.replay_budget_s
        progressed = False  # every request replays at least one event: progress is certain
        try:
            if at is None or at > rec.seq:
                self._kb("replay", self.kb.create_session, rec.id, humans=doc["humans"],
                         success=doc["task"].get("success"), observation=doc.get("observation"))
                at = 0
            for event in self.store.events(rec.id):
                if event.seq <= at:
                    continue
                if event.seq > rec.seq:  # appended since ``rec`` was read: not ours to judge
                    break
                if progressed and time.monotonic() > budget_end:
                    raise ServiceUnavailable(
                        f"the session's log is being replayed into the knowledge base "
                        f"({at} of {rec.seq} events); retry", code="replaying",
                        details={"replayed": at, "events": rec.seq},
                        headers={"Retry-After": "1"})
                data = event.data
                if event.kind == "step":
                    again = self._kb("replay", self.kb.step, rec.id, action=data["action"],
                                     action_success=data.get("action_success"),
                                     sound=data.get("sound"), observation=data["observation"],
                                     plan=data["kb_plan"], recover=False)
                else:
                    again = self._kb("replay", self.kb.observe, rec.id, data["observation"],
                                     data["kb_plan"], recover=False)
                self._check_replay(rec.id, doc["mode"], event, again)
                at, progressed = event.seq, True
        except BaseException as exc:
            if at is not None and (getattr(exc, "code", None) == "replaying"
                                   or _kb_unchanged(exc)):
                self._live[rec.id] = at  # the KB holds exactly the events replayed so far
            else:
                self._forget(rec.id)
            raise
        self._live[rec.id] = rec.seq

    @staticmethod
    def _check_replay(sid: str, mode: str, event: EventRecord, verdict: Any) -> None:
        """Warn when a replayed event is judged differently from the logged verdict.

        The logged verdict stays the truth (it is what the robot was told); a difference
        means the rules or the ontology changed since, which an operator should know. (In
        ``llm_baseline`` the logged failures came from the LLM verifier: nothing to compare.)
        """
        logged = sorted(f["class"] for f in event.data["verdict"]["failures"])
        now = sorted(str(_get(f, "class")) for f in (_get(verdict, "failures") or []))
        if mode != "llm_baseline" and logged != now:
            log.warning("replay of session %s event %d: logged failures %s, now %s",
                        sid, event.seq, logged, now)

    # -- sessions -------------------------------------------------------------------------
    def create(self, body: schemas.SessionIn) -> dict[str, Any]:
        """POST /v1/sessions."""
        t0 = time.perf_counter()
        c = self.check
        task = body.task
        name = c.text(task.name, where="body.task.name")
        goal = (
            c.text(task.goal, where="body.task.goal", max_len=MAX_GOAL_LEN)
            if task.goal is not None and task.goal != "" else task.goal
        )
        plan = [a.to_dict() for a in c.plan(task.plan, where="body.task.plan")]
        success = c.success(task.success, where="body.task.success")
        humans = c.humans(body.humans, where="body.humans")
        observation = (
            c.observation(body.observation, where="body.observation")
            if body.observation is not None else None
        )
        mode = body.mode or self.settings.recovery_mode
        sid = uuid.uuid4().hex

        with self._lock(sid):
            # The initial observation becomes the session's first observation event.
            self._kb("create_session", self.kb.create_session, sid, humans=humans,
                     success=success, observation=observation)
            try:
                plan_check: dict[str, Any] = {
                    "failures": [], "repaired_plan": None, "recovery": None,
                    "adopted": False, "checked": False}
                followed = plan
                if observation is not None:
                    pc = self._kb("plan_check", self.kb.plan_check, sid, plan)
                    plan_check, followed = self._plan_check_view(pc, plan)
                now = time.time()
                doc = {
                    "task": {"name": name, "goal": goal, "success": success, "plan": plan},
                    "humans": humans, "mode": mode, "observation": observation,
                    "plan_check": plan_check, "plan": followed,
                }
                record = SessionRecord(sid, now, now, 0, doc,
                                       _initial_state(followed, self.settings.llm_budget_usd))
                self.store.create_session(record)
            except SessionExistsError as exc:  # a uuid4 collision: practically never
                self._forget(sid)
                raise Conflict("session id collision; retry") from exc
            except BaseException:
                self._forget(sid)
                raise
            self._live[sid] = 0
        self.metrics.session_created(mode, time.perf_counter() - t0, plan_check["failures"],
                                     plan_check.get("recovery"))
        return self._session_out(record)

    def _plan_check_view(
        self, pc: Any, plan: list[dict[str, Any]]
    ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
        failures = [_failure_view(f) for f in (_get(pc, "failures") or [])]
        repaired = _get(pc, "repaired_plan")
        recovery = _get(pc, "recovery")
        validated = bool(_get(recovery, "validated", True)) if recovery is not None else True
        adopt = bool(failures) and repaired is not None and validated   # [] = nothing left to do
        repaired_dicts = _plan_dicts(repaired) if repaired is not None else None
        view = {
            "failures": failures,
            "repaired_plan": _views(repaired_dicts) if repaired_dicts is not None else None,
            "recovery": _recovery_view(recovery, adopted=adopt) if recovery is not None else None,
            "adopted": adopt,
            "checked": True,
        }
        return view, (repaired_dicts if adopt and repaired_dicts is not None else plan)

    def _task_view(self, doc: Mapping[str, Any]) -> dict[str, Any]:
        task = doc["task"]
        return {"name": task["name"], "goal": task.get("goal"), "success": task.get("success"),
                "plan": _views(task["plan"])}

    def _session_out(self, rec: SessionRecord) -> dict[str, Any]:
        remaining = rec.state["remaining"]
        return {
            "id": rec.id,
            "task": self._task_view(rec.doc),
            "mode": rec.doc["mode"],
            "humans": rec.doc["humans"],
            "plan": _views(rec.doc["plan"]),
            "next_action": action_view(remaining[0]) if remaining else None,
            "remaining_plan": _views(remaining),
            "plan_check": rec.doc["plan_check"],
            "created_at": rec.created_at,
        }

    # -- steps ------------------------------------------------------------------------------
    def step(self, sid: str, body: schemas.StepIn) -> dict[str, Any]:
        """POST /v1/sessions/{id}/steps."""
        action = self.check.action(body.action, where="body.action")
        sound = self.check.sound(body.sound)
        observation = self.check.observation(body.observation, where="body.observation")
        return self._judge(sid, "step", action=action, action_success=body.action_success,
                           sound=sound, observation=observation)

    def observe(self, sid: str, body: schemas.ObservationStepIn) -> dict[str, Any]:
        """POST /v1/sessions/{id}/observations."""
        sound = self.check.sound(body.sound)
        observation = self.check.observation(body.observation, where="body.observation")
        return self._judge(sid, "observation", action=None, action_success=None,
                           sound=sound, observation=observation)

    def _judge(
        self, sid: str, kind: str, *, action: Action | None, action_success: bool | None,
        sound: str | None, observation: dict[str, Any],
    ) -> dict[str, Any]:
        t0 = time.perf_counter()
        with self._lock(sid):
            rec = self._record(sid)
            self._ensure_live(rec)
            state = rec.state
            remaining: list[dict[str, Any]] = list(state["remaining"])
            deviated = False
            act = action.to_dict() if action is not None else None
            bound: dict[str, str] = dict(state.get("bindings") or {})
            if act is not None and bound:
                # the client may still call a product by the plan's name for it
                act = {"name": act["name"], "args": [bound.get(x, x) for x in act["args"]]}
            if act is not None:
                if remaining and remaining[0] == act:
                    remaining.pop(0)
                else:
                    deviated = True
            steps = state["steps"] + (1 if act is not None else 0)
            mode = rec.doc["mode"]
            # Nesting (DESIGN.md §1): inside a recovery plan, a failure is a nested one.
            rstate = dict(state.get("recovery") or {"depth": 0, "left": 0})
            in_recovery = rstate["left"] > 0
            if act is not None and in_recovery:
                rstate["left"] -= 1
            verdict_in = False
            try:
                kb_plan = list(remaining)   # as sent: a replay must bind the products again
                if act is not None:
                    verdict = self._kb("step", self.kb.step, sid, action=act,
                                       action_success=action_success, sound=sound,
                                       observation=observation, plan=remaining)
                else:
                    verdict = self._kb("observe", self.kb.observe, sid, observation, remaining)
                verdict_in = True
                new_bindings = {str(k): str(v) for k, v in dict(_get(verdict, "bindings") or {}).items()}
                if new_bindings:
                    # DESIGN §4: products the plan named are bound to what was perceived;
                    # the plan the session follows uses the perceived ids from now on.
                    bound.update(new_bindings)
                    remaining = _bind_plan(remaining, new_bindings)
                failures = [_failure_view(f) for f in (_get(verdict, "failures") or [])]
                for f in failures:  # the KB says 0 for "now": the step it was judged at
                    f["step"] = f["step"] or steps
                note, usage = None, None
                ctx_extra: dict[str, Any] = {
                    "observation": observation, "action": act, "sound": sound,
                    "action_success": action_success,
                    # one LLM deadline per step: the baseline's verifier and the recovery share it
                    "llm_until": time.monotonic() + self.settings.llm_deadline_s}
                if mode == "llm_baseline" and act is not None:
                    ctx_extra["previous_observation"] = self._previous_observation(rec)
                    failures, note, usage = self._baseline_verify(rec, failures, remaining,
                                                                  ctx_extra)
                    ctx_extra["spent_now"] = (usage or {}).get("cost_usd", 0.0)
                recovery, new_remaining = None, remaining
                depth = rstate["depth"] if in_recovery else 0
                if failures:
                    depth = depth + 1
                    for f in failures:
                        f["depth"] = depth
                    if depth > self.settings.max_recovery_depth:
                        recovery = _no_recovery(
                            f"nested failure at depth {depth}: the recovery depth bound "
                            f"({self.settings.max_recovery_depth}) is reached")
                    else:
                        recovery, new_remaining, rec_usage = self._recover(
                            rec, verdict, failures, remaining, ctx_extra, note)
                        usage = _add_usage(usage, rec_usage)
                    if recovery is not None and recovery.get("adopted"):
                        rstate = {"depth": depth, "left": _recovery_steps(new_remaining, remaining)}
                if rstate["left"] <= 0:
                    rstate = {"depth": 0, "left": 0}
                explanation, ex_usage = self._explanation(rec, act, failures, recovery,
                                                          observation, usage)
                usage = _add_usage(usage, ex_usage)
                latency_ms = (time.perf_counter() - t0) * 1000.0
                status = "failure" if failures else "success"
                finished = not new_remaining and (
                    status == "success" or bool(recovery and recovery.get("adopted")))
                seq = rec.seq + 1
                out = {
                    "session_id": sid,
                    "event": str(_get(verdict, "event") or f"e{seq}"),
                    "step": steps,
                    "status": status,
                    "failures": failures,
                    "recovery": recovery,
                    "next_action": action_view(new_remaining[0]) if new_remaining else None,
                    "remaining_plan": _views(new_remaining),
                    "done": finished,
                    "deviated": deviated,
                    "recovery_depth": depth,
                    "explanation": explanation,
                    "bindings": new_bindings,
                    "latency_ms": round(latency_ms, 3),
                }
                new_state = self._next_state(state, new_remaining, steps, status, failures,
                                             usage, latency_ms)
                new_state["done"] = finished
                new_state["recovery"] = rstate
                if bound:
                    new_state["bindings"] = bound
                event = EventRecord(sid, seq, kind, time.time(), {
                    "action": act, "action_success": action_success, "sound": sound,
                    "observation": observation, "kb_plan": kb_plan, "verdict": out,
                })
                self.store.append_event(event, state=new_state, expected_seq=rec.seq)
                self._live[sid] = seq
            except SessionGoneError as exc:
                self._forget(sid)
                raise SessionNotFound(sid) from exc
            except StaleSessionError as exc:
                self._forget(sid)
                raise Conflict(
                    "the session was changed by another request; fetch it and retry",
                    details={"session_id": sid},
                ) from exc
            except BaseException as exc:
                # The KB may hold an event the log does not: rebuild it from the log next
                # time — unless the KB refused the request itself (its transaction rolled
                # back, its state is the log's), which must not cost a full replay.
                if verdict_in or not _kb_unchanged(exc):
                    self._forget(sid)
                raise
        self.metrics.verdict(kind, failures, recovery, usage, latency_ms / 1000.0)
        return out

    def _next_state(
        self, state: Mapping[str, Any], remaining: list[dict[str, Any]], steps: int, status: str,
        failures: list[dict[str, Any]], usage: dict[str, Any] | None, latency_ms: float,
    ) -> dict[str, Any]:
        cost = dict(state["cost"])
        if usage:
            cost["llm_calls"] += usage["calls"]
            cost["tokens"] += usage["tokens"]
            cost["cost_usd"] = round(cost["cost_usd"] + usage["cost_usd"], 8)
        lat = dict(state["latency"])
        lat["count"] += 1
        lat["total_ms"] = round(lat["total_ms"] + latency_ms, 3)
        lat["max_ms"] = round(max(lat["max_ms"], latency_ms), 3)
        return {
            "remaining": remaining, "steps": steps,
            "done": not remaining and status == "success", "last_status": status,
            "failures": state["failures"] + len(failures), "cost": cost, "latency": lat,
        }

    def _explanation(self, rec: SessionRecord, act: dict[str, Any] | None,
                     failures: list[dict[str, Any]], recovery: dict[str, Any] | None,
                     observation: Mapping[str, Any], usage: dict[str, Any] | None,
                     ) -> tuple[str, dict[str, Any] | None]:
        client = None
        # A success is never delayed by an LLM: only a failure's explanation is phrased.
        if failures and self.settings.explain_with_llm and self.settings.llm_configured:
            from recover.llm.client import Budget, LLMClient, LLMConfig

            spent = float(rec.state["cost"]["cost_usd"]) + float((usage or {}).get("cost_usd", 0.0))
            cfg = LLMConfig.from_settings(
                self.settings, max_retries=0,
                timeout_s=min(self.settings.llm_timeout_s, EXPLAIN_TIMEOUT_S))
            client = LLMClient(cfg, budget=Budget(float(self.settings.llm_budget_usd), spent))
        return _explain(act, failures, recovery, observation, client)

    # -- recovery ---------------------------------------------------------------------------
    def _recover(
        self, rec: SessionRecord, verdict: Any, failures: list[dict[str, Any]],
        remaining: list[dict[str, Any]], ctx_extra: dict[str, Any], note: str | None,
    ) -> tuple[dict[str, Any], list[dict[str, Any]], dict[str, Any] | None]:
        """Pick the recovery: the KB's symbolic one, or the orchestrator's for LLM modes.

        Returns (recovery view, new remaining plan, LLM usage of this recovery or None).
        """
        mode = rec.doc["mode"]
        symbolic = _get(verdict, "recovery")
        chosen: Any = symbolic
        fallback_reason: str | None = None
        if mode in LLM_MODES:
            chosen, fallback_reason = self._orchestrate(rec, failures, symbolic, remaining,
                                                        ctx_extra)
        if chosen is None:
            view = _no_recovery("no recovery strategy applies")
            if fallback_reason:
                view["reason"] = f"{fallback_reason}; no symbolic recovery either"
            return view, remaining, None
        plan = _plan_dicts(_get(chosen, "plan") or [])
        validated = bool(_get(chosen, "validated", False))
        # A validated recovery may be empty: nothing is left to do (the vegan's egg is left
        # out and what remains of the task already holds). It is adopted and ends the task.
        adoptable = validated or (bool(plan) and mode in ("llm_unvalidated", "llm_baseline"))
        view = _recovery_view(chosen, adopted=adoptable)
        view["plan"] = _views(plan)
        reasons = [r for r in (view["reason"], fallback_reason, note) if r]
        if not plan and validated and not reasons:
            reasons.append("nothing is left to do: the success condition holds without the "
                           "remaining steps")
        if not plan and not reasons:
            reasons.append("no recovery plan found")
        view["reason"] = "; ".join(dict.fromkeys(reasons)) or None
        usage = view["llm"] if any(view["llm"].values()) else None
        return view, (plan if adoptable else remaining), usage

    def _context(self, rec: SessionRecord, failures: list[dict[str, Any]], symbolic: Any,
                 remaining: list[dict[str, Any]], ctx_extra: dict[str, Any]) -> Any:
        """The orchestrator's RecoveryContext (INTERNALS.md §7)."""
        from recover.recovery import orchestrator  # lazy: optional LLM extras behind it

        llm = None
        if self.settings.llm_configured:
            from recover.llm.client import LLMConfig

            llm = LLMConfig.from_settings(self.settings)
        task = rec.doc["task"]
        return orchestrator.RecoveryContext(
            kb=self.kb, session_id=rec.id, mode=rec.doc["mode"], failures=failures,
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

    def _orchestrate(self, rec: SessionRecord, failures: list[dict[str, Any]], symbolic: Any,
                     remaining: list[dict[str, Any]], ctx_extra: dict[str, Any]
                     ) -> tuple[Any, str | None]:
        """Ask ``recover.recovery.orchestrator.recover``; fall back to symbolic if unusable."""
        try:
            from recover.recovery import orchestrator

            result = orchestrator.recover(
                self._context(rec, failures, symbolic, remaining, ctx_extra))
        except ImportError as exc:
            return symbolic, (f"LLM recovery unavailable ({exc}): symbolic recovery used")
        except Exception as exc:  # an LLM-side bug must not cost the robot its recovery
            log.warning("LLM recovery failed: %s", exc, exc_info=True)
            return symbolic, f"LLM recovery failed ({type(exc).__name__}): symbolic recovery used"
        return result, None

    def _baseline_verify(
        self, rec: SessionRecord, failures: list[dict[str, Any]],
        remaining: list[dict[str, Any]], ctx_extra: dict[str, Any],
    ) -> tuple[list[dict[str, Any]], str | None, dict[str, Any] | None]:
        """llm_baseline: the LLM sub-goal verifier replaces the Prolog detection.

        Returns (failures, note, LLM usage). Without a usable verifier the Prolog verdict
        stands and the note says so.
        """
        try:
            from recover.recovery import orchestrator

            ok, explanation, usage = orchestrator.verify_step(
                self._context(rec, failures, None, remaining, ctx_extra))
        except (ImportError, AttributeError) as exc:
            return failures, f"LLM verifier unavailable ({exc}): Prolog detection used", None
        except Exception as exc:
            log.warning("LLM verifier failed: %s", exc, exc_info=True)
            return (failures, f"LLM verifier failed ({type(exc).__name__}): Prolog detection "
                    "used", None)
        usage_view = _usage(usage) if usage else None
        if ok:
            return [], None, usage_view
        return ([{"class": "Failure", "categories": [], "explanation": str(explanation),
                  "evidence": [], "step": None}], None, usage_view)

    def _previous_observation(self, rec: SessionRecord) -> dict[str, Any] | None:
        events = self.store.events(rec.id) if rec.seq else []
        if events:
            obs: dict[str, Any] | None = events[-1].data.get("observation")
            return obs
        initial: dict[str, Any] | None = rec.doc.get("observation")
        return initial

    # -- reading --------------------------------------------------------------------------
    def get(self, sid: str) -> dict[str, Any]:
        rec = self._record(sid)
        events = self.store.events(sid)
        timeline, recoveries = [], []
        for e in events:
            v = e.data["verdict"]
            timeline.append({
                "seq": e.seq, "kind": e.kind, "at": e.at,
                "action": action_view(e.data["action"]) if e.data.get("action") else None,
                "status": v["status"], "failures": v["failures"], "recovery": v["recovery"],
                "deviated": v.get("deviated", False),
            })
            if v["recovery"] is not None:
                recoveries.append(v["recovery"])
        st = rec.state
        lat = st["latency"]
        out = self._session_out(rec)
        out.update({
            "done": st["done"], "steps": st["steps"], "timeline": timeline,
            "recoveries": recoveries, "updated_at": rec.updated_at,
            "cost": {**st["cost"], "latency": {
                "count": lat["count"], "total_ms": lat["total_ms"], "max_ms": lat["max_ms"],
                "mean_ms": round(lat["total_ms"] / lat["count"], 3) if lat["count"] else 0.0}},
        })
        out.pop("created_at")
        out["created_at"] = rec.created_at
        return out

    def events(self, sid: str) -> dict[str, Any]:
        self._record(sid)
        return {"session_id": sid, "events": [
            {"seq": e.seq, "kind": e.kind, "at": e.at,
             "action": action_view(e.data["action"]) if e.data.get("action") else None,
             "action_success": e.data.get("action_success"), "sound": e.data.get("sound"),
             "observation": e.data.get("observation"), "verdict": e.data["verdict"]}
            for e in self.store.events(sid)
        ]}

    def list(self, *, limit: int, offset: int) -> dict[str, Any]:
        records, total = self.store.list_sessions(limit=limit, offset=offset)
        return {"total": total, "limit": limit, "offset": offset, "sessions": [
            {"id": r.id, "task": r.doc["task"]["name"], "mode": r.doc["mode"],
             "steps": r.state["steps"], "failures": r.state["failures"], "done": r.state["done"],
             "created_at": r.created_at, "updated_at": r.updated_at}
            for r in records
        ]}

    def delete(self, sid: str) -> dict[str, Any]:
        with self._lock(sid):
            if not self.store.delete_session(sid):
                raise SessionNotFound(sid)
            self._forget(sid)
        return {"id": sid, "deleted": True}

    # -- ontology -------------------------------------------------------------------------
    def taxonomy(self) -> Any:
        return self._kb("taxonomy", self.kb.taxonomy)

    def class_info(self, name: str) -> Any:
        if len(name) > self.settings.max_id_len:
            raise ClassNotFound(f"no class {name[:100]!r}…", details={"name": name[:100]})
        try:
            info = self._kb("class_info", self.kb.class_info, name)
        except NotFound:
            info = None
        if not info:
            raise ClassNotFound(f"no class {name!r} in the ontology", details={"name": name})
        return info

    def sounds(self) -> Any:
        return self._kb("sounds", self.kb.sounds)

    def healthy(self) -> tuple[bool, bool]:
        kb_ok = True
        probe = getattr(self.kb, "healthy", None) or getattr(self.kb, "ping", None)
        if callable(probe):
            try:
                kb_ok = bool(probe())
            except Exception:
                kb_ok = False
        return kb_ok, self.store.ping()
