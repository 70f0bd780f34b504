"""One list of recovery modes (``recover.sessions.modes``), used everywhere a mode is named."""

from __future__ import annotations

from typing import get_args

from recover.api import schemas
from recover.recovery import orchestrator
from recover.sessions.modes import LLM_MODES, MODES, UNVALIDATED_MODES, Mode
from recover.settings import Settings
from recover_client import bench, cli


def test_every_copy_of_the_mode_list_is_the_enum() -> None:
    assert MODES == ("symbolic", "llm", "llm_unvalidated", "llm_baseline")
    assert get_args(schemas.Mode) == MODES                       # the request schema
    assert get_args(Settings.model_fields["recovery_mode"].annotation) == MODES
    assert orchestrator.MODES is MODES and bench.MODES is MODES
    assert tuple(cli.MODES) == MODES and all(cli.MODES.values())  # --mode choices, with help


def test_what_each_mode_does() -> None:
    assert LLM_MODES == {Mode.LLM, Mode.LLM_UNVALIDATED, Mode.LLM_BASELINE}
    assert UNVALIDATED_MODES == {Mode.LLM_UNVALIDATED, Mode.LLM_BASELINE}
    assert [m for m in Mode if m.llm_detects] == [Mode.LLM_BASELINE]
    assert bench.UNVALIDATED_MODES is UNVALIDATED_MODES


def test_a_mode_is_its_contract_string() -> None:
    """Stored and posted modes are strings: they compare equal and serialise unchanged."""
    assert Mode("llm_baseline") is Mode.LLM_BASELINE and Mode.LLM == "llm"
    assert "llm_unvalidated" in UNVALIDATED_MODES and f"{Mode.SYMBOLIC}" == "symbolic"
