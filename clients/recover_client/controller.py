"""The robot controller loop: execute, observe, ask the service, adopt its plan.

The loop is the paper's online setting. For any :class:`Environment` (the embedded kitchen,
the AI2-THOR adapter, a real robot behind the same three methods)::

    metadata = env.reset(task)                          # the initial observation
    session  = client.create_session(task, observation={"thor": metadata})
    action   = session["next_action"]                   # the plan as checked (maybe repaired)
    while action and steps < max_steps:
        result  = env.step(action)                       # execute in the world
        verdict = client.step(sid, action, observation={"thor": result.metadata}, ...)
        action  = verdict["next_action"]                 # a recovery is already spliced in
        if verdict["done"]: break
    completed = env.check_success(task["success"])

The controller never decides what a failure is: it reports what happened and follows the
service's ``next_action``, which after a failure is the head of the recovery plan.

What the result's flags mean (the bench has its own, stricter judge):

* ``detected``: the plan check or some step reported at least one failure;
* ``recovered``: something was detected, every verdict with failures came with an adopted,
  non-empty recovery plan, and the episode did not stop with a failure left unanswered;
* ``completed``: ``env.check_success(task success)`` — the world's judgement, not ours.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from recover_client.client import RecoverClient, RecoverError

__all__ = ["Controller", "Environment", "EpisodeResult", "EpisodeStep", "StepResultLike",
           "task_payload", "thor_observation"]


@runtime_checkable
class StepResultLike(Protocol):
    """What ``Environment.step`` returns (the kitchen's ``StepResult``).

    Read-only properties: the controller only reads them, and a Protocol's plain attributes
    would match invariantly (the kitchen's ``metadata: dict`` would not fit ``Mapping``)."""

    @property
    def metadata(self) -> Mapping[str, Any]: ...
    @property
    def success(self) -> bool: ...
    @property
    def error_message(self) -> str | None: ...
    @property
    def sound(self) -> str | None: ...


@runtime_checkable
class Environment(Protocol):
    """The world the robot acts in (embedded kitchen, AI2-THOR adapter, ...)."""

    def reset(self, task: Any) -> Mapping[str, Any]:
        """Lay out the task's scene; return AI2-THOR-style metadata of the first frame."""
        ...

    def step(self, action: Mapping[str, Any]) -> StepResultLike:
        """Execute ``{"name", "args"}``; return the metadata after it, success, sound."""
        ...

    def check_success(self, success: Any) -> bool:
        """Whether the task's success condition holds in the world."""
        ...


@dataclass
class EpisodeStep:
    """One executed action and the service's answer to it."""

    action: dict[str, Any]
    response: dict[str, Any]
    executed_ok: bool = True
    error_message: str | None = None
    sound: str | None = None


@dataclass
class EpisodeResult:
    """What happened in one episode (see the module docstring for the flags)."""

    task: str
    session_id: str
    plan: list[dict[str, Any]]
    plan_check: dict[str, Any]
    steps: list[EpisodeStep] = field(default_factory=list)
    detected: bool = False
    recovered: bool = False
    completed: bool = False
    stopped: str = "done"
    cost: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (what ``recover run --json`` prints, plus a few extras)."""
        return {
            "task": self.task,
            "session_id": self.session_id,
            "plan_check": self.plan_check,
            "steps": [{"action": s.action, "response": s.response} for s in self.steps],
            "detected": self.detected,
            "recovered": self.recovered,
            "completed": self.completed,
            "stopped": self.stopped,
            "cost": self.cost,
            "seconds": round(self.seconds, 3),
        }


def _field(task: Any, name: str, default: Any = None) -> Any:
    if isinstance(task, Mapping):
        return task.get(name, default)
    return getattr(task, name, default)


def task_payload(task: Any) -> dict[str, Any]:
    """The ``task`` object of POST /v1/sessions from a task file / Task object."""
    payload: dict[str, Any] = {"name": str(_field(task, "name") or _field(task, "id") or "task"),
                               "plan": list(_field(task, "plan") or [])}
    goal = _field(task, "goal")
    if goal:
        payload["goal"] = goal
    success = _field(task, "success")
    if success:
        payload["success"] = dict(success)
    return payload


def thor_observation(metadata: Mapping[str, Any]) -> dict[str, Any]:
    """The default observation: raw AI2-THOR-style metadata, turned into a scene graph by
    the service."""
    return {"thor": dict(metadata)}


def bind_success(success: Any, bindings: Mapping[str, str]) -> Any:
    """The success condition with the products the plan named (``breadsliced_1``) replaced
    by the objects the service bound them to, so the world can judge its own objects."""
    if not success or not bindings:
        return success
    states = {bindings.get(k, k): list(v) for k, v in dict(success.get("states") or {}).items()}
    triples = [[bindings.get(x, x) for x in t] for t in success.get("triples") or []]
    return {**dict(success), "states": states, "triples": triples}


class Controller:
    """Drives one :class:`Environment` through the service, one episode per :meth:`run`.

    ``on_step(step, index)`` is called after every answered step (for a live timeline);
    ``max_steps`` bounds the episode (default: three times the plan plus 20, enough for
    nested recoveries, small enough that a looping recovery cannot run forever).
    ``to_observation`` turns the environment's metadata into the observation posted; the
    default ``{"thor": metadata}`` lets the service build the scene graph, an environment
    that already reports ``{objects, triples}`` passes ``lambda m: m``.
    """

    def __init__(self, client: RecoverClient, env: Environment, *, mode: str | None = None,
                 max_steps: int | None = None,
                 on_step: Callable[[EpisodeStep, int], None] | None = None,
                 on_session: Callable[[dict[str, Any]], None] | None = None,
                 to_observation: Callable[[Mapping[str, Any]], Mapping[str, Any]] | None = None,
                 ) -> None:
        self.client = client
        self.env = env
        self.mode = mode
        self.max_steps = max_steps
        self.on_step = on_step
        self.on_session = on_session
        self.to_observation = to_observation or thor_observation

    def run(self, task: Any, *, humans: list[Mapping[str, Any]] | None = None,
            delete: bool = False) -> EpisodeResult:
        """Run the task to completion (or the step bound); see the module docstring."""
        t0 = time.perf_counter()
        metadata = self.env.reset(task)
        humans = humans if humans is not None else list(_field(task, "humans") or [])
        session: dict[str, Any] = dict(self.client.create_session(
            task_payload(task), humans=humans, observation=self.to_observation(metadata),
            mode=self.mode))
        if self.on_session is not None:
            self.on_session(session)
        plan_check = dict(session.get("plan_check") or {})
        result = EpisodeResult(task=str(_field(task, "id") or _field(task, "name") or "task"),
                               session_id=session["id"], plan=list(session.get("plan", [])),
                               plan_check=plan_check)
        limit = self.max_steps if self.max_steps is not None else 3 * len(result.plan) + 20
        failures_seen = bool(plan_check.get("failures"))
        all_answered = not failures_seen or bool(plan_check.get("adopted"))
        last: dict[str, Any] | None = None
        bindings: dict[str, str] = {}
        action = session.get("next_action")
        result.stopped = "done"
        while action is not None:
            if len(result.steps) >= limit:
                result.stopped = "step_bound"
                break
            act = {"name": action["name"], "args": list(action["args"])}
            outcome = self.env.step(act)
            verdict: dict[str, Any] = dict(self.client.step(
                session["id"], act, observation=self.to_observation(outcome.metadata),
                action_success=bool(outcome.success), sound=outcome.sound))
            step = EpisodeStep(action=act, response=verdict, executed_ok=bool(outcome.success),
                               error_message=outcome.error_message, sound=outcome.sound)
            result.steps.append(step)
            bindings.update({str(k): str(v) for k, v in (verdict.get("bindings") or {}).items()})
            if self.on_step is not None:
                self.on_step(step, len(result.steps))
            if verdict.get("failures"):
                failures_seen = True
                rec: dict[str, Any] = dict(verdict.get("recovery") or {})
                # answered: a recovery plan was adopted (a validated empty one ends the task)
                if not (rec.get("adopted") if "adopted" in rec else rec.get("plan")):
                    all_answered = False
            last = verdict
            if verdict.get("done"):
                break
            action = verdict.get("next_action")
        if action is None and last is not None and last.get("status") == "failure":
            result.stopped = "unrecovered_failure"
        result.detected = failures_seen
        result.recovered = failures_seen and all_answered and result.stopped == "done"
        result.completed = bool(self.env.check_success(
            bind_success(_field(task, "success"), bindings)))
        try:
            result.cost = dict(self.client.get_session(session["id"]).get("cost", {}))
        except RecoverError:  # the cost is a nicety; the episode itself is what counts
            result.cost = {}
        if delete:
            self.client.delete_session(session["id"])
        result.seconds = time.perf_counter() - t0
        return result
