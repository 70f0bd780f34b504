"""A robot that reports only what is in view, from its very first frame (DESIGN.md §5).

REFLECT builds its scene graph from what the camera sees; so does any robot without the
simulator's ground truth. Its first observation shows the counter in front of it, not the
fridge behind it nor the egg inside it. A correct plan then names objects no observation has
shown yet: none of that is a failure (prolog/action_model.pl, with_unseen_named/4). An object
the robot walks to and still does not see is one, at that step (prolog/failure_rules.pl).

The episodes are REFLECT-style task entries imported with
:func:`recover_client.reflect_import.convert` and run in the embedded kitchen through the
service, each observation cut down to the objects the kitchen marks ``visible`` (and what the
robot holds).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import pytest

from recover.api.app import create_app
from recover.settings import Settings
from recover_client import Controller, RecoverClient
from recover_client.kitchen import EmbeddedKitchen
from recover_client.reflect_import import convert

ENTRIES: dict[str, dict[str, Any]] = {
    "store apple": {"name": "store an apple in the fridge", "actions": [
        "(navigate_to_obj, Apple)", "(pick_up, Apple)", "(navigate_to_obj, Fridge)", "(open_obj, Fridge)",
        "(put_in, Apple, Fridge)", "(close_obj, Fridge)"],
        "success_condition": "the apple is inside the fridge and the fridge is closed."},
    "slice tomato from the fridge": {"name": "slice the tomato", "actions": [
        "(navigate_to_obj, Fridge)", "(open_obj, Fridge)", "(pick_up, Tomato)", "(close_obj, Fridge)",
        "(navigate_to_obj, CounterTop)", "(put_on, Tomato, CounterTop)", "(navigate_to_obj, Knife)",
        "(pick_up, Knife)", "(navigate_to_obj, Tomato)", "(slice_obj, Tomato)"],
        "success_condition": "the tomato is sliced."},
    "boil an egg": {"name": "boil an egg in a pot", "actions": [
        "(navigate_to_obj, Pot)", "(pick_up, Pot)", "(navigate_to_obj, Sink)", "(put_in, Pot, Sink)",
        "(toggle_on, Faucet)", "(toggle_off, Faucet)", "(pick_up, Pot)", "(navigate_to_obj, StoveBurner-2)",
        "(put_on, Pot, StoveBurner-2)", "(navigate_to_obj, Egg)", "(pick_up, Egg)", "(navigate_to_obj, Pot)",
        "(put_in, Egg, Pot)", "(toggle_on, StoveBurner-2)"],
        "success_condition": "an egg is inside a pot, the pot is filled with water and on top of a stove burner "
                             "that is turned on."},
}


def in_view(metadata: Mapping[str, Any]) -> dict[str, Any]:
    """What an egocentric robot posts: the objects in view and what it holds, nothing else."""
    md = dict(metadata)
    md["objects"] = [o for o in metadata["objects"] if o.get("visible") or o.get("isPickedUp")]
    return {"thor": md}


@pytest.fixture(scope="module")
def client() -> Iterator[RecoverClient]:
    with RecoverClient(app=create_app(Settings(db=":memory:"))) as c:
        yield c


@pytest.mark.parametrize("ids", ["readable", "thor"])
@pytest.mark.parametrize("family", sorted(ENTRIES))
def test_a_correct_plan_seen_from_a_partial_first_view_raises_nothing(client: RecoverClient, family: str,
                                                                      ids: str) -> None:
    ep = convert(ENTRIES[family], ids=ids)
    env = EmbeddedKitchen()
    first = in_view(env.reset(ep.task))
    hidden = {a for step in ep.task["plan"] for a in step[step.index("(") + 1:-1].split(", ")} \
        - {o["objectId"] for o in first["thor"]["objects"]} - set(ep.task["products"])
    assert hidden, f"{family}: the first view shows everything the plan names; the test tests nothing"
    problems: list[str] = []

    def on_step(step: Any, i: int) -> None:
        problems.extend(f"step {i}: {f['class']}: {f['explanation']}" for f in step.response.get("failures") or [])

    result = Controller(client, EmbeddedKitchen(), on_step=on_step, to_observation=in_view).run(ep.task, delete=True)
    problems[:0] = [f"plan check: {f['class']}: {f['explanation']}" for f in result.plan_check.get("failures") or []]
    assert not problems, "\n".join(problems)
    assert result.stopped == "done"


def test_an_object_the_robot_walks_to_and_does_not_see_is_a_perception_failure(client: RecoverClient) -> None:
    """The plan names a mug the kitchen does not have: nothing is known of it until the robot
    has walked to it; then it is a PerceptionFailure, at that step."""
    ep = convert(ENTRIES["store apple"], ids="thor")
    task = dict(ep.task)
    ghost = "Mug|+09.00|+00.90|+09.00"
    task["plan"] = [f"navigate_to_obj({ghost})"] + list(task["plan"])
    env = EmbeddedKitchen()
    first = in_view(env.reset(task))
    s = client.create_session(
        {"name": task["name"], "plan": task["plan"], "success": task["success"]}, observation=first)
    assert s["plan_check"]["failures"] == []
    out = env.step(task["plan"][0])
    v = client.step(s["id"], task["plan"][0], observation=in_view(out.metadata))
    assert [f["class"] for f in v["failures"]] == ["PerceptionFailure"], v["failures"]
    assert ghost in v["failures"][0]["explanation"]
