"""Request (``…In``) and response (``…Out``) schemas of the HTTP API (DESIGN.md §5).

Separate models per direction keep what a client may send apart from what the service
answers. The examples are the "cup to the sink" episode of ``contract-check``: posted in
order from /docs they run as they are (create the session, paste its id, post the steps).

Decisions the contract leaves open, written down here:

* Actions are accepted as ``"put_in(mug_1, sinkbasin_1)"`` or ``{"name", "args"}`` and are
  always *returned* as ``{"name", "args", "text"}``: the dict part is lossless for any id,
  ``text`` is for people. A returned action can be posted back unchanged.
* Unknown fields are rejected (a typo such as ``obsevation`` must not be silently ignored),
  except inside ``task``, which ignores extra keys so that a whole task file (with ``id``,
  ``scene``, ...) can be posted as the task.
* Structural limits (number of objects, triples, plan steps, id length) come from the
  settings and are checked by the service, not frozen into this schema.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictInt,
    StrictStr,
    computed_field,
    model_validator,
)

from recover.sessions.modes import ModeName as Mode  # the one list of modes

Status = Literal["success", "failure"]
Source = Literal["symbolic", "llm"]

Triple = Annotated[
    tuple[StrictStr, StrictStr, StrictStr],
    Field(description="[subject, relation, object], e.g. ['mug_1', 'on_top_of', 'countertop_1']"),
]


#: ``seq`` of a step or an observation (DESIGN §5, README "Idempotent retries").
SEQ_DESCRIPTION = (
    "Optional: the sequence number this request expects to get in the session's event log "
    "(1 for the first step or observation after POST /v1/sessions, then 2, 3, …; steps and "
    "observations share one count, the `seq` of the session's timeline and of GET …/events). "
    "Sending it makes a retry safe: the same `seq` with the same body again returns the "
    "stored answer (nothing is judged or logged twice); the same `seq` with another body, or "
    "a `seq` beyond the next one, is 409 `seq_mismatch` with the session's current `seq` and "
    "`step` in `details`. Without it the request is judged as the next event.")
Seq = Annotated[StrictInt | None, Field(ge=1, le=2**62,
                                         description=SEQ_DESCRIPTION, examples=[1])]


class _In(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _Out(BaseModel):
    model_config = ConfigDict(populate_by_name=True)


def _iso(epoch: float) -> str:
    """An epoch time (seconds) as ISO 8601 UTC with milliseconds, e.g. 2026-12-16T15:52:01.123Z."""
    return (datetime.fromtimestamp(float(epoch), tz=UTC)
            .isoformat(timespec="milliseconds").replace("+00:00", "Z"))


class _CreatedIso(_Out):
    """``created_at_iso``: ``created_at`` (epoch seconds, kept for compatibility) in ISO 8601."""

    @computed_field(description="created_at as ISO 8601 UTC.")  # type: ignore[prop-decorator]
    @property
    def created_at_iso(self) -> str:
        return _iso(self.created_at)  # type: ignore[attr-defined]


class _UpdatedIso(_Out):
    @computed_field(description="updated_at as ISO 8601 UTC.")  # type: ignore[prop-decorator]
    @property
    def updated_at_iso(self) -> str:
        return _iso(self.updated_at)  # type: ignore[attr-defined]


class _AtIso(_Out):
    @computed_field(description="at as ISO 8601 UTC.")  # type: ignore[prop-decorator]
    @property
    def at_iso(self) -> str:
        return _iso(self.at)  # type: ignore[attr-defined]


# ---------------------------------------------------------------------------- examples
def _scene(cup_where: list[str] | None, held: str | None) -> dict[str, Any]:
    triples: list[list[str]] = [["sinkbasin_1", "near", "diningtable_1"]]
    if cup_where:
        triples.append(["cup_4", *cup_where])
    triples.append([held or "nothing", "inside", "robot_gripper"])
    return {
        "objects": [
            {"id": "cup_4", "class": "Cup", "states": ["clean", "empty"]},
            {"id": "diningtable_1", "class": "DiningTable", "states": []},
            {"id": "sinkbasin_1", "class": "SinkBasin", "states": []},
            {"id": "floor_1", "class": "Floor", "states": []},
        ],
        "triples": triples,
    }


EXAMPLE_PLAN = [
    "navigate_to_obj(cup_4)",
    "pick_up(cup_4)",
    "navigate_to_obj(sinkbasin_1)",
    "put_in(cup_4, sinkbasin_1)",
]
EXAMPLE_SESSION: dict[str, Any] = {
    "task": {
        "name": "Cup to the sink",
        "goal": "The cup is in the sink basin.",
        "success": {"triples": [["cup_4", "inside", "sinkbasin_1"]]},
        "plan": EXAMPLE_PLAN,
    },
    "observation": _scene(["on_top_of", "diningtable_1"], None),
}
EXAMPLE_STEPS: dict[str, dict[str, Any]] = {
    "1 navigate": {
        "summary": "Step 1: walk to the cup",
        "value": {
            "action": "navigate_to_obj(cup_4)",
            "action_success": True,
            "observation": _scene(["on_top_of", "diningtable_1"], None),
        },
    },
    "2 pick up": {
        "summary": "Step 2: pick the cup up",
        "value": {
            "action": {"name": "pick_up", "args": ["cup_4"]},
            "action_success": True,
            "sound": "PickUpObjectSound",
            "observation": _scene(None, "cup_4"),
        },
    },
    "3 drop": {
        "summary": "Step 3: walk to the sink — the cup falls on the floor",
        "value": {
            "action": "navigate_to_obj(sinkbasin_1)",
            "action_success": True,
            "sound": "ObjectDropSound",
            "observation": _scene(["on_top_of", "floor_1"], None),
        },
    },
}


# ---------------------------------------------------------------------------- inputs
class ActionIn(_In):
    """The dict form of an action (lossless for any object id)."""

    name: StrictStr = Field(description="One of the 11 actions of DESIGN.md §4.")
    args: list[StrictStr] = Field(default_factory=list, description="Object ids, in order.")
    text: StrictStr | None = Field(
        default=None, description="Display form as returned by the service; ignored."
    )

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={"examples": [{"name": "put_in", "args": ["cup_4", "sinkbasin_1"]}]},
    )


ActionLike = Annotated[
    StrictStr | ActionIn,
    Field(
        description="An action: 'put_in(mug_1, coffeemachine_1)' or "
        "{'name': 'put_in', 'args': ['mug_1', 'coffeemachine_1']}. Ids containing ',', '(' "
        "or ')' need the object form.",
        examples=["pick_up(cup_4)"],
    ),
]


class ObjectIn(_In):
    """One perceived object with its class (an AI2-THOR objectType) and states."""

    id: StrictStr = Field(description="Opaque object id chosen by the client.")
    class_: StrictStr = Field(alias="class", description="Object class, e.g. 'Mug'.")
    states: list[StrictStr] = Field(default_factory=list, description="e.g. ['dirty', 'empty']")

    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class ObservationIn(_In):
    """What the robot perceives: explicit objects and triples, or raw AI2-THOR metadata."""

    objects: list[ObjectIn] = Field(default_factory=list)
    triples: list[Triple] = Field(default_factory=list)
    thor: dict[str, Any] | None = Field(
        default=None,
        description="AI2-THOR event.metadata; the service builds the scene graph from it. "
        "Exclusive with objects/triples.",
    )

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={"examples": [_scene(["on_top_of", "diningtable_1"], None)]},
    )

    @model_validator(mode="after")
    def _one_form(self) -> ObservationIn:
        if self.thor is not None and (self.objects or self.triples):
            raise ValueError("send either 'thor' or 'objects'/'triples', not both")
        return self


class SuccessIn(_In):
    """The task's success condition: states per object id and triples that must hold."""

    states: dict[StrictStr, list[StrictStr]] = Field(default_factory=dict)
    triples: list[Triple] = Field(default_factory=list)


class TaskIn(BaseModel):
    """The task: a name, optional goal text and success condition, and the plan."""

    model_config = ConfigDict(extra="ignore")

    name: StrictStr = Field(min_length=1, examples=["Cup to the sink"])
    goal: StrictStr | None = Field(default=None, examples=["The cup is in the sink basin."])
    success: SuccessIn | None = None
    plan: list[ActionLike] = Field(default_factory=list, examples=[EXAMPLE_PLAN])


class HumanIn(_In):
    """A person the robot serves, with diet/allergy classes of the ontology."""

    id: StrictStr = Field(examples=["human_1"])
    classes: list[StrictStr] = Field(default_factory=list, examples=[["Vegan"]])


class SessionIn(_In):
    """Start an episode. With an ``observation`` the plan is checked before execution."""

    task: TaskIn
    humans: list[HumanIn] = Field(default_factory=list)
    observation: ObservationIn | None = None
    mode: Mode | None = Field(
        default=None, description="Recovery mode; default from RECOVER_RECOVERY_MODE."
    )

    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [EXAMPLE_SESSION]})


class StepIn(_In):
    """One executed action and what the robot observed right after it."""

    action: ActionLike
    action_success: StrictBool | None = Field(
        default=None, description="What the executor reported (AI2-THOR lastActionSuccess)."
    )
    sound: StrictStr | None = Field(
        default=None, description="Sound label heard (GET /v1/ontology/sounds), or null."
    )
    observation: ObservationIn
    seq: Seq = None

    model_config = ConfigDict(
        extra="forbid", json_schema_extra={"examples": [e["value"] for e in EXAMPLE_STEPS.values()]}
    )


class ObservationStepIn(_In):
    """An observation with no action (monitoring, e.g. safety checks)."""

    observation: ObservationIn
    sound: StrictStr | None = None
    seq: Seq = None

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={"examples": [{"observation": _scene(["on_top_of", "floor_1"], None)}]},
    )


# ---------------------------------------------------------------------------- outputs
class ErrorDetail(_Out):
    code: str = Field(examples=["session_not_found"])
    message: str = Field(examples=["no session 'abc'"])
    details: dict[str, Any] = Field(default_factory=dict)


class ErrorOut(_Out):
    """Every 4xx/5xx answer has this body."""

    error: ErrorDetail


class ActionOut(_Out):
    name: str
    args: list[str]
    text: str = Field(description="Readable form, e.g. 'pick_up(cup_4)' (display only).")


class FailureOut(_Out):
    """One inferred failure class with the reason and the facts that proved it."""

    class_: str = Field(alias="class", serialization_alias="class", examples=["DroppingObjFailure"])
    categories: list[str] = Field(examples=[["AgentFailure"]])
    explanation: str
    evidence: list[dict[str, Any] | str] = Field(
        default_factory=list,
        description="The facts that proved the failure, each an object naming the event it "
                    "comes from (`event`, e.g. 'e5') and one of: `triple` [subject, relation, "
                    "object], `state` [object, state], `action` (text), `sound`, `object` with "
                    "`class`/`material`, `missing` (an effect that did not happen), "
                    "`plan_step` with `unmet` (a precondition a planned step misses).",
        examples=[[{"event": "e5", "triple": ["cup_4", "inside", "robot_gripper"]},
                   {"event": "e6", "action": "navigate_to_obj(sinkbasin_1)"},
                   {"event": "e7", "triple": ["cup_4", "on_top_of", "floor_1"]},
                   {"event": "e6", "sound": "ObjectDropSound"}]],
    )
    step: int | None = Field(default=None, description="Step at which it happened or will.")
    depth: int | None = Field(
        default=None,
        description="1 for a failure of the task plan, 2+ for a failure during a recovery (nested).",
    )


class LLMUsageOut(_Out):
    calls: int = 0
    tokens: int = 0
    cost_usd: float = 0.0


class RecoveryOut(_Out):
    """A recovery plan (already spliced into the rest of the task plan)."""

    strategy: str | None = Field(description="Recovery strategy of the ontology used.")
    instruction: str | None = None
    plan: list[ActionOut] = Field(description="The new remaining plan; empty when none.")
    source: Source
    validated: bool = Field(description="Checked symbolically against the action model.")
    reason: str | None = Field(default=None, description="Why not validated / why a fallback.")
    substitutions: dict[str, str] = Field(default_factory=dict)
    llm: LLMUsageOut = Field(default_factory=LLMUsageOut)
    rounds: list[dict[str, Any]] = Field(
        default_factory=list, description="LLM rounds: prompt excerpt, grounding, validation."
    )
    adopted: bool = Field(
        default=True, description="Whether the plan became the session's remaining plan."
    )


class PlanCheckOut(_Out):
    """Failures predicted by projecting the plan from the initial observation."""

    failures: list[FailureOut] = Field(default_factory=list)
    repaired_plan: list[ActionOut] | None = None
    recovery: RecoveryOut | None = None
    adopted: bool = Field(default=False, description="Whether the session follows the repair.")
    checked: bool = Field(default=False, description="False when no initial observation was sent.")


class SuccessOut(_Out):
    states: dict[str, list[str]] = Field(default_factory=dict)
    triples: list[list[str]] = Field(default_factory=list)


class TaskOut(_Out):
    name: str
    goal: str | None = None
    success: SuccessOut | None = None
    plan: list[ActionOut] = Field(description="The plan as submitted.")


class HumanOut(_Out):
    id: str
    classes: list[str]


class SessionOut(_CreatedIso, _Out):
    """A newly created session."""

    id: str
    task: TaskOut
    mode: Mode
    humans: list[HumanOut] = Field(default_factory=list)
    plan: list[ActionOut] = Field(description="The plan the session follows (repaired if so).")
    next_action: ActionOut | None
    remaining_plan: list[ActionOut]
    plan_check: PlanCheckOut
    created_at: float


class VerdictOut(_Out):
    """The service's answer to a step or an observation."""

    session_id: str
    event: str = Field(description="Id of the logged event, e.g. 'e3'.")
    step: int = Field(description="1-based number of executed actions so far.")
    status: Status
    failures: list[FailureOut]
    recovery: RecoveryOut | None
    next_action: ActionOut | None = Field(description="Null when the plan is finished.")
    remaining_plan: list[ActionOut]
    done: bool = Field(description="Remaining plan empty and this verdict a success (or a "
                       "failure whose validated recovery leaves nothing to do).")
    deviated: bool = Field(
        default=False, description="The action was not the head of the remaining plan."
    )
    explanation: str | None = Field(
        default=None, description="The step or the failure in plain language, for the human.",
    )
    recovery_depth: int = Field(
        default=0, description="0 outside a recovery; n while the n-th nested recovery runs.",
    )
    bindings: dict[str, str] = Field(
        default_factory=dict,
        description="Products the plan named before they existed (`breadsliced_1`), bound in "
                    "this step to the objects the observation shows (`{plan_name: perceived_id}`); "
                    "the remaining plan already uses the perceived ids.",
    )
    latency_ms: float = Field(description="Server-side time to the verdict.")


class EventOut(_AtIso, _Out):
    """One logged request with the verdict it got."""

    seq: int
    kind: Literal["step", "observation"]
    at: float
    action: ActionOut | None = None
    action_success: bool | None = None
    sound: str | None = None
    observation: dict[str, Any] | None = None
    verdict: VerdictOut


class EventsOut(_Out):
    session_id: str
    events: list[EventOut]


class LatencyOut(_Out):
    count: int = 0
    mean_ms: float = 0.0
    max_ms: float = 0.0
    total_ms: float = 0.0


class CostOut(_Out):
    llm_calls: int = 0
    tokens: int = 0
    cost_usd: float = 0.0
    budget_usd: float = 0.0
    latency: LatencyOut = Field(default_factory=LatencyOut)


class TimelineEntryOut(_AtIso, _Out):
    seq: int
    kind: Literal["step", "observation"]
    at: float
    action: ActionOut | None = None
    status: Status
    failures: list[FailureOut]
    recovery: RecoveryOut | None = None
    deviated: bool = False


class SessionDetailOut(_CreatedIso, _UpdatedIso, _Out):
    """Everything about a session: task, plan, timeline, recoveries, cost."""

    id: str
    task: TaskOut
    mode: Mode
    humans: list[HumanOut]
    plan: list[ActionOut]
    remaining_plan: list[ActionOut]
    next_action: ActionOut | None
    done: bool
    steps: int
    plan_check: PlanCheckOut
    timeline: list[TimelineEntryOut]
    recoveries: list[RecoveryOut]
    cost: CostOut
    created_at: float
    updated_at: float


class SessionSummaryOut(_CreatedIso, _UpdatedIso, _Out):
    id: str
    task: str
    mode: Mode
    steps: int
    failures: int
    done: bool
    created_at: float
    updated_at: float


class SessionListOut(_Out):
    sessions: list[SessionSummaryOut]
    total: int
    limit: int
    offset: int


class DeletedOut(_Out):
    id: str
    deleted: bool = True


class HealthOut(_Out):
    status: Literal["ok", "degraded"]
    version: str
    knowledge_base: bool
    store: bool
    worker: int = Field(
        default=0, description="Process id of the worker that answered (`recover serve "
                               "--workers N` runs N; each has its own Prolog).")

