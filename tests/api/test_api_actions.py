"""recover.actions: both JSON forms, the vocabulary of 11 actions, clear errors."""

from __future__ import annotations

import pytest

from recover.actions import (
    ACTIONS,
    Action,
    ActionError,
    action_view,
    format_action,
    parse_action,
    parse_plan,
)


def test_the_eleven_actions_of_the_design() -> None:
    assert set(ACTIONS) == {"navigate_to_obj", "pick_up", "put_in", "put_on", "open_obj",
                            "close_obj", "toggle_on", "toggle_off", "slice_obj", "crack_obj",
                            "pour"}


def test_string_and_dict_forms_parse_to_the_same_action() -> None:
    a = parse_action("put_in(mug_1, coffeemachine_1)")
    b = parse_action({"name": "put_in", "args": ["mug_1", "coffeemachine_1"]})
    assert a == b == Action("put_in", ("mug_1", "coffeemachine_1"))
    assert str(a) == "put_in(mug_1, coffeemachine_1)"


def test_thor_ids_survive_the_string_form() -> None:
    a = parse_action("pick_up(Mug|+01.20|+00.90|-00.30)")
    assert a.args == ("Mug|+01.20|+00.90|-00.30",)
    assert parse_action(format_action(a)) == a


def test_a_returned_action_can_be_posted_back() -> None:
    view = action_view(parse_action("pick_up(mug_1)"))
    assert view == {"name": "pick_up", "args": ["mug_1"], "text": "pick_up(mug_1)"}
    assert parse_action(view) == parse_action("pick_up(mug_1)")


@pytest.mark.parametrize("text,needle", [
    ("fly(mug_1)", "unknown action"),
    ("pick_up(mug_1, cup_1)", "takes 1 argument"),
    ("put_in(mug_1)", "takes 2 argument"),
    ("pick_up", "takes 1 argument"),
    ("pick_up(a(b))", "dict form {"),
    ("pick_up()", "takes 1 argument"),
    ("pick_up(mug_1, )", "empty"),
    ("not an action", "cannot parse"),
    ("), halt, (", "cannot parse"),
])
def test_bad_strings_are_rejected_with_a_reason(text: str, needle: str) -> None:
    with pytest.raises(ActionError) as err:
        parse_action(text)
    assert needle in err.value.message


def test_unknown_action_lists_the_accepted_ones() -> None:
    with pytest.raises(ActionError) as err:
        parse_action({"name": "shell", "args": ["rm -rf /"]})
    assert err.value.details["accepted"] == list(ACTIONS)


def test_ids_with_commas_and_parens_need_the_dict_form() -> None:
    a = parse_action({"name": "pick_up", "args": ["odd,(id)"]})
    assert a.args == ("odd,(id)",)
    assert format_action(a) == 'pick_up("odd,(id)")'  # display form, quoted


@pytest.mark.parametrize("bad", [
    {"name": "pick_up", "args": [1]},
    {"name": "pick_up", "args": "mug_1"},
    {"name": "pick_up", "args": [""]},
    {"name": "pick_up", "args": ["a\x00b"]},
    {"name": "pick_up", "args": ["x" * 300]},
    {"name": "pick_up", "args": ["m"], "extra": 1},
    42,
    None,
])
def test_bad_dicts_are_rejected(bad: object) -> None:
    with pytest.raises(ActionError):
        parse_action(bad)


def test_parse_plan_names_the_bad_index() -> None:
    with pytest.raises(ActionError) as err:
        parse_plan(["pick_up(a)", "fly(b)"])
    assert err.value.details["index"] == 1
    assert err.value.message.startswith("plan step 1")
