"""Plain-language explanations: templates by default, the LLM when configured, never missing."""

from __future__ import annotations

import pytest

from llm_fakes import DIRTY_FAILURE, KITCHEN_OBJECTS
from recover.llm.client import Budget, LLMClient, LLMConfig
from recover.llm.explain import explain_failure, explain_step, failure_phrase


def test_step_templates() -> None:
    e = explain_step("put_in(mug_1, sinkbasin_1)", classes=KITCHEN_OBJECTS)
    assert e.text == "I am putting the mug (mug_1) in the sink basin (sinkbasin_1)."
    assert e.source == "template" and e.llm == {"calls": 0, "tokens": 0, "cost_usd": 0.0}
    assert explain_step({"name": "toggle_on", "args": ["faucet_1"]}).text == \
        "I am switching on the faucet (faucet_1)."
    assert explain_step("dance()").text == "I am doing: dance()."


def test_failure_template_uses_the_kb_explanation_and_strategy() -> None:
    e = explain_failure(DIRTY_FAILURE, recovery={"instruction": "Wash the mug in the sink first."})
    assert e.text == ("Something went wrong: the object I need is dirty (DirtyObjFailure). "
                      "mug_1 is dirty, but the plan uses it to serve coffee. "
                      "To fix it: Wash the mug in the sink first.")
    assert failure_phrase("SomeNewOntologyFailure") == "some new ontology"
    assert "cannot recover" in explain_failure(
        DIRTY_FAILURE, recovery={"plan": [], "reason": "no replacement mug"}).text


def test_llm_rephrases_when_configured() -> None:
    pytest.importorskip("litellm", reason="the llm extra is not installed")
    client = LLMClient(LLMConfig(model="gpt-4o", mock_response="I'm grabbing your mug now."))
    e = explain_step("pick_up(mug_1)", client=client, goal="Make coffee")
    assert (e.text, e.source) == ("I'm grabbing your mug now.", "llm")
    assert e.llm["calls"] == 1 and e.llm["tokens"] > 0 and e.llm["cost_usd"] > 0


def test_llm_over_budget_falls_back_to_the_template() -> None:
    client = LLMClient(LLMConfig(model="gpt-4o", mock_response="unused"),
                       budget=Budget(limit_usd=1.0, spent_usd=1.0))
    e = explain_failure(DIRTY_FAILURE, client=client)
    assert e.source == "template" and e.note is not None and "budget" in e.note
    assert e.text.startswith("Something went wrong")
