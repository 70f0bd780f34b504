"""Typed results of the step pipeline: LLM usage and the recovery a step ends with.

A recovery comes from one of two producers — the knowledge base's symbolic
:class:`recover.kb.RecoveryPlan` or the orchestrator's
:class:`recover.recovery.orchestrator.RecoveryResult` — and is normalised here, once, into a
:class:`Recovery`, which :func:`recover.sessions.views.recovery` renders as ``RecoveryOut``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from recover.actions import Action, trusted_plan
from recover.kb import RecoveryPlan

__all__ = ["Usage", "Recovery", "SOURCES"]

#: Who made a recovery plan (``RecoveryOut.source``).
SOURCES = ("symbolic", "llm")


@dataclass(frozen=True)
class Usage:
    """LLM usage in the public ``{calls, tokens, cost_usd}`` shape."""

    calls: int = 0
    tokens: int = 0
    cost_usd: float = 0.0

    @classmethod
    def of(cls, value: Any) -> Usage:
        """From a ``{calls, tokens, cost_usd}`` mapping (missing or null fields are 0)."""
        get = value.get if isinstance(value, Mapping) else (lambda k, d=None: getattr(value, k, d))
        return cls(int(get("calls", 0) or 0), int(get("tokens", 0) or 0),
                   float(get("cost_usd", 0.0) or 0.0))

    def __bool__(self) -> bool:
        return bool(self.calls or self.tokens or self.cost_usd)

    def __add__(self, other: Usage) -> Usage:
        return Usage(self.calls + other.calls, self.tokens + other.tokens,
                     self.cost_usd + other.cost_usd)

    def public(self) -> dict[str, Any]:
        return {"calls": self.calls, "tokens": self.tokens, "cost_usd": self.cost_usd}


def add_usage(a: Usage | None, b: Usage | None) -> Usage | None:
    """The sum, None when neither is known."""
    if a is None or b is None:
        return a or b
    return a + b


@dataclass(frozen=True)
class Recovery:
    """The recovery of one step (or of a plan check), whoever made it.

    ``plan`` is the new remaining plan; ``adopted`` whether the session follows it.
    """

    strategy: str | None
    instruction: str | None
    plan: tuple[Action, ...]
    source: str
    validated: bool
    reason: str | None
    substitutions: dict[str, str] = field(default_factory=dict)
    llm: Usage = Usage()
    rounds: tuple[dict[str, Any], ...] = ()
    adopted: bool = False

    @classmethod
    def from_kb(cls, rec: RecoveryPlan, *, adopted: bool) -> Recovery:
        return cls(strategy=rec.strategy, instruction=rec.instruction, plan=rec.plan,
                   source="symbolic", validated=rec.validated, reason=rec.reason or None,
                   adopted=adopted)

    @classmethod
    def from_orchestrator(cls, result: Any, *, adopted: bool) -> Recovery:
        """From an orchestrator ``RecoveryResult``."""
        source = result.source if result.source in SOURCES else "symbolic"
        return cls(
            strategy=result.strategy, instruction=result.instruction,
            plan=trusted_plan(result.plan), source=source, validated=bool(result.validated),
            reason=result.reason or None,
            substitutions={str(k): str(v) for k, v in dict(result.substitutions or {}).items()},
            llm=Usage.of(result.llm or {}),
            rounds=tuple(dict(r) if isinstance(r, Mapping) else {"round": str(r)}
                         for r in result.rounds or ()),
            adopted=adopted)

    @classmethod
    def none(cls, reason: str) -> Recovery:
        """No recovery (no strategy applies, or the nesting bound is reached)."""
        return cls(strategy=None, instruction=None, plan=(), source="symbolic",
                   validated=False, reason=reason)
