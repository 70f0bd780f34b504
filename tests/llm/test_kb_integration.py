"""The LLM-Modulo loop against the real Prolog knowledge base (skipped when it is absent).

Unit tests use ``FakeKB``; this checks that the orchestrator and the lead's
``recover.kb.KnowledgeBase`` agree on the contract of INTERNALS §5 (``validate_plan``'s
1-based ``failed_step`` and its reason, ``admissible_actions``, ``strategies``,
``class_info``), with litellm's offline ``mock_response`` as the LLM.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

pytest.importorskip("litellm", reason="the llm extra is not installed")

from llm_fakes import COFFEE_SUCCESS, GOOD_PLAN, kitchen_observation
from recover.actions import parse_action
from recover.llm.client import LLMConfig
from recover.recovery import RecoveryContext, recover

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

ORIGINAL_PLAN = GOOD_PLAN[:2] + GOOD_PLAN[8:]
TWO_IN_HAND = "\n".join(["navigate_to_obj(mug_1)", "pick_up(mug_1)", "navigate_to_obj(mug_2)",
                         "pick_up(mug_2)"])


@pytest.fixture(scope="module")
def real_kb() -> Iterator[Any]:
    try:
        from recover.kb import KnowledgeBase
    except ImportError as exc:
        pytest.skip(f"recover.kb is not importable yet (the Prolog KnowledgeBase): {exc}")
    kb = KnowledgeBase.start()
    try:
        yield kb
    finally:
        kb.close()


@pytest.fixture
def session(real_kb: Any) -> Iterator[tuple[Any, dict[str, Any]]]:
    """A coffee session whose mug is dirty: plan_check predicts it and recovers symbolically."""
    obs = kitchen_observation()
    real_kb.create_session("llm-it", success=COFFEE_SUCCESS, observation=obs)
    pc = real_kb.plan_check("llm-it", [parse_action(a).to_dict() for a in ORIGINAL_PLAN], obs)
    # the mappings the session pipeline hands the orchestrator (failures as FailureOut dicts,
    # the symbolic recovery as RecoveryPlan.to_dict())
    from recover.sessions import views

    check = {"failures": [views.failure(f) for f in pc.failures],
             "recovery": pc.recovery.to_dict() if pc.recovery is not None else None}
    try:
        yield real_kb, check
    finally:
        real_kb.delete_session("llm-it")


def _ctx(kb: Any, check: dict[str, Any], reply: Any, **kw: Any) -> RecoveryContext:
    return RecoveryContext(
        kb=kb, session_id="llm-it", mode="llm", failures=check["failures"],
        symbolic=check["recovery"], remaining_plan=list(ORIGINAL_PLAN),
        task={"name": "Make coffee", "goal": "Serve coffee in a clean mug.",
              "success": COFFEE_SUCCESS, "plan": ORIGINAL_PLAN},
        observation=kitchen_observation(), llm=LLMConfig(model="gpt-4o", mock_response=reply),
        **kw)


def test_real_kb_feedback_loop_validates_the_corrected_plan(session: Any) -> None:
    kb, check = session
    assert check["failures"], "the dirty mug should be predicted by plan_check"
    result = recover(_ctx(kb, check, [TWO_IN_HAND, "\n".join(GOOD_PLAN)]))
    assert (result.source, result.validated, len(result.rounds)) == ("llm", True, 2), result.reason
    first = result.rounds[0]["validation"]
    assert first["valid"] is False and first["failed_step"] == 4
    assert "pick_up(mug_2)" in result.rounds[0]["feedback"]
    assert kb.validate_plan("llm-it", result.plan)["valid"] is True
    assert result.strategy and result.instruction  # from the ontology, via the verdict


def test_real_kb_persistent_failure_falls_back_to_its_symbolic_recovery(session: Any) -> None:
    kb, check = session
    prompts: list[str] = []

    def llm(messages: list[dict[str, Any]]) -> str:
        prompts.append(messages[-1]["content"])
        return TWO_IN_HAND

    result = recover(_ctx(kb, check, llm, max_rounds=2))
    assert result.source == "symbolic" and result.fallback
    assert result.plan == check["recovery"]["plan"]
    assert result.validated is bool(check["recovery"]["validated"])
    if result.validated:
        assert kb.validate_plan("llm-it", result.plan)["valid"] is True
    assert len(prompts) == 2
    strategies = kb.strategies(check["failures"][0]["class"])
    assert strategies and strategies[0]["instruction"] in prompts[0], \
        "the ontology's recovery instruction reaches the LLM"
    assert "step 4, pick_up(mug_2), fails" in prompts[1]


def test_real_kb_free_text_plan_is_grounded_with_ontology_capabilities(
        session: Any, embedder: Any) -> None:
    kb, check = session
    free_text = "\n".join([
        "1. Walk to the mug.", "2. Pick up the mug.", "3. Go to the sink.",
        "4. Put the mug in the sink basin.", "5. Turn on the faucet.", "6. Turn off the faucet.",
        "7. Pick up the mug.", "8. Pour the mug into the sink.", "9. Go to the coffee machine.",
        "10. Put the mug in the coffee machine.", "11. Turn on the coffee machine.",
        "12. Turn off the coffee machine.", "13. Pick up the mug.",
        "14. Walk to the dining table.", "15. Put the mug on the dining table."])
    result = recover(_ctx(kb, check, free_text, embedder=embedder))
    grounded = [g["action"] for g in result.rounds[0]["grounded"]]
    assert grounded == GOOD_PLAN
    assert (result.source, result.validated) == ("llm", True), result.reason
