"""The recovery orchestrator: LLM-Modulo loop, fallbacks, the paper's variants, accounting.

The invariant every test here pins, one way or another: a plan is returned with
``validated: true`` only if the knowledge base accepted exactly that plan.
"""

from __future__ import annotations

import copy
from typing import Any

import pytest

pytest.importorskip("litellm", reason="the llm extra is not installed")

import litellm

from llm_fakes import (
    COFFEE_SUCCESS,
    DIRTY_FAILURE,
    GOOD_PLAN,
    SYMBOLIC_RECOVERY,
    FakeKB,
    kitchen_observation,
)
from recover.actions import parse_action
from recover.llm.client import LLMConfig
from recover.recovery import RecoveryContext, RecoveryResult, recover, verify_step
from recover.testing import FakeLLMServer, FakeReply

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

ORIGINAL_PLAN = GOOD_PLAN[:2] + GOOD_PLAN[8:]  # the coffee plan without washing the mug
TASK = {"name": "Make coffee", "goal": "Make coffee in the mug and serve it on the dining table.",
        "success": COFFEE_SUCCESS, "plan": ORIGINAL_PLAN}
INSTRUCTION = "Wash the dirty object in the sink with the faucet"

GOOD = "\n".join(GOOD_PLAN)
FREE_TEXT_GOOD = "\n".join([
    "1. Walk to the mug.", "2. Pick up the mug.", "3. Go to the sink.",
    "4. Put the mug in the sink basin.", "5. Turn on the faucet.", "6. Turn off the faucet.",
    "7. Pick up the mug.", "8. Pour the mug into the sink.", "9. Go to the coffee machine.",
    "10. Put the mug in the coffee machine.", "11. Turn on the coffee machine.",
    "12. Turn off the coffee machine.", "13. Pick up the mug.", "14. Walk to the dining table.",
    "15. Put the mug on the dining table."])
TWO_IN_HAND = "\n".join(["navigate_to_obj(mug_1)", "pick_up(mug_1)", "navigate_to_obj(mug_2)",
                         "pick_up(mug_2)", "navigate_to_obj(coffeemachine_1)",
                         "put_in(mug_2, coffeemachine_1)"])
HALLUCINATED = "\n".join(["navigate_to_obj(mug_1)", "pick_up(mug_1)",
                          "navigate_to_obj(dishwasher_1)", "put_in(mug_1, dishwasher_1)",
                          "toggle_on(dishwasher_1)"])
SKIPS_WASHING = "\n".join(ORIGINAL_PLAN)  # executable, but the success condition fails
GARBAGE = "I'm sorry, as an AI language model I cannot control robots.\nasd qwe zxc"


def _ctx(kb: FakeKB, *, mode: str = "llm", llm: LLMConfig | None = None,
         embedder: Any = None, **kw: Any) -> RecoveryContext:
    return RecoveryContext(
        kb=kb, session_id="s1", mode=mode,  # type: ignore[arg-type]
        failures=[DIRTY_FAILURE], symbolic=copy.deepcopy(SYMBOLIC_RECOVERY),
        remaining_plan=list(ORIGINAL_PLAN), task=TASK, observation=kitchen_observation(),
        llm=llm, embedder=embedder, **kw)


def _server_cfg(server: FakeLLMServer, **kw: Any) -> LLMConfig:
    base: dict[str, Any] = {"model": "openai/gpt-4o", "api_base": server.url, "timeout_s": 5,
                            "max_retries": 0, "retry_backoff_s": 0}
    base.update(kw)
    return LLMConfig(**base)


def _assert_never_invalid_as_valid(kb: FakeKB, result: RecoveryResult) -> None:
    if result.source == "llm" and result.validated:
        verdict = FakeKB().validate_plan("s1", result.plan)
        assert verdict["valid"], f"an invalid LLM plan was returned as validated: {verdict}"
    if result.source == "symbolic":
        assert result.plan == SYMBOLIC_RECOVERY["plan"]
        assert result.validated is SYMBOLIC_RECOVERY["validated"]


def _price(prompt: int, completion: int) -> float:
    p, c = litellm.cost_per_token(model="gpt-4o", prompt_tokens=prompt, completion_tokens=completion)
    return p + c


# --- the happy paths -------------------------------------------------------------------------
def test_symbolic_mode_returns_the_symbolic_recovery_unchanged(kb: FakeKB) -> None:
    result = recover(_ctx(kb, mode="symbolic"))
    assert (result.source, result.validated, result.strategy) == ("symbolic", True, "WashObject")
    assert result.plan == SYMBOLIC_RECOVERY["plan"] and result.reason == SYMBOLIC_RECOVERY["reason"]
    assert result.llm == {"calls": 0, "tokens": 0, "cost_usd": 0.0} and not result.fallback


def test_exact_plan_validates_in_round_one_without_embeddings(kb: FakeKB,
                                                             exploding_embedder: Any) -> None:
    result = recover(_ctx(kb, llm=LLMConfig(model="gpt-4o", mock_response=GOOD),
                          embedder=exploding_embedder))
    assert (result.source, result.validated) == ("llm", True), result.reason
    assert result.plan == [parse_action(a).to_dict() for a in GOOD_PLAN]
    assert kb.validations == [result.plan], "the returned plan is exactly the validated one"
    assert result.llm["calls"] == 1 and len(result.rounds) == 1
    assert result.rounds[0]["validation"]["valid"] is True
    assert result.strategy == "WashObject" and "round 1" in result.reason
    _assert_never_invalid_as_valid(kb, result)


def test_free_text_numbered_steps_are_grounded_and_validated(kb: FakeKB, embedder: Any) -> None:
    result = recover(_ctx(kb, llm=LLMConfig(model="gpt-4o", mock_response=FREE_TEXT_GOOD),
                          embedder=embedder))
    assert (result.source, result.validated) == ("llm", True), result.rounds[0]
    grounded = result.rounds[0]["grounded"]
    assert [g["action"] for g in grounded] == GOOD_PLAN
    assert all(g["method"] == "embedding" and g["score"] >= 0.6 for g in grounded)
    assert grounded[0]["text"] == "Walk to the mug."


def test_prompt_carries_strategy_and_rules_through_litellm(kb: FakeKB,
                                                           fake_llm: FakeLLMServer) -> None:
    fake_llm.push(GOOD)
    recover(_ctx(kb, llm=_server_cfg(fake_llm)))
    req = fake_llm.completion_requests[0]
    assert req.json is not None and req.json["temperature"] == 0
    assert INSTRUCTION in req.prompt_text and "ONE gripper" in req.prompt_text
    assert "Admissible actions:" in req.prompt_text


# --- the LLM-Modulo loop -------------------------------------------------------------------------
def test_two_objects_in_hand_is_fed_back_and_corrected(kb: FakeKB,
                                                       fake_llm: FakeLLMServer) -> None:
    fake_llm.push(TWO_IN_HAND, GOOD)
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm)))
    assert (result.source, result.validated, len(result.rounds)) == ("llm", True, 2)
    assert result.rounds[0]["validation"]["failed_step"] == 4
    second = fake_llm.completion_requests[1].messages
    assert second[-2] == {"role": "assistant", "content": TWO_IN_HAND}
    feedback = second[-1]["content"]
    assert "step 4, pick_up(mug_2), fails" in feedback
    assert "the gripper already holds mug_1 (the robot has one gripper)" in feedback
    assert result.rounds[0]["feedback"] == feedback
    _assert_never_invalid_as_valid(kb, result)


def test_hallucinated_objects_never_reach_the_plan(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    fake_llm.push(HALLUCINATED, GOOD)
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm)))
    first = result.rounds[0]
    rejected = [g for g in first["grounded"] if g["action"] is None]
    assert len(rejected) == 3 and all("dishwasher_1" in g["reason"] for g in rejected)
    assert "dishwasher_1" not in str(kb.validations[0])
    assert "dishwasher_1" in fake_llm.completion_requests[1].messages[-1]["content"]
    assert result.validated and result.source == "llm"


def test_persistently_invalid_plans_fall_back_to_symbolic(kb: FakeKB,
                                                          fake_llm: FakeLLMServer) -> None:
    fake_llm.push(TWO_IN_HAND, SKIPS_WASHING, HALLUCINATED, GOOD)
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm), max_rounds=3))
    assert len(fake_llm.completion_requests) == 3, "at most max_rounds LLM calls"
    assert (result.source, result.fallback) == ("symbolic", True)
    assert result.validated is True and result.plan == SYMBOLIC_RECOVERY["plan"]
    assert "not valid after 3 round(s)" in result.reason and "fell back" in result.reason
    assert "success condition" in fake_llm.completion_requests[2].messages[-1]["content"]
    assert result.llm["calls"] == 3 and len(result.rounds) == 3
    _assert_never_invalid_as_valid(kb, result)


@pytest.mark.parametrize("replies", [
    [GARBAGE] * 3,
    [FakeReply.garbage()] * 3,
    [FakeReply.error(500)] * 3,
    [FakeReply.error(429)] * 3,
    [FakeReply.error(400)],
    ["", "", ""],
    [TWO_IN_HAND] * 3,
    [HALLUCINATED] * 3,
    [SKIPS_WASHING] * 3,
    [TWO_IN_HAND, FakeReply.error(503)],
])
def test_bad_replies_end_in_a_validated_plan_or_the_symbolic_fallback(
        kb: FakeKB, fake_llm: FakeLLMServer, embedder: Any, replies: list[Any]) -> None:
    fake_llm.push(*replies)
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm), embedder=embedder))
    assert result.source == "symbolic" and result.fallback, result.reason
    _assert_never_invalid_as_valid(kb, result)


def test_timeouts_fall_back_to_symbolic(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    fake_llm.push(FakeReply.timeout(3, GOOD), FakeReply.timeout(3, GOOD))
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm, timeout_s=0.3, max_retries=1)))
    assert result.source == "symbolic" and result.validated is True
    assert "timeout" in result.reason
    assert result.llm == {"calls": 0, "tokens": 0, "cost_usd": 0.0}
    assert [c["ok"] for c in result.calls] == [False, False]


def test_no_llm_configured_falls_back(kb: FakeKB) -> None:
    result = recover(_ctx(kb, llm=None))
    assert result.source == "symbolic" and "no LLM configured" in result.reason


def test_no_symbolic_recovery_and_failing_llm_gives_no_plan(kb: FakeKB,
                                                            fake_llm: FakeLLMServer) -> None:
    fake_llm.push(TWO_IN_HAND)
    ctx = _ctx(kb, llm=_server_cfg(fake_llm), max_rounds=1)
    ctx.symbolic = None
    result = recover(ctx)
    assert (result.plan, result.validated, result.source) == ([], False, "symbolic")
    assert "no symbolic recovery" in result.reason


def test_validator_errors_are_not_blamed_on_the_llm(kb: FakeKB) -> None:
    class Broken(FakeKB):
        def validate_plan(self, sid: str, plan: list[Any]) -> dict[str, Any]:
            raise RuntimeError("prolog time limit exceeded")

    result = recover(_ctx(Broken(), llm=LLMConfig(model="gpt-4o", mock_response=GOOD)))
    assert result.source == "symbolic" and "prolog time limit exceeded" in result.reason
    assert result.llm["calls"] == 1


# --- accounting and budget ---------------------------------------------------------------------
def test_tokens_and_cost_add_up_across_rounds(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    fake_llm.push(TWO_IN_HAND, HALLUCINATED, GOOD)
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm)))
    assert result.validated and len(result.rounds) == 3
    sent = [r["usage"] for r in fake_llm.responses]
    assert [r["usage"]["prompt_tokens"] for r in result.rounds] == [u["prompt_tokens"] for u in sent]
    assert sent[0]["prompt_tokens"] < sent[1]["prompt_tokens"] < sent[2]["prompt_tokens"], \
        "each round carries the conversation so far"
    tokens = sum(u["prompt_tokens"] + u["completion_tokens"] for u in sent)
    cost = sum(_price(u["prompt_tokens"], u["completion_tokens"]) for u in sent)
    assert result.llm["calls"] == 3 and result.llm["tokens"] == tokens
    assert result.llm["cost_usd"] == pytest.approx(cost)
    assert sum(c["cost_usd"] for c in result.calls) == pytest.approx(cost)
    assert sum(r["usage"]["cost_usd"] for r in result.rounds) == pytest.approx(cost, rel=1e-6)


def test_mock_response_accounting(kb: FakeKB) -> None:
    result = recover(_ctx(kb, llm=LLMConfig(model="gpt-4o", mock_response=[TWO_IN_HAND, GOOD])))
    assert result.validated and result.llm["calls"] == 2
    expected = sum(_price(c["prompt_tokens"], c["completion_tokens"]) for c in result.calls)
    assert result.llm["cost_usd"] == pytest.approx(expected) and expected > 0
    assert result.llm["tokens"] == sum(c["prompt_tokens"] + c["completion_tokens"]
                                       for c in result.calls)


def test_unknown_model_is_free_and_said_so(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    fake_llm.push(GOOD)
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm, model="openai/local-llama")))
    assert result.validated and result.llm["cost_usd"] == 0.0 and result.llm["tokens"] > 0
    assert "no price for model" in result.reason


def test_exhausted_budget_makes_no_call(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm), spent_usd=5.0, budget_usd=5.0))
    assert fake_llm.requests == []
    assert result.source == "symbolic" and "budget exhausted" in result.reason


def test_budget_stops_the_loop_between_rounds(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    fake_llm.push(TWO_IN_HAND, GOOD)
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm), spent_usd=4.9999, budget_usd=5.0))
    assert len(fake_llm.completion_requests) == 1
    assert result.source == "symbolic" and "round 2: LLM budget exhausted" in result.reason
    assert result.llm["calls"] == 1 and result.llm["cost_usd"] > 0


# --- the paper's variants -------------------------------------------------------------------
def test_llm_unvalidated_returns_validated_false_and_skips_the_kb(kb: FakeKB) -> None:
    good = recover(_ctx(kb, mode="llm_unvalidated",
                        llm=LLMConfig(model="gpt-4o", mock_response=GOOD)))
    assert (good.source, good.validated) == ("llm", False)
    assert good.plan == [parse_action(a).to_dict() for a in GOOD_PLAN]
    bad = recover(_ctx(kb, mode="llm_unvalidated",
                       llm=LLMConfig(model="gpt-4o", mock_response=TWO_IN_HAND)))
    assert (bad.source, bad.validated) == ("llm", False)  # infeasible, and says it is unchecked
    assert kb.validations == [], "Ont-RePl does not validate"
    assert "not validated" in bad.reason


def test_llm_unvalidated_failure_gives_no_plan_not_a_symbolic_one(kb: FakeKB,
                                                                 fake_llm: FakeLLMServer) -> None:
    fake_llm.push(FakeReply.error(500))
    result = recover(_ctx(kb, mode="llm_unvalidated", llm=_server_cfg(fake_llm)))
    assert (result.plan, result.validated, result.source) == ([], False, "llm")


def test_llm_baseline_prompt_has_no_ontology(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    fake_llm.push(GOOD)
    result = recover(_ctx(kb, mode="llm_baseline", llm=_server_cfg(fake_llm)))
    prompt = fake_llm.completion_requests[0].prompt_text
    assert INSTRUCTION not in prompt and "Admissible actions" not in prompt
    assert str(DIRTY_FAILURE["explanation"]) in prompt
    assert (result.source, result.validated, result.strategy) == ("llm", False, None)
    assert len(result.plan) == len(GOOD_PLAN) and kb.validations == []


@pytest.mark.parametrize("answer, ok, explanation", [
    ("Yes. The mug is in the gripper.", True, "The mug is in the gripper."),
    ("No, the mug fell on the floor.", False, "the mug fell on the floor."),
    ("**No**", False, "the sub-goal was not achieved"),
])
def test_verify_step_parses_yes_no(kb: FakeKB, answer: str, ok: bool, explanation: str) -> None:
    ctx = _ctx(kb, mode="llm_baseline", llm=LLMConfig(model="gpt-4o", mock_response=answer),
               action="pick_up(mug_1)", previous_observation=kitchen_observation(),
               sound="PickUpObjectSound")
    got_ok, got_expl, usage = verify_step(ctx)
    assert (got_ok, got_expl) == (ok, explanation)
    assert usage["calls"] == 1 and usage["tokens"] > 0 and usage["cost_usd"] > 0


def test_verify_step_unanswerable_counts_as_success_and_says_why(kb: FakeKB,
                                                                fake_llm: FakeLLMServer) -> None:
    fake_llm.push("Hmm, hard to tell.", FakeReply.error(500))
    ctx = _ctx(kb, mode="llm_baseline", llm=_server_cfg(fake_llm), action="pick_up(mug_1)")
    assert verify_step(ctx)[:2] == (True, ("not verified: the verifier answered neither Yes nor No "
                                           "('Hmm, hard to tell.')"))
    ok, why, usage = verify_step(ctx)
    assert ok and "not verified" in why and usage["calls"] == 0
    broke = _ctx(kb, mode="llm_baseline", llm=_server_cfg(fake_llm), spent_usd=9, budget_usd=5)
    assert "budget" in verify_step(broke).explanation
    assert verify_step(_ctx(kb, llm=None)).explanation == "not verified: no LLM configured"


def test_result_is_json_ready(kb: FakeKB) -> None:
    import json

    result = recover(_ctx(kb, llm=LLMConfig(model="gpt-4o", mock_response=[TWO_IN_HAND, GOOD])))
    data = json.loads(json.dumps(result.to_dict()))
    assert set(data) >= {"strategy", "plan", "source", "validated", "reason", "llm", "rounds"}
    assert set(data["llm"]) == {"calls", "tokens", "cost_usd"}
    assert set(data["rounds"][0]) >= {"prompt_excerpt", "raw", "grounded", "validation"}
    assert set(data["rounds"][0]["grounded"][0]) >= {"text", "action", "score"}


def test_unknown_mode_is_an_error(kb: FakeKB) -> None:
    with pytest.raises(ValueError, match="unknown recovery mode"):
        recover(_ctx(kb, mode="magic"))


def test_time_limit_bounds_the_whole_recovery(kb: FakeKB, fake_llm: FakeLLMServer) -> None:
    import time

    fake_llm.push(*[FakeReply.timeout(3, GOOD)] * 9)
    t0 = time.perf_counter()
    result = recover(_ctx(kb, llm=_server_cfg(fake_llm, timeout_s=2, max_retries=2),
                          time_limit_s=0.5))
    elapsed = time.perf_counter() - t0
    assert result.source == "symbolic" and result.validated is True
    assert elapsed < 2.5, f"the recovery took {elapsed:.2f}s despite a 0.5s limit (18s without)"
    assert "time limit" in result.reason or "timeout" in result.reason
