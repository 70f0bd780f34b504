"""Failure injection: the 90 pairs of the paper's Table 4, each changing the world as described."""

from __future__ import annotations

import copy
import json

import pytest

from recover_client.injection import FAILURE_ORDER, POSSIBLE_PAIRS, inject, possible_failures
from recover_client.kitchen import EmbeddedKitchen, parse_action
from recover_client.tasks import TASK_IDS, load_task

PAIRS = sorted(POSSIBLE_PAIRS, key=lambda p: (int(p[0][1:]), FAILURE_ORDER.index(p[1])))
GREY = [(t, f) for t in TASK_IDS for f in FAILURE_ORDER if (t, f) not in POSSIBLE_PAIRS]


def entry(task, oid):
    return next(o for o in task["scene"]["objects"] if o["id"] == oid)


def meta(k, oid):
    return next(o for o in k.metadata()["objects"] if o["objectId"] == oid)


def run(episode):
    """Execute the injected episode in the kitchen; the per-step results and the verdict."""
    k = EmbeddedKitchen(faults=episode.faults)
    k.reset(episode.task)
    results = [k.step(a) for a in episode.task["plan"]]
    return k, results, k.check_success(episode.task["success"])


def test_the_grid_has_the_papers_90_pairs():
    assert len(POSSIBLE_PAIRS) == 90
    assert len(FAILURE_ORDER) == 12 and FAILURE_ORDER[0] == "EnclosedObjectFailure"
    assert FAILURE_ORDER[11] == "MissingNavigationFailure"
    assert possible_failures("T9") == ["DroppingObjFailure", "MissingStepFailure", "ActionExecutionFailure",
                                       "WrongStepFailure", "MissingNavigationFailure"]
    assert sum(len(possible_failures(t)) for t in TASK_IDS) == 90


@pytest.mark.parametrize("tid, failure", GREY)
def test_a_grey_cell_raises(tid, failure):
    with pytest.raises(ValueError, match="not possible"):
        inject(tid, failure)


def test_unknown_failures_and_numbers():
    with pytest.raises(ValueError):
        inject("T1", "ExplodingKitchenFailure")
    with pytest.raises(ValueError):
        inject("T1", 13)
    assert inject("T2", 4).record["failure"] == "DroppingAndBreakingObjFailure"


@pytest.mark.parametrize("tid, failure", PAIRS)
def test_injection_changes_the_world_as_described(tid, failure):
    original = load_task(tid)
    pristine = copy.deepcopy(original)
    ep = inject(original, failure)
    assert original == pristine, "the input task is never modified"
    rec = ep.record
    assert rec["failure"] == failure and rec["task"] == tid
    assert isinstance(rec["expected_step"], int) and isinstance(rec["mechanism"], str) and rec["mechanism"]
    t = ep.task
    k, results, success = run(ep)

    if failure == "EnclosedObjectFailure":
        oid, box = rec["object"], rec["container"]
        assert t["plan"] == original["plan"] and f"open_obj({box})" not in t["plan"]
        k0 = EmbeddedKitchen()
        k0.reset(t)
        m = meta(k0, oid)
        assert m["parentReceptacles"][0] == box and not meta(k0, box)["isOpen"]
        i = t["plan"].index(f"pick_up({oid})")
        assert not results[i].success
        assert rec["expected_step"] == 0
    elif failure in ("DroppingObjFailure", "DroppingAndDirtyObjFailure", "DroppingAndBreakingObjFailure"):
        (fault,) = ep.faults
        step = fault["step"]
        assert fault["kind"] == "drop" and rec["expected_step"] == step
        assert parse_action(t["plan"][step - 1]).name == "navigate_to_obj"
        k2 = EmbeddedKitchen(faults=ep.faults)
        k2.reset(t)
        for a in t["plan"][:step]:
            k2.step(a)
        m = meta(k2, rec["object"])
        assert m["parentReceptacles"] == ["floor_1"] and k2.metadata()["inventoryObjects"] == []
        assert m["isBroken"] is (failure == "DroppingAndBreakingObjFailure")
        assert m["isDirty"] is (failure == "DroppingAndDirtyObjFailure")
    elif failure == "DirtyObjFailure":
        oid = rec["object"]
        assert "clean" in entry(original, oid)["states"] and "dirty" in entry(t, oid)["states"]
        assert "clean" in original["success"]["states"][oid]
        assert rec["expected_step"] == 0
    elif failure == "OccupiedPutFailure":
        r, occ, i = rec["receptacle"], rec["occupant"], rec["step"]
        assert entry(t, occ)["parent"] == r and not any(o["id"] == occ for o in original["scene"]["objects"])
        assert not results[i - 1].success and "occupied" in results[i - 1].error_message
        assert rec["expected_step"] == 0
    elif failure in ("MissingStepFailure", "MissingNavigationFailure"):
        i = rec["removed_step"]
        assert len(t["plan"]) == len(original["plan"]) - 1
        assert t["plan"] == original["plan"][: i - 1] + original["plan"][i:]
        is_nav = parse_action(original["plan"][i - 1]).name == "navigate_to_obj"
        assert is_nav is (failure == "MissingNavigationFailure")
        assert rec["expected_step"] == 0
    elif failure == "ActionExecutionFailure":
        (fault,) = ep.faults
        step = fault["step"]
        assert fault["kind"] == "no_effect" and rec["expected_step"] == step
        assert parse_action(t["plan"][step - 1]).name not in ("navigate_to_obj", "toggle_off", "close_obj")
        k2 = EmbeddedKitchen(faults=ep.faults)
        k2.reset(t)
        for a in t["plan"][: step - 1]:
            k2.step(a)
        before = json.dumps(k2.metadata()["objects"], sort_keys=True)
        r = k2.step(t["plan"][step - 1])
        assert r.success and r.metadata["lastActionSuccess"]
        assert json.dumps(r.metadata["objects"], sort_keys=True) == before, "nothing changed"
    elif failure == "DietaryConstraintsViolationFailure":
        assert t["plan"] == original["plan"] and t["scene"] == original["scene"]
        diet, food = rec["diet"], rec["ingredient"]
        assert any(diet in h["classes"] for h in t["humans"])
        assert entry(t, food)["type"] == {"Vegan": "Egg", "Celiac": "Bread"}[diet]
        assert rec["expected_step"] == 0
        assert food in rec["forbidden"]
        mentioned = set(t["success"]["states"]) | {x for tr in t["success"]["triples"] for x in (tr[0], tr[2])}
        assert not {m for m in mentioned if m == food or m.startswith(food + "_")}, "the goal drops the food"
    elif failure == "WrongStepFailure":
        diff = [i for i, (a, b) in enumerate(zip(original["plan"], t["plan"], strict=True)) if a != b]
        assert len(t["plan"]) == len(original["plan"]) and len(diff) == 1
        assert parse_action(t["plan"][diff[0]]).name != "navigate_to_obj"
        assert all(r.success for r in results), "the wrong step still executes ..."
        assert rec["expected_step"] == 0
    elif failure == "OccupiedByLiquidFailure":
        oid = rec["object"]
        assert "empty" in entry(original, oid)["states"]
        assert f"filled_with_{rec['liquid']}" in entry(t, oid)["states"]
        assert rec["expected_step"] == 0
    else:  # pragma: no cover
        pytest.fail(f"untested failure {failure}")

    if failure != "DietaryConstraintsViolationFailure":
        derailed = not success or not all(r.success for r in results)
        assert derailed, f"{tid}/{failure}: the injected episode still completes the task unharmed"
    else:
        assert success, "the plan still reaches the rest of the goal: it is the human who suffers"
    assert "inject" not in json.dumps(k.metadata()).lower()


def test_injection_is_deterministic_and_seeds_give_alternatives():
    a, b = inject("T8", "MissingStepFailure", seed=3), inject("T8", "MissingStepFailure", seed=3)
    assert a.task == b.task and a.record == b.record and a.faults == b.faults
    seen = {inject("T8", "MissingStepFailure", seed=s).record["removed_step"] for s in range(5)}
    assert len(seen) > 1


def test_seed_zero_is_the_canonical_injection():
    assert inject("T2", "DroppingAndBreakingObjFailure").record["expected_step"] == 3
    assert inject("T8", "EnclosedObjectFailure").record["object"] == "knife_1", "walked up to and grasped"
    assert inject("T4", "EnclosedObjectFailure").record["container"].startswith("cabinet")
    assert inject("T11", "DietaryConstraintsViolationFailure").record["diet"] == "Vegan"
    assert inject("T10", "DietaryConstraintsViolationFailure").task["humans"][0]["classes"] == ["Vegetarian", "Celiac"]


def test_tasks_outside_the_paper_can_be_injected_when_possible():
    t = load_task("T2")
    t["id"] = "my-coffee"
    ep = inject(t, "OccupiedPutFailure")  # grey for T2, but the mechanism exists
    assert ep.record["receptacle"] == "coffeemachine_1"
    with pytest.raises(ValueError, match="no realistic way"):
        inject(t, "DroppingObjFailure")  # nothing carried that would merely fall


def _thor_egg_task():
    """A task of our own on AI2-THOR ids: crack the held egg, put the cracked egg into the pan."""
    from recover_client.kitchen.layout import item, standard_scene

    egg = "Egg|-02.60|+00.93|+01.20"
    scene = standard_scene()
    pan = item(scene, "Pan|-00.45|+00.93|+02.75", "Pan", "countertop_3", x=-0.45, z=2.75, states=["clean"])
    e = item(scene, egg, "Egg", "countertop_2", x=-2.6, z=1.2, states=["clean"])
    scene["objects"] += [pan, e]
    cracked = f"{egg}|EggCracked_0"
    return {"id": "thor-egg", "name": "Egg into the pan", "objects": [egg, pan["id"]],
            "plan": [f"navigate_to_obj({egg})", f"pick_up({egg})", f"navigate_to_obj({pan['id']})",
                     f"crack_obj({egg})", f"put_in({cracked}, {pan['id']})"],
            "success": {"states": {pan["id"]: ["clean"]}, "triples": [[cracked, "on_top_of", pan["id"]]]},
            "scene": scene}, egg, cracked


def test_a_diet_forbids_the_products_of_an_ai2_thor_id_too():
    task, egg, cracked = _thor_egg_task()
    k = EmbeddedKitchen()
    k.reset(task)
    assert all(k.step(a).success for a in task["plan"]) and k.check_success(task["success"])
    ep = inject(task, "DietaryConstraintsViolationFailure")
    assert ep.record["forbidden"] == sorted([egg, cracked])
    assert ep.task["success"]["triples"] == [], "the goal no longer asks for the cracked egg"


def test_the_held_egg_dropped_on_the_way_to_the_pan_breaks():
    task, egg, _ = _thor_egg_task()
    ep = inject(task, "DroppingAndBreakingObjFailure")
    assert ep.record["object"] == egg and ep.record["expected_step"] == 3
    k, results, ok = run(ep)
    assert meta(k, egg)["isBroken"] and not ok
    assert not results[3].success, "the egg lies broken on the floor, not in the gripper"
