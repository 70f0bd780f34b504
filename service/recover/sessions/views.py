"""The response bodies of the session API, built in ONE place from typed results.

Each function returns the dict of one ``recover.api.schemas`` model (named in its
docstring); the route's ``response_model`` validates and serialises it, so a field the
model lacks cannot slip out and a field it requires cannot be forgotten without a failing
test. The dicts are also what the event log stores (``verdict``) and what the timeline page
(``api/ui.py``) reads, which is why they are built here and not by pydantic at the route.

An action is returned as ``{"name", "args", "text"}``; ``text`` is rendered here and only
here, by :func:`recover.actions.action_view` (Prolog answers ``{name, args}`` only).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from recover.actions import Action, action_view
from recover.kb import FailureResult, PlanCheck, RecoveryPlan
from recover.store import EventRecord, SessionRecord

from .results import Recovery

__all__ = [
    "actions",
    "failure",
    "recovery",
    "plan_check",
    "unchecked_plan_check",
    "session",
    "session_detail",
    "session_events",
    "session_list",
    "deleted",
]


def actions(plan: Iterable[Action | Mapping[str, Any]]) -> list[dict[str, Any]]:
    """``list[ActionOut]``."""
    return [action_view(a) for a in plan]


def _next(remaining: Sequence[Any]) -> dict[str, Any] | None:
    return action_view(remaining[0]) if remaining else None


def failure(f: FailureResult, *, depth: int | None = None) -> dict[str, Any]:
    """``FailureOut``; ``depth`` only for the failures of a step (plan checks have none)."""
    out: dict[str, Any] = {"class": f.cls, "categories": list(f.categories),
                           "explanation": f.explanation, "evidence": f.evidence, "step": f.step}
    if depth is not None:
        out["depth"] = depth
    return out


def recovery(r: Recovery) -> dict[str, Any]:
    """``RecoveryOut``."""
    return {
        "strategy": r.strategy,
        "instruction": r.instruction,
        "plan": actions(r.plan),
        "source": r.source,
        "validated": r.validated,
        "reason": r.reason,
        "substitutions": dict(r.substitutions),
        "llm": r.llm.public(),
        "rounds": [dict(x) for x in r.rounds],
        "adopted": r.adopted,
    }


def unchecked_plan_check() -> dict[str, Any]:
    """``PlanCheckOut`` of a session created without an initial observation."""
    return {"failures": [], "repaired_plan": None, "recovery": None, "adopted": False,
            "checked": False}


def plan_check(pc: PlanCheck, *, adopted: bool) -> dict[str, Any]:
    """``PlanCheckOut`` of a projected plan."""
    rec: RecoveryPlan | None = pc.recovery
    repaired = pc.repaired_plan
    return {
        "failures": [failure(f) for f in pc.failures],
        "repaired_plan": actions(repaired) if repaired is not None else None,
        "recovery": recovery(Recovery.from_kb(rec, adopted=adopted)) if rec is not None else None,
        "adopted": adopted,
        "checked": True,
    }


def _task(doc: Mapping[str, Any]) -> dict[str, Any]:
    task = doc["task"]
    return {"name": task["name"], "goal": task.get("goal"), "success": task.get("success"),
            "plan": actions(task["plan"])}


def session(rec: SessionRecord) -> dict[str, Any]:
    """``SessionOut``."""
    remaining = rec.state["remaining"]
    return {
        "id": rec.id,
        "task": _task(rec.doc),
        "mode": rec.doc["mode"],
        "humans": rec.doc["humans"],
        "plan": actions(rec.doc["plan"]),
        "next_action": _next(remaining),
        "remaining_plan": actions(remaining),
        "plan_check": rec.doc["plan_check"],
        "created_at": rec.created_at,
    }


def _logged_action(e: EventRecord) -> dict[str, Any] | None:
    return action_view(e.data["action"]) if e.data.get("action") else None


def session_detail(rec: SessionRecord, events: Sequence[EventRecord]) -> dict[str, Any]:
    """``SessionDetailOut``: the session, its timeline of verdicts, recoveries and cost."""
    timeline, recoveries = [], []
    for e in events:
        v = e.data["verdict"]
        timeline.append({
            "seq": e.seq, "kind": e.kind, "at": e.at, "action": _logged_action(e),
            "status": v["status"], "failures": v["failures"], "recovery": v["recovery"],
            "deviated": v.get("deviated", False),
        })
        if v["recovery"] is not None:
            recoveries.append(v["recovery"])
    st = rec.state
    lat = st["latency"]
    out = session(rec)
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


def session_events(sid: str, events: Sequence[EventRecord]) -> dict[str, Any]:
    """``EventsOut``: every logged request with the verdict it got."""
    return {"session_id": sid, "events": [
        {"seq": e.seq, "kind": e.kind, "at": e.at, "action": _logged_action(e),
         "action_success": e.data.get("action_success"), "sound": e.data.get("sound"),
         "observation": e.data.get("observation"), "verdict": e.data["verdict"]}
        for e in events
    ]}


def session_list(records: Sequence[SessionRecord], *, total: int, limit: int,
                 offset: int) -> dict[str, Any]:
    """``SessionListOut``."""
    return {"total": total, "limit": limit, "offset": offset, "sessions": [
        {"id": r.id, "task": r.doc["task"]["name"], "mode": r.doc["mode"],
         "steps": r.state["steps"], "failures": r.state["failures"], "done": r.state["done"],
         "created_at": r.created_at, "updated_at": r.updated_at}
        for r in records
    ]}


def deleted(sid: str) -> dict[str, Any]:
    """``DeletedOut``."""
    return {"id": sid, "deleted": True}
