"""Stage 1 of the step pipeline (``recover.sessions.pipeline.advance``): the plan position."""

from __future__ import annotations

from typing import Any

from recover.actions import Action
from recover.sessions.pipeline import advance, initial_state


def _state(plan: list[str], **extra: Any) -> dict[str, Any]:
    state = initial_state([{"name": p, "args": ["x_1"]} for p in plan], 5.0)
    state.update(extra)
    return state


def test_the_head_of_the_plan_is_popped() -> None:
    pos = advance(_state(["navigate_to_obj", "pick_up"]), Action("navigate_to_obj", ("x_1",)))
    assert (pos.deviated, pos.steps) == (False, 1)
    assert pos.remaining == [{"name": "pick_up", "args": ["x_1"]}]


def test_another_action_is_a_deviation_and_keeps_the_plan() -> None:
    pos = advance(_state(["navigate_to_obj", "pick_up"]), Action("pick_up", ("x_1",)))
    assert pos.deviated and len(pos.remaining) == 2 and pos.steps == 1


def test_an_observation_moves_nothing() -> None:
    pos = advance(_state(["pick_up"]), None)
    assert (pos.action, pos.deviated, pos.steps, len(pos.remaining)) == (None, False, 0, 1)


def test_a_plan_name_of_a_bound_product_is_mapped() -> None:
    state = _state([], remaining=[{"name": "pick_up", "args": ["BreadSliced_3"]}],
                   bindings={"breadsliced_1": "BreadSliced_3"})
    pos = advance(state, Action("pick_up", ("breadsliced_1",)))
    assert pos.action == {"name": "pick_up", "args": ["BreadSliced_3"]}
    assert not pos.deviated and pos.remaining == []


def test_a_step_inside_a_recovery_counts_it_down() -> None:
    state = _state(["pick_up", "put_in"], recovery={"depth": 1, "left": 2})
    pos = advance(state, Action("pick_up", ("x_1",)))
    assert pos.in_recovery and pos.nesting == {"depth": 1, "left": 1}
    assert state["recovery"] == {"depth": 1, "left": 2}, "the stored state is not mutated"
