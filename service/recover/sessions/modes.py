"""The recovery modes (INTERNALS.md §7): the ONE list, as an enum and as its Literal.

Every place that needs the modes (settings, the request schema, the orchestrator, the
session pipeline, the CLI, the benchmark) reads them from here, so a new mode is added in
one place. :class:`Mode` is a ``StrEnum``: its members *are* the strings of the contract
(``Mode.LLM == "llm"``), so a mode read back from the store or a request compares equal to
the member. :data:`ModeName` is the same list as a ``Literal`` for pydantic fields, where
the Literal keeps the public JSON schema and the 422 wording exactly as they were; the
import-time check below keeps the two from drifting.

This module imports nothing of the service (no FastAPI, no Prolog), so the client side
(``recover_client.cli``, ``recover_client.bench``) can use it cheaply.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Literal, get_args

__all__ = ["Mode", "ModeName", "MODES", "LLM_MODES", "UNVALIDATED_MODES"]


class Mode(StrEnum):
    """How a session recovers from a failure."""

    #: The knowledge base's symbolic recovery (the default: no LLM, no cost).
    SYMBOLIC = "symbolic"
    #: RECOVER: an LLM plan, grounded and validated symbolically, symbolic fallback.
    LLM = "llm"
    #: The paper's Ont-RePl: the ontology-enhanced LLM plan, grounded, not validated.
    LLM_UNVALIDATED = "llm_unvalidated"
    #: The paper's LLM-only baseline: an LLM verifies every step and re-plans, unvalidated.
    LLM_BASELINE = "llm_baseline"

    @property
    def uses_llm(self) -> bool:
        """Whether a failure in this mode consults the LLM orchestrator."""
        return self is not Mode.SYMBOLIC

    @property
    def validates(self) -> bool:
        """Whether a recovery is adopted only when the knowledge base validated it (the
        other modes adopt any non-empty plan: measuring that is what they exist for)."""
        return self in (Mode.SYMBOLIC, Mode.LLM)

    @property
    def llm_detects(self) -> bool:
        """Whether an LLM, not the Prolog rules, judges each step (the baseline's LLM-SGV)."""
        return self is Mode.LLM_BASELINE

    @property
    def description(self) -> str:
        """One line for people (``recover run --help``, ``recover list``)."""
        return _DESCRIPTIONS[self]


_DESCRIPTIONS: dict[Mode, str] = {
    Mode.SYMBOLIC: "the symbolic planner recovers (default; no LLM, no cost)",
    Mode.LLM: "the LLM proposes the recovery, validated symbolically (needs RECOVER_LLM_MODEL)",
    Mode.LLM_UNVALIDATED: "the LLM's recovery is used without symbolic validation (an ablation)",
    Mode.LLM_BASELINE: "an LLM detects and recovers, no Prolog (the paper's LLM-only baseline)",
}

#: The modes as a Literal, for pydantic fields (schema and error wording unchanged).
ModeName = Literal["symbolic", "llm", "llm_unvalidated", "llm_baseline"]

#: The mode names in order (the first is the default).
MODES: tuple[str, ...] = tuple(m.value for m in Mode)
#: Modes that ask the LLM orchestrator on a failure.
LLM_MODES: frozenset[Mode] = frozenset(m for m in Mode if m.uses_llm)
#: Modes whose recoveries are, by definition, never validated symbolically.
UNVALIDATED_MODES: frozenset[Mode] = frozenset(m for m in Mode if not m.validates)

if get_args(ModeName) != MODES:  # pragma: no cover - a programming error, caught at import
    raise RuntimeError(f"ModeName {get_args(ModeName)} and Mode {MODES} differ")
