"""Issue 11, item 4: an LLM recovery is bounded — in time, in reply size, in plan length.

A hanging endpoint, a 20,000-line reply and a 20,000-step plan must each end in a bounded
answer (the symbolic recovery, or an empty plan with the reason), never in minutes of
grounding, a 22 MB event row or a session bricked by an over-long plan.
"""

from __future__ import annotations

import copy
import json
import time
from typing import Any

import pytest

pytest.importorskip("litellm", reason="the llm extra is not installed")

from llm_fakes import (
    COFFEE_SUCCESS,
    DIRTY_FAILURE,
    GOOD_PLAN,
    SYMBOLIC_RECOVERY,
    FakeKB,
    kitchen_observation,
)
from recover.llm.client import LLMConfig
from recover.recovery import RecoveryContext, recover
from recover.testing import FakeLLMServer, FakeReply

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

TASK = {"name": "Make coffee", "goal": "Make coffee in the mug.", "success": COFFEE_SUCCESS,
        "plan": GOOD_PLAN[:2] + GOOD_PLAN[8:]}


def _ctx(kb: FakeKB, server: FakeLLMServer, *, mode: str = "llm", **kw: Any) -> RecoveryContext:
    cfg = LLMConfig(model="openai/gpt-4o", api_base=server.url, timeout_s=kw.pop("timeout_s", 5),
                    max_retries=kw.pop("retries", 0), retry_backoff_s=0)
    return RecoveryContext(
        kb=kb, session_id="s1", mode=mode,  # type: ignore[arg-type]
        failures=[DIRTY_FAILURE], symbolic=copy.deepcopy(SYMBOLIC_RECOVERY),
        remaining_plan=list(TASK["plan"]), task=TASK, observation=kitchen_observation(),
        llm=cfg, **kw)


def test_a_huge_reply_is_cut_before_grounding_and_storing(kb: FakeKB,
                                                          fake_llm: FakeLLMServer) -> None:
    reply = "\n".join(GOOD_PLAN + ["navigate_to_obj(mug_2)"] * 20_000)
    fake_llm.push(reply)
    t0 = time.perf_counter()
    result = recover(_ctx(kb, fake_llm, max_reply_lines=len(GOOD_PLAN), max_reply_bytes=50_000))
    took = time.perf_counter() - t0
    assert took < 10, f"grounding took {took:.1f}s (156 s before)"
    assert result.source == "llm" and result.validated is True
    assert "first 15 lines" in result.reason or "lines were read" in result.reason
    stored = json.dumps(result.to_dict())
    assert len(stored) < 100_000, f"{len(stored)} bytes would be stored (22.7 MB before)"
    assert result.rounds[0]["truncated"]


def test_bytes_are_capped_on_a_character_boundary(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    fake_llm.push("é" * 10_000)
    result = recover(_ctx(kb, fake_llm, mode="llm_unvalidated", max_reply_bytes=301))
    raw = result.rounds[0]["raw"]
    assert len(raw.encode("utf-8")) <= 301 and set(raw) == {"é"}
    assert result.plan == []


def test_an_unvalidated_plan_longer_than_max_plan_len_is_refused(kb: FakeKB,
                                                                 fake_llm: FakeLLMServer) -> None:
    fake_llm.push("\n".join(GOOD_PLAN * 40))  # 600 grounded steps
    result = recover(_ctx(kb, fake_llm, mode="llm_unvalidated", max_plan_len=50,
                          max_reply_lines=10_000, max_reply_bytes=10_000_000))
    assert result.plan == [] and result.validated is False
    assert "more than the 50" in result.reason


def test_a_validated_mode_plan_too_long_falls_back(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    fake_llm.push("\n".join(GOOD_PLAN))
    result = recover(_ctx(kb, fake_llm, max_plan_len=5))
    assert result.source == "symbolic" and result.plan == SYMBOLIC_RECOVERY["plan"]
    assert "more than the 5" in result.reason


def test_a_hanging_endpoint_is_cut_by_the_deadline_with_retries(kb: FakeKB,
                                                                fake_llm: FakeLLMServer) -> None:
    fake_llm.push(*[FakeReply.timeout(30, "\n".join(GOOD_PLAN))] * 6)
    t0 = time.perf_counter()
    result = recover(_ctx(kb, fake_llm, timeout_s=30, retries=3, time_limit_s=1.0,
                          max_rounds=3))
    took = time.perf_counter() - t0
    assert took < 3.0, f"a 1 s deadline took {took:.1f}s (96-250 s before)"
    assert result.source == "symbolic" and result.validated is True
