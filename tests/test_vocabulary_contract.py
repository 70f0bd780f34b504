"""The one vocabulary, and where Python must mirror it.

The knowledge base (``vocabulary`` request, names derived from the compiled OntoThor), the
file loader (:func:`recover.vocabulary.ontology_vocabulary`, for helpers without a KB) and
the action parser must know exactly the same actions, states, relations and reserved ids.

The embedded kitchen (``clients/recover_client/kitchen``) has its own physics and must not
import the detector, so it keeps its own names. This test lists what the kitchen knows and
what the knowledge base knows and fails on any difference that is not in
:data:`ACCEPTED_DIFFERENCES` with its reason: add a state to OntoThor and the kitchen must
learn it (or the table must say why not).
"""

from __future__ import annotations

import itertools
import typing
from collections.abc import Iterator
from typing import Any

import pytest

from recover.actions import ACTIONS, parse_action
from recover.kb import KnowledgeBase
from recover.vocabulary import GRIPPER, NOTHING, RESERVED_IDS, Vocabulary, ontology_vocabulary
from recover_client.kitchen import ACTION_ARITY, LIQUIDS
from recover_client.kitchen import success as kitchen_success
from recover_client.kitchen import world as kitchen_world

#: (kind, name, who knows it) -> why the other side does not. "kb" = only the knowledge
#: base knows it, "kitchen" = only the kitchen does.
ACCEPTED_DIFFERENCES: dict[tuple[str, str, str], str] = {
    ("state", "watered", "kitchen"):
        "the kitchen's own state of a house plant, read by its success judge (metadata.py "
        "isWatered); OntoThor has no watering and recover.scene_graph never reports it",
    ("relation", "above", "kb"):
        "derived by recover.scene_graph from the kitchen's metadata geometry; the kitchen's "
        "physics never needs it",
    ("relation", "under", "kb"):
        "derived by recover.scene_graph from the kitchen's metadata geometry; the kitchen's "
        "physics never needs it",
    ("relation", "left_of", "kb"):
        "derived by recover.scene_graph from the kitchen's metadata and camera; the kitchen's "
        "physics never needs it",
    ("relation", "right_of", "kb"):
        "derived by recover.scene_graph from the kitchen's metadata and camera; the kitchen's "
        "physics never needs it",
}


@pytest.fixture(scope="module")
def kb_vocabulary() -> Iterator[dict[str, Any]]:
    kb = KnowledgeBase.start()
    try:
        yield kb.vocabulary()
    finally:
        kb.close()


# ------------------------------------------------------------------ what the kitchen knows
def kitchen_actions() -> dict[str, int]:
    return dict(ACTION_ARITY)


def kitchen_states() -> set[str]:
    """Every state word the kitchen's judge reads from its metadata, over all flags."""
    flags = ("openable", "isOpen", "toggleable", "isToggled", "dirtyable", "isDirty",
             "canFillWithLiquid", "isFilledWithLiquid", "breakable", "isBroken", "sliceable",
             "isSliced", "cookable", "isCooked", "isWatered")
    out: set[str] = set()
    for values in itertools.product((False, True), repeat=len(flags)):
        base = dict(zip(flags, values, strict=True))
        for liquid, temp in itertools.product((None, *LIQUIDS), (None, "Hot", "Cold")):
            out |= kitchen_success.object_states({**base, "fillLiquid": liquid,
                                                  "ObjectTemperature": temp})
    return out


def kitchen_relations(candidates: set[str]) -> set[str]:
    """The placements the kitchen's physics makes, and the relations its world computes."""
    placed = set(typing.get_args(kitchen_world.Relation))
    computed = {r for r in candidates if callable(getattr(kitchen_world.World, r, None))}
    return placed | computed


def _differences(kind: str, kb: set[str], kitchen: set[str]) -> set[tuple[str, str, str]]:
    return ({(kind, n, "kb") for n in kb - kitchen}
            | {(kind, n, "kitchen") for n in kitchen - kb})


# ------------------------------------------------------------------ the tests
def test_kb_file_loader_and_parser_know_the_same_names(kb_vocabulary: dict[str, Any]) -> None:
    kb = Vocabulary.from_kb(kb_vocabulary)
    onto = ontology_vocabulary()
    assert {(a.name, a.roles) for a in kb.actions} == {(a.name, a.roles) for a in onto.actions}
    assert kb.relations == onto.relations and kb.states == onto.states
    assert list(ACTIONS.items()) == list(kb.action_roles.items())  # same order too
    assert kb.reserved_ids == RESERVED_IDS
    assert len(kb.actions) == 11 and len(kb.states) == 15 and len(kb.relations) == 8
    assert kb.action_roles["put_in"] == ("object", "receptacle")
    assert kb.action_roles["pour"] == ("object", "target")
    # the KB's answer has exactly the keys Vocabulary.from_kb reads
    assert {"actions", "relations", "states", "reserved_ids", "object_classes",
            "human_classes", "sounds", "not_pickupable"} <= set(kb_vocabulary)
    assert "CounterTop" in kb.not_pickupable and "Mug" not in kb.not_pickupable
    # state groups: the same from both readers; the exclusive ones are what DESIGN.md says
    assert kb.state_groups == onto.state_groups
    assert set(kb.exclusive_states) == set(onto.exclusive_states) == {
        frozenset({"open", "closed"}), frozenset({"toggled_on", "toggled_off"}),
        frozenset({"dirty", "clean"}), frozenset({"hot", "cold"}),
        frozenset({"empty", "filled_with_water", "filled_with_coffee", "filled_with_wine"})}


def test_not_pickupable_is_what_class_info_says() -> None:
    """The KB's not_pickupable list is the per-class rule the service used to apply itself
    (a class with properties, none of them Pickupable), with one request instead of one per
    class."""
    kb = KnowledgeBase.start()
    try:
        vocab = kb.vocabulary()
        expected = set()
        for name in vocab["object_classes"]:
            props = kb.class_info(name).get("properties") or []
            if props and "Pickupable" not in props:
                expected.add(name)
    finally:
        kb.close()
    assert set(vocab["not_pickupable"]) == expected and len(expected) > 20


def test_the_kitchen_agrees_with_the_kb_but_for_the_named_differences(
        kb_vocabulary: dict[str, Any]) -> None:
    kb = Vocabulary.from_kb(kb_vocabulary)
    kb_actions = {a.name: a.arity for a in kb.actions}
    found: set[tuple[str, str, str]] = set()
    found |= _differences("action", set(kb_actions), set(kitchen_actions()))
    found |= {("action-arity", n, f"kb {kb_actions[n]}, kitchen {k}")
              for n, k in kitchen_actions().items() if n in kb_actions and kb_actions[n] != k}
    found |= _differences("state", set(kb.states), kitchen_states())
    found |= _differences("relation", set(kb.relations),
                          kitchen_relations(set(kb.relations)))
    unnamed = found - set(ACCEPTED_DIFFERENCES)
    assert not unnamed, f"kitchen and KB disagree, and no reason is named: {sorted(unnamed)}"
    stale = set(ACCEPTED_DIFFERENCES) - found
    assert not stale, f"accepted differences that are gone (remove them): {sorted(stale)}"
    # the kitchen's gripper words are the KB's reserved ids
    assert {kitchen_success.GRIPPER, kitchen_success.NOTHING} == {GRIPPER, NOTHING}
    assert {GRIPPER, NOTHING} <= kb.reserved_ids


def test_the_contract_check_can_fail() -> None:
    """The comparison really sees a difference (a state only one side knows)."""
    assert _differences("state", {"open", "melted"}, {"open"}) == {("state", "melted", "kb")}
    assert "open" in kitchen_states() and "watered" in kitchen_states()
    assert {"inside", "on_top_of", "near", "blocking"} <= kitchen_relations(
        {"near", "blocking", "above"})


def test_a_vocabulary_passed_to_the_parser_is_the_one_it_uses() -> None:
    """An action a lab's vocabulary adds parses with that vocabulary and not without it."""
    base = ontology_vocabulary()
    from recover.vocabulary import ActionSpec

    lab = Vocabulary(actions=(*base.actions, ActionSpec("wipe_obj", ("object",))),
                     relations=base.relations, states=base.states)
    assert parse_action("wipe_obj(table_1)", vocabulary=lab).args == ("table_1",)
    with pytest.raises(ValueError, match="unknown action"):
        parse_action("wipe_obj(table_1)")


def test_the_tables_of_words_cover_exactly_the_vocabulary() -> None:
    """English per action (grounding, prompts, the /v1/ontology/actions sentences) is words,
    not vocabulary, but a table that misses an action or names a gone one is drift."""
    from recover.api.vocabulary import ACTION_WORDS
    from recover.llm import grounding, prompts

    names = set(ontology_vocabulary().action_names)
    assert set(grounding._TEMPLATES) == names
    assert set(grounding._ACTION_CAPABILITIES) == names
    assert set(prompts._PRIMITIVES) == names and set(prompts._PROMPT_ORDER) == names
    assert set(ACTION_WORDS) == names
    assert {a for acts in grounding._VERBS.values() for a in acts} <= names


def test_read_compiled_reads_the_facts_it_needs(tmp_path: Any) -> None:
    """The file loader on a small compiled ontology: names, arity 0 left out, roles
    defaulting to "object" when the ontology gives none, groups from the individuals' class."""
    from recover.vocabulary import read_compiled

    f = tmp_path / "onto.pl"
    f.write_text("\n".join([
        ":- module(ontothor, [ot/3]).",
        "ot('Beside', relationName, \"beside\").",
        "ot('Look', actionName, \"look\").",
        "ot('Look', arity, 0).",
        "ot('Wet', stateName, \"wet\").",
        "ot('Wet', type, 'WetnessState').",
        "ot('Wet', type, 'owl:NamedIndividual').",
        "ot('Dry', stateName, \"dry\").",
        "ot('Dry', type, 'WetnessState').",
        "ot('WipeObj', actionName, \"wipe_obj\").",
        "ot('WipeObj', arity, 1).",
        "ot('Stack', actionName, \"stack\").",
        "ot('Stack', arity, 2).",
        "ot('Stack', argumentRoles, \"object base\").",
    ]) + "\n", encoding="utf-8")
    v = read_compiled(f)
    assert v.relations == {"beside"} and v.states == {"wet", "dry"}
    assert v.action_roles == {"stack": ("object", "base"), "wipe_obj": ("object",)}
    assert dict(v.state_groups) == {"WetnessState": frozenset({"wet", "dry"})}
    assert v.exclusive_states == (frozenset({"wet", "dry"}),)


def test_the_scene_graph_reports_only_vocabulary_states() -> None:
    """recover.scene_graph turns AI2-THOR flags into state words: every word it can write is
    one the vocabulary accepts, and it can write every one of them."""
    from recover.scene_graph import object_states

    flags = ("openable", "isOpen", "toggleable", "isToggled", "dirtyable", "isDirty",
             "canFillWithLiquid", "isFilledWithLiquid", "isBroken", "isSliced", "isCooked")
    seen: set[str] = set()
    for values in itertools.product((False, True), repeat=len(flags)):
        base = dict(zip(flags, values, strict=True))
        for liquid, temp in itertools.product((None, "Water", "Coffee", "Wine"),
                                              (None, "Hot", "Cold", "RoomTemp")):
            seen |= set(object_states({**base, "fillLiquid": liquid, "ObjectTemperature": temp}))
    assert seen == set(ontology_vocabulary().states)
