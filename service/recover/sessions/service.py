"""The session service (INTERNALS.md §7): locks, the store, and the KB as a cache of the log.

The service owns each session's *remaining plan*:

* ``create``: validate, create the KB session, and when an initial observation is given run
  ``kb.plan_check``; a validated repaired plan is adopted (the session follows it).
* ``step`` / ``observe``: validate, then :class:`recover.sessions.pipeline.StepPipeline`
  judges the request (plan, verdict, recovery, explanation, next state).

Every accepted request is appended to the store together with the verdict it got *before*
the answer is returned (:meth:`SessionService._append`). The KB's Prolog state is a cache
of the log: after a restart a session is rebuilt on first use by replaying its log through
the KB with recovery switched off (no LLM calls, deterministic verdicts); recoveries, LLM
ones included, are read back from the log, never recomputed (:meth:`_ensure_live`, which
replays one event at a time with :meth:`_replay_event`).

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
from typing import Any

from recover.api import schemas
from recover.api.errors import (
    ClassNotFound,
    Conflict,
    NotFound,
    ServiceUnavailable,
    SessionNotFound,
)
from recover.api.metrics import Metrics
from recover.api.validation import MAX_GOAL_LEN, Checker, Vocabulary
from recover.bridge import PrologError
from recover.kb import Verdict
from recover.settings import Settings
from recover.vocabulary import install_vocabulary
from recover.store import (
    EventRecord,
    SessionExistsError,
    SessionGoneError,
    SessionRecord,
    StaleSessionError,
    Store,
)

from . import views
from .modes import Mode
from .pipeline import StepInput, StepOutcome, StepPipeline, call_kb, initial_state

__all__ = ["SessionService"]

log = logging.getLogger("recover.api")


def _kb_unchanged(exc: BaseException | None) -> bool:
    """Whether ``exc`` (or its cause) is a KB error after which the session's Prolog state
    is still the log's: Prolog refused the request and rolled its transaction back, or the
    job never ran (:attr:`recover.bridge.PrologError.state_unchanged`)."""
    seen = 0
    while exc is not None and seen < 5:
        if isinstance(exc, PrologError) and exc.state_unchanged:
            return True
        exc = exc.__cause__
        seen += 1
    return False


class SessionService:
    """Sessions over a KnowledgeBase and a Store (all methods blocking, thread-safe)."""

    def __init__(self, *, kb: Any, store: Store, settings: Settings, metrics: Metrics) -> None:
        self.kb = kb
        self.store = store
        self.settings = settings
        self.metrics = metrics
        self.vocab = install_vocabulary(Vocabulary.from_kb(kb.vocabulary()))
        self.check = Checker(self.vocab, settings)
        self.pipeline = StepPipeline(kb=kb, settings=settings,
                                     previous_observation=self._previous_observation)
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

    # -- replay / catch-up ------------------------------------------------------------------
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
                call_kb("replay", self.kb.create_session, rec.id, humans=doc["humans"],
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
                self._replay_event(rec, event)
                at, progressed = event.seq, True
        except BaseException as exc:
            if at is not None and (getattr(exc, "code", None) == "replaying"
                                   or _kb_unchanged(exc)):
                self._live[rec.id] = at  # the KB holds exactly the events replayed so far
            else:
                self._forget(rec.id)
            raise
        self._live[rec.id] = rec.seq

    def _replay_event(self, rec: SessionRecord, event: EventRecord) -> None:
        """Feed one logged event to the KB again, recovery off (no LLM, deterministic)."""
        data = event.data
        again: Verdict
        if event.kind == "step":
            again = call_kb("replay", self.kb.step, rec.id, action=data["action"],
                            action_success=data.get("action_success"),
                            sound=data.get("sound"), observation=data["observation"],
                            plan=data["kb_plan"], recover=False)
        else:
            again = call_kb("replay", self.kb.observe, rec.id, data["observation"],
                            data["kb_plan"], recover=False)
        self._check_replay(rec.id, Mode(rec.doc["mode"]), event, again)

    @staticmethod
    def _check_replay(sid: str, mode: Mode, event: EventRecord, verdict: Verdict) -> None:
        """Warn when a replayed event is judged differently from the logged verdict.

        The logged verdict stays the truth (it is what the robot was told); a difference
        means the rules or the ontology changed since, which an operator should know. (In
        ``llm_baseline`` the logged failures came from the LLM verifier: nothing to compare.)
        """
        logged = sorted(f["class"] for f in event.data["verdict"]["failures"])
        now = sorted(f.cls for f in verdict.failures)
        if not mode.llm_detects and logged != now:
            log.warning("replay of session %s event %d: logged failures %s, now %s",
                        sid, event.seq, logged, now)

    # -- store append -------------------------------------------------------------------------
    def _append(self, rec: SessionRecord, kind: str, outcome: StepOutcome) -> None:
        """Log the judged request with its verdict and the next state (before answering);
        the KB now reflects the log up to the new event."""
        seq = rec.seq + 1
        event = EventRecord(rec.id, seq, kind, time.time(), outcome.event_data)
        self.store.append_event(event, state=outcome.state, expected_seq=rec.seq)
        self._live[rec.id] = seq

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
        mode = Mode(body.mode or self.settings.recovery_mode)
        sid = uuid.uuid4().hex

        with self._lock(sid):
            # The initial observation becomes the session's first observation event.
            call_kb("create_session", self.kb.create_session, sid, humans=humans,
                    success=success, observation=observation)
            try:
                plan_check = views.unchecked_plan_check()
                followed = plan
                if observation is not None:
                    pc = call_kb("plan_check", self.kb.plan_check, sid, plan)
                    repaired = pc.repaired_plan
                    adopt = bool(pc.failures) and repaired is not None  # [] = nothing left to do
                    plan_check = views.plan_check(pc, adopted=adopt)
                    if adopt and repaired is not None:
                        followed = [a.to_dict() for a in repaired]
                now = time.time()
                doc = {
                    "task": {"name": name, "goal": goal, "success": success, "plan": plan},
                    "humans": humans, "mode": mode.value, "observation": observation,
                    "plan_check": plan_check, "plan": followed,
                }
                record = SessionRecord(sid, now, now, 0, doc,
                                       initial_state(followed, self.settings.llm_budget_usd))
                self.store.create_session(record)
            except SessionExistsError as exc:  # a uuid4 collision: practically never
                self._forget(sid)
                raise Conflict("session id collision; retry") from exc
            except BaseException:
                self._forget(sid)
                raise
            self._live[sid] = 0
        self.metrics.session_created(mode.value, time.perf_counter() - t0,
                                     plan_check["failures"], plan_check.get("recovery"))
        return views.session(record)

    # -- steps ------------------------------------------------------------------------------
    def step(self, sid: str, body: schemas.StepIn) -> dict[str, Any]:
        """POST /v1/sessions/{id}/steps."""
        action = self.check.action(body.action, where="body.action")
        sound = self.check.sound(body.sound)
        observation = self.check.observation(body.observation, where="body.observation")
        return self._judge(sid, StepInput("step", action, body.action_success, sound,
                                          observation))

    def observe(self, sid: str, body: schemas.ObservationStepIn) -> dict[str, Any]:
        """POST /v1/sessions/{id}/observations."""
        sound = self.check.sound(body.sound)
        observation = self.check.observation(body.observation, where="body.observation")
        return self._judge(sid, StepInput("observation", None, None, sound, observation))

    def _judge(self, sid: str, inp: StepInput) -> dict[str, Any]:
        """Lock, catch up, judge (the pipeline), append; the error paths keep the KB a
        faithful cache of the log."""
        t0 = time.perf_counter()
        recorded = False  # the KB recorded the event: a failure now leaves it ahead

        def on_verdict() -> None:
            nonlocal recorded
            recorded = True

        with self._lock(sid):
            rec = self._record(sid)
            self._ensure_live(rec)
            try:
                outcome = self.pipeline.judge(rec, inp, t0, on_verdict)
                self._append(rec, inp.kind, outcome)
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
                if recorded or not _kb_unchanged(exc):
                    self._forget(sid)
                raise
        self.metrics.verdict(inp.kind, outcome.failures, outcome.recovery,
                             outcome.usage.public() if outcome.usage else None,
                             outcome.latency_ms / 1000.0)
        return outcome.verdict

    def _previous_observation(self, rec: SessionRecord) -> dict[str, Any] | None:
        events = self.store.events(rec.id) if rec.seq else []
        if events:
            obs: dict[str, Any] | None = events[-1].data.get("observation")
            return obs
        initial: dict[str, Any] | None = rec.doc.get("observation")
        return initial

    # -- reading --------------------------------------------------------------------------
    def get(self, sid: str) -> dict[str, Any]:
        """GET /v1/sessions/{id}."""
        rec = self._record(sid)
        return views.session_detail(rec, self.store.events(sid))

    def events(self, sid: str) -> dict[str, Any]:
        """GET /v1/sessions/{id}/events."""
        self._record(sid)
        return views.session_events(sid, self.store.events(sid))

    def list(self, *, limit: int, offset: int) -> dict[str, Any]:
        """GET /v1/sessions."""
        records, total = self.store.list_sessions(limit=limit, offset=offset)
        return views.session_list(records, total=total, limit=limit, offset=offset)

    def delete(self, sid: str) -> dict[str, Any]:
        """DELETE /v1/sessions/{id}."""
        with self._lock(sid):
            if not self.store.delete_session(sid):
                raise SessionNotFound(sid)
            self._forget(sid)
        return views.deleted(sid)

    # -- ontology -------------------------------------------------------------------------
    def taxonomy(self) -> Any:
        return call_kb("taxonomy", self.kb.taxonomy)

    def class_info(self, name: str) -> Any:
        if len(name) > self.settings.max_id_len:
            raise ClassNotFound(f"no class {name[:100]!r}…", details={"name": name[:100]})
        try:
            info = call_kb("class_info", self.kb.class_info, name)
        except NotFound:
            info = None
        if not info:
            raise ClassNotFound(f"no class {name!r} in the ontology", details={"name": name})
        return info

    def sounds(self) -> Any:
        return call_kb("sounds", self.kb.sounds)
