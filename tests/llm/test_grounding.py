"""Grounding LLM lines to admissible actions: exact syntax first, then embeddings."""

from __future__ import annotations

import sys
from typing import Any

import pytest

from llm_fakes import KITCHEN_OBJECTS, kitchen_pool
from recover.llm import grounding as grounding_mod
from recover.llm.client import LLMExtraMissing
from recover.llm.grounding import (
    DEFAULT_THRESHOLD,
    Grounder,
    class_words,
    render_action,
    split_lines,
    verb_actions,
)

FOCUS = ["mug_1", "sinkbasin_1", "coffeemachine_1", "diningtable_1"]


def _grounder(embedder: Any, **kw: Any) -> Grounder:
    return Grounder(kitchen_pool(), classes=KITCHEN_OBJECTS, focus=FOCUS,
                    embedder=embedder, **kw)


# --- no model needed --------------------------------------------------------------------------
def test_rendering_actions_as_english() -> None:
    assert render_action("put_in(mug_1, sinkbasin_1)", classes=KITCHEN_OBJECTS) == \
        "put the mug in the sink basin"
    assert render_action({"name": "toggle_on", "args": ["coffeemachine_1"]}) == \
        "turn on the coffeemachine"  # without classes the id is all we have
    assert class_words("TomatoSliced") == "tomato slice"
    assert class_words("EggCracked") == "cracked egg"
    assert class_words("StoveBurner") == "stove burner"


def test_split_lines_strips_numbering_bullets_fences_and_headers() -> None:
    reply = ("Here is the new plan:\n```\n1. Walk to the mug.\n2) Pick up the mug\n- **Step 3:** "
             "Go to the sink\n* put_in(mug_1, sinkbasin_1)\n\n```\n4 Turn on the faucet\n---")
    assert split_lines(reply) == ["Walk to the mug.", "Pick up the mug", "Go to the sink",
                                  "put_in(mug_1, sinkbasin_1)", "Turn on the faucet"]


def test_verb_gate() -> None:
    assert verb_actions("Take the egg out of the fridge") == ("pick_up",)
    assert verb_actions("Then turn the faucet on") == ("toggle_on",)
    assert verb_actions("Switch off the tap") == ("toggle_off",)
    assert verb_actions("Move to the stove") == ("navigate_to_obj",)
    assert verb_actions("Move the pan to the stove") == ("put_in", "put_on")
    assert verb_actions("Check that the mug is clean") is None


def test_exact_syntax_is_parsed_without_embeddings(exploding_embedder: Any) -> None:
    g = _grounder(exploding_embedder)
    result = g.ground("1. navigate_to_obj(mug_1)\n2. `pick_up(mug_1)`\n"
                      "3. put_in( mug_1 , 'sinkbasin_1' ).\nnavigate_to_obj(faucet_1) - go there")
    assert [s.action for s in result.steps] == [
        "navigate_to_obj(mug_1)", "pick_up(mug_1)", "put_in(mug_1, sinkbasin_1)",
        "navigate_to_obj(faucet_1)"]
    assert all(s.method == "exact" and s.score == 1.0 for s in result.steps)
    assert result.plan[2] == {"name": "put_in", "args": ["mug_1", "sinkbasin_1"]}


def test_exact_syntax_with_hallucinated_objects_is_rejected(exploding_embedder: Any) -> None:
    g = _grounder(exploding_embedder)
    result = g.ground("pick_up(spoon_1)\nput_in(mug_1, dishwasher_1)\npick_up(mug_1, mug_2)")
    assert [s.action for s in result.steps] == [None, None, None]
    assert "spoon_1" in (result.steps[0].reason or "")
    assert "dishwasher_1" in (result.steps[1].reason or "")
    assert "argument" in (result.steps[2].reason or "")  # wrong arity


def test_exact_but_not_admissible_is_kept_for_the_validator(exploding_embedder: Any) -> None:
    step = _grounder(exploding_embedder).ground("pick_up(fridge_1)").steps[0]
    assert step.action == "pick_up(fridge_1)" and step.admissible is False


def test_several_calls_on_one_line_become_several_steps(exploding_embedder: Any) -> None:
    result = _grounder(exploding_embedder).ground("pick_up(mug_1), navigate_to_obj(sinkbasin_1)")
    assert [s.action for s in result.steps] == ["pick_up(mug_1)", "navigate_to_obj(sinkbasin_1)"]


def test_missing_extra_gives_an_install_hint(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(grounding_mod, "_embedder", None)
    monkeypatch.setitem(sys.modules, "sentence_transformers", None)
    g = Grounder(["pick_up(mug_1)"])
    with pytest.raises(LLMExtraMissing) as info:
        g.ground("Grab the mug")
    assert "pip install 'recover[llm]'" in str(info.value)
    assert isinstance(info.value, ImportError)


# --- with the real model (loaded once per session) -------------------------------------------
def test_free_text_numbered_steps_ground_correctly(embedder: Any) -> None:
    reply = ("1. Walk to the mug.\n2. Pick up the mug.\n3. Go to the sink.\n"
             "4. Place the mug in the sink basin.\n5. Turn the faucet on.\n6. Switch off the tap.\n"
             "7. Take the mug out of the sink.\n8. Empty the mug into the sink.\n"
             "9. Navigate to the coffee machine.\n10. Put the mug into the coffee maker.\n"
             "11. Start the coffee machine.")
    result = _grounder(embedder).ground(reply)
    assert [s.action for s in result.steps] == [
        "navigate_to_obj(mug_1)", "pick_up(mug_1)", "navigate_to_obj(sinkbasin_1)",
        "put_in(mug_1, sinkbasin_1)", "toggle_on(faucet_1)", "toggle_off(faucet_1)",
        "pick_up(mug_1)", "pour(mug_1, sinkbasin_1)", "navigate_to_obj(coffeemachine_1)",
        "put_in(mug_1, coffeemachine_1)", "toggle_on(coffeemachine_1)"]
    assert all(s.method == "embedding" and s.score >= DEFAULT_THRESHOLD for s in result.steps)


def test_ids_in_free_text_select_the_object(embedder: Any) -> None:
    result = _grounder(embedder).ground("Pick up mug_2\nWalk over to mug_2.\n"
                                        "Put mug_2 in the coffee machine\nPick up the second mug")
    assert [s.action for s in result.steps] == [
        "pick_up(mug_2)", "navigate_to_obj(mug_2)", "put_in(mug_2, coffeemachine_1)",
        "pick_up(mug_2)"]


def test_garbage_and_chit_chat_are_rejected(embedder: Any) -> None:
    result = _grounder(embedder).ground(
        "I'm sorry, I can't help with that.\nasdkj qweoiu zxcmn\nThe task is complete.\n"
        "Wait for 5 seconds\nCheck that the mug is clean\nWash the mug\nPick up the banana\n"
        "Walk to the dishwasher")
    assert result.plan == [], [s.to_dict() for s in result.steps if s.action]
    assert all(s.reason for s in result.steps)


# Paraphrases of admissible actions and lines that are not (hallucinated objects, commentary,
# garbage): the evidence behind DEFAULT_THRESHOLD (see recover.llm.grounding's docstring).
POSITIVES = {
    "Walk to the mug.": "navigate_to_obj(mug_1)", "Go to the sink": "navigate_to_obj(sinkbasin_1)",
    "Grab the mug from the counter": "pick_up(mug_1)",
    "Put the mug into the sink": "put_in(mug_1, sinkbasin_1)",
    "Turn the faucet on to wash the mug": "toggle_on(faucet_1)",
    "Switch off the tap": "toggle_off(faucet_1)", "Turn off the water": "toggle_off(faucet_1)",
    "Switch the coffee machine off": "toggle_off(coffeemachine_1)",
    "Open the refrigerator": "open_obj(fridge_1)", "Close the fridge door": "close_obj(fridge_1)",
    "Take the egg out of the fridge": "pick_up(egg_1)", "Pick up the knife": "pick_up(knife_1)",
    "Cut the tomato into slices": "slice_obj(tomato_1)",
    "Pour the water out of the mug into the sink": "pour(mug_1, sinkbasin_1)",
    "Place the mug on the dining table": "put_on(mug_1, diningtable_1)",
    "Walk to the dining table": "navigate_to_obj(diningtable_1)",
    "Throw the egg in the garbage can": "put_in(egg_1, garbagecan_1)",
    "Move to the stove": "navigate_to_obj(stoveburner_1)",
    "Put the pan on the stove": "put_on(pan_1, stoveburner_1)",
    "Go to the other counter": "navigate_to_obj(countertop_2)",
}
NOT_ACTIONS = ["I'm sorry, I can't help with that.", "asdkj qweoiu zxcmn",
               "Note: the robot has only one arm", "Let me think step by step",
               "lorem ipsum dolor sit amet", "Ask the human for help"]


def test_threshold_calibration(embedder: Any) -> None:
    g = _grounder(embedder, threshold=0.0, unknown_verb_threshold=0.0)
    pos = g.ground("\n".join(POSITIVES)).steps
    neg = g.ground("\n".join(NOT_ACTIONS)).steps
    wrong = [(s.text, s.action) for s, want in zip(pos, POSITIVES.values(), strict=True) if s.action != want]
    assert not wrong, f"paraphrases grounded to the wrong action: {wrong}"
    low = min(s.score for s in pos)
    high = max(s.score for s in neg)
    assert high < 0.4 < DEFAULT_THRESHOLD <= low, (
        f"no margin around the threshold: non-actions up to {high:.3f}, paraphrases from {low:.3f}")


def test_action_texts_are_encoded_once_and_only_when_needed(embedder: Any) -> None:
    class Counting:
        def __init__(self) -> None:
            self.texts: list[str] = []

        def encode(self, sentences: Any) -> Any:
            self.texts.extend(sentences)
            return embedder.encode(sentences)

    counting = Counting()
    g = _grounder(counting)
    g.ground("Pick up the mug.\nPut the mug in the sink.")
    first = list(counting.texts)
    assert "pick up the mug" in first and "put the mug in the sink basin" in first
    assert "put the tomato on the pan" not in first, "pairs over objects the line does not name"
    assert len(first) < len(g.admissible) / 2
    counting.texts.clear()
    g.ground("Pick up the mug.\nPut the mug in the sink.")
    assert counting.texts == ["Pick up the mug.", "Put the mug in the sink."], \
        "the second time only the LLM's lines are encoded"
    counting.texts.clear()
    g.ground("pick_up(mug_1)")
    assert counting.texts == [], "exact syntax needs no embeddings"


def test_action_vectors_are_reused_by_the_next_grounder(embedder: Any) -> None:
    class Counting:
        def __init__(self) -> None:
            self.encoded = 0

        def encode(self, sentences: Any) -> Any:
            self.encoded += len(sentences)
            return embedder.encode(sentences)

    counting = Counting()
    _grounder(counting).ground("Walk to the mug.")
    first = counting.encoded
    second = _grounder(counting).ground("Walk to the mug.")
    assert counting.encoded - first == 1, "only the LLM line is encoded the second time"
    assert second.steps[0].action == "navigate_to_obj(mug_1)"
