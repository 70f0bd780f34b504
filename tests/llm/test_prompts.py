"""The prompts carry what the paper and REFLECT put in them, and nothing the baseline must lack."""

from __future__ import annotations

from typing import Any

from llm_fakes import (
    COFFEE_SUCCESS,
    DIRTY_FAILURE,
    GOOD_PLAN,
    FakeKB,
    kitchen_observation,
    kitchen_pool,
)
from recover.llm.prompts import (
    baseline_replanner_messages,
    describe_observation,
    describe_success,
    parse_yes_no,
    replanner_messages,
    validation_feedback,
    verifier_messages,
)

GOAL = "Make a cup of coffee and serve it on the dining table."
TASK: dict[str, Any] = {"name": "Make coffee", "goal": GOAL, "success": COFFEE_SUCCESS,
                        "plan": GOOD_PLAN[8:]}
INSTRUCTION = "Wash the dirty object in the sink with the faucet before using it"


def _user(messages: list[dict[str, str]]) -> str:
    assert messages[-1]["role"] == "user"
    return messages[-1]["content"]


def test_replanner_prompt_has_the_papers_inputs_and_the_rules() -> None:
    kb = FakeKB()
    msgs = replanner_messages(
        task=TASK, failures=[DIRTY_FAILURE], strategies=kb.strategies("DirtyObjFailure"),
        observation=kitchen_observation(), remaining_plan=GOOD_PLAN[8:],
        admissible=kitchen_pool(), executable_now=kb.admissible_actions("s"),
        humans=[{"id": "human_1", "classes": ["Vegan"]}])
    system, user = msgs[0]["content"], _user(msgs)
    assert "ONE gripper" in system and "at most one object" in system
    assert INSTRUCTION in user                           # strategy from the ontology
    assert "Original plan:\n1. navigate_to_obj(coffeemachine_1)" in user
    assert GOAL in user                          # goal
    assert "mug_1 is filled with coffee and clean" in user  # success condition
    assert "- mug_1 (Mug): dirty, empty; on top of countertop_1" in user  # state in words
    assert "The robot's gripper is empty." in user
    assert "DirtyObjFailure (EnvironmentalFailure)" in user
    menu = user.split("Admissible actions:")[1]
    assert "- pick_up(X) with X one of: mug_1, mug_2, egg_1, knife_1, tomato_1, pan_1" in menu
    assert "- put_in(X, Y) with X one of: mug_1," in menu and "Y one of: coffeemachine_1," in menu
    assert "Executable in the current state: navigate_to_obj(coffeemachine_1)," in menu
    assert "One action per line" in user and "No numbering" in user
    assert "human_1 (Vegan)" in user


def test_prompts_are_deterministic() -> None:
    kw = {"task": TASK, "failures": [DIRTY_FAILURE], "strategies": [],
          "observation": kitchen_observation(), "remaining_plan": GOOD_PLAN,
          "admissible": ["pick_up(mug_1)"]}
    assert replanner_messages(**kw) == replanner_messages(**kw)  # type: ignore[arg-type]


def test_baseline_replanner_has_no_ontology_knowledge() -> None:
    user = _user(baseline_replanner_messages(
        task=TASK, observation=kitchen_observation(), remaining_plan=GOOD_PLAN,
        failure_explanation="The mug is dirty."))
    assert INSTRUCTION not in user and "strateg" not in user.lower()
    assert "Success condition" not in user and "Admissible actions" not in user
    assert "mug_1 on top of countertop_1" in user         # REFLECT scene graph
    assert "Available objects: coffeemachine_1, countertop_1" in user
    assert "one object at a time" in user
    assert GOAL in user and "navigate_to_obj(coffeemachine_1)" in user


def test_verifier_prompt_has_both_scene_graphs_and_the_sound() -> None:
    before = kitchen_observation()
    after = kitchen_observation()
    after["triples"] = [t for t in after["triples"] if t[0] != "nothing"] + [
        ["mug_1", "inside", "robot_gripper"]]
    user = _user(verifier_messages(task=TASK, action="pick_up(mug_1)", observation_before=before,
                                   observation_after=after, sound="PickUpObjectSound"))
    first, second = user.split("Scene graph after the action:")
    assert "nothing inside robot_gripper" in first and "mug_1 inside robot_gripper" in second
    assert "PickUpObjectSound" in user and "Yes or No" in user and "pick_up(mug_1)" in user


def test_parse_yes_no() -> None:
    assert parse_yes_no("Yes. The mug is in the gripper.") == (True, "The mug is in the gripper.")
    assert parse_yes_no("**No** - the mug fell on the floor") == (False, "the mug fell on the floor")
    assert parse_yes_no("no") == (False, "")
    assert parse_yes_no("I am not sure what happened")[0] is None
    assert parse_yes_no("")[0] is None
    assert parse_yes_no("Nope")[0] is None  # only the words yes/no count


def test_feedback_names_the_failed_step_and_reason() -> None:
    plan = [{"name": "pick_up", "args": ["mug_1"]}, {"name": "pick_up", "args": ["egg_1"]}]
    text = validation_feedback(
        {"valid": False, "failed_step": 2,
         "reason": "pick_up(egg_1): the gripper already holds mug_1"}, plan,
        rejected=[("Hold the egg in the other hand", "no match")])
    assert "step 2, pick_up(egg_1), fails: pick_up(egg_1): the gripper already holds mug_1" in text
    assert "1. pick_up(mug_1)\n2. pick_up(egg_1)" in text
    assert "'Hold the egg in the other hand'" in text
    goal = validation_feedback({"valid": False, "failed_step": None, "reason": "mug_1 is not clean"},
                               plan)
    assert "does not work: mug_1 is not clean" in goal


def test_descriptions_handle_missing_parts() -> None:
    assert "no explicit success condition" in describe_success(None)
    assert describe_observation(None) == "The robot's gripper is empty."
    held = describe_observation({"objects": [{"id": "mug_1", "class": "Mug", "states": []}],
                                 "triples": [["mug_1", "inside", "robot_gripper"]]})
    assert held.endswith("The robot is holding mug_1.")
