"""Runtime faults of injected episodes: drops, actions without effect, mistaken objects."""

from __future__ import annotations

import pytest

from kitchen_helpers import obj, run
from recover_client.kitchen import EmbeddedKitchen

X = -2.6
CUP = ("cup_1", "Cup", "countertop_2", {"x": X, "z": 0.8, "states": ["clean", "filled_with_water"]})
MUG = ("mug_1", "Mug", "countertop_2", {"x": X, "z": 0.8, "states": ["clean", "empty"]})
KNIFE = ("knife_1", "Knife", "countertop_2", {"x": X, "z": 0.8})
TOMATO = ("tomato_1", "Tomato", "countertop_2", {"x": X, "z": 0.8, "states": ["clean"]})
POT = ("pot_1", "Pot", "countertop_2", {"x": X, "z": 0.8, "states": ["clean", "filled_with_water"]})


def _carry(k: EmbeddedKitchen, oid: str):
    run(k, f"navigate_to_obj({oid})", f"pick_up({oid})")
    return k.step("navigate_to_obj(diningtable_1)")


@pytest.mark.parametrize("item, sound, broken, dirty", [
    (CUP, "GlassBreakSound", True, False),      # glass breaks (and spills)
    (MUG, "CeramicBreakSound", True, False),    # ceramic breaks
    (POT, "ObjectDropSound", False, True),      # a pot survives but gets dirty
    (TOMATO, "ObjectDropSound", False, True),   # food on the floor is dirty
    (KNIFE, "ObjectDropSound", False, False),   # a knife just lies there
])
def test_a_drop_while_navigating(kitchen, item, sound, broken, dirty):
    oid = item[0]
    k = kitchen(item, faults=[{"step": 3, "kind": "drop", "action": "navigate_to_obj(diningtable_1)"}])
    r = _carry(k, oid)
    assert r.success, "the navigation itself succeeds"
    assert r.sound == sound
    m = obj(k, oid)
    assert k.metadata()["inventoryObjects"] == [] and not m["isPickedUp"]
    assert m["parentReceptacles"] == ["floor_1"]
    assert m["isBroken"] is broken
    assert m["isDirty"] is dirty
    assert not m["isFilledWithLiquid"]
    assert k.applied_faults and k.applied_faults[0]["object"] == oid
    assert "injected" not in str(k.metadata()).lower(), "the world never says a fault happened"


def test_a_drop_fault_does_nothing_when_the_gripper_is_empty_or_the_action_differs(kitchen):
    k = kitchen(MUG, faults=[{"step": 1, "kind": "drop"}])
    assert k.step("navigate_to_obj(mug_1)").sound is None and not k.applied_faults
    k = kitchen(MUG, faults=[{"step": 3, "kind": "drop", "action": "navigate_to_obj(fridge_1)"}])
    _carry(k, "mug_1")
    assert k.metadata()["inventoryObjects"], "the guard names another navigation"


def test_a_dropped_plate_spills_its_contents(kitchen):
    plate = ("plate_1", "Plate", "countertop_2", {"x": X, "z": 0.8, "states": ["clean"]})
    slice_ = ("slice_1", "BreadSliced", "plate_1", {"states": ["clean"]})
    k = kitchen(plate, slice_, faults=[{"step": 3, "kind": "drop"}])
    _carry(k, "plate_1")
    assert obj(k, "plate_1")["isBroken"]
    assert obj(k, "slice_1")["parentReceptacles"] == ["floor_1"] and obj(k, "slice_1")["isDirty"]


def test_no_effect_reports_success_and_changes_nothing(kitchen):
    k = kitchen(MUG, faults=[{"step": 2, "kind": "no_effect", "action": "pick_up(mug_1)"}])
    run(k, "navigate_to_obj(mug_1)")
    before = k.metadata()["objects"]
    r = k.step("pick_up(mug_1)")
    assert r.success and r.error_message == "" and r.sound is None
    assert r.metadata["lastActionSuccess"] is True
    assert r.metadata["objects"] == before
    assert r.metadata["inventoryObjects"] == []


def test_wrong_object_fault_handles_another_object(kitchen):
    pot = ("pot_1", "Pot", "countertop_2", {"x": X, "z": 0.8, "states": ["clean", "empty"]})
    pan = ("pan_1", "Pan", "countertop_2", {"x": X, "z": 1.1, "states": ["clean"]})
    k = kitchen(pot, pan, faults=[{"step": 2, "kind": "wrong_object", "object": "pan_1", "replaces": "pot_1"}])
    run(k, "navigate_to_obj(pot_1)", "pick_up(pot_1)")
    assert k.metadata()["inventoryObjects"][0]["objectId"] == "pan_1"


def test_bad_faults_are_rejected():
    with pytest.raises(ValueError):
        EmbeddedKitchen(faults=[{"step": 1, "kind": "explode"}])
    with pytest.raises(ValueError):
        EmbeddedKitchen(faults=[{"step": 0, "kind": "drop"}])
    with pytest.raises(ValueError):
        EmbeddedKitchen(faults=[{"step": 1, "kind": "wrong_object"}])


def test_faults_stay_armed_across_reset_until_replaced(kitchen):
    k = kitchen(MUG, faults=[{"step": 3, "kind": "drop"}])
    _carry(k, "mug_1")
    assert obj(k, "mug_1")["isBroken"]
    k.reset({"scene": k_scene(MUG)})
    _carry(k, "mug_1")
    assert obj(k, "mug_1")["isBroken"]
    k.apply_faults([])
    k.reset({"scene": k_scene(MUG)})
    _carry(k, "mug_1")
    assert k.metadata()["inventoryObjects"]


def k_scene(*items):
    from kitchen_helpers import scene_with

    return scene_with(*items)
