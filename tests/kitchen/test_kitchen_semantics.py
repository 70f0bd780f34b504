"""REFLECT's action semantics and common-sense physics in the embedded kitchen (issue #9, 4–5).

Scenes of our own on the standard layout (the kitchen fixture's task id is ``test``): cracking
leaves the cracked egg in the gripper, falls break eggs and spill liquids, pouring empties the
held container (and waters plants), put_in and put_on are one PutObject whose relation the
receptacle decides, the faucet fills only what stands in its basin, heat reaches only what is
inside the appliance, metal in a running microwave is a recorded hazard, and a foreign object in
a container is filled around and reported where it is.
"""

from __future__ import annotations

import pytest

from kitchen_helpers import obj, run, scene_with
from recover_client.kitchen import EmbeddedKitchen, classes, evaluate_success
from recover_client.kitchen.world import Hazard

X = -2.6  # items on the west counters stand on this line
EGG = ("egg_1", "Egg", "countertop_2", {"x": X, "z": 1.2, "states": ["clean"]})
PAN = ("pan_1", "Pan", "countertop_3", {"x": -0.45, "z": 2.75, "states": ["clean"]})
PAN_ON_BURNER = ("pan_1", "Pan", "stoveburner_1", {"states": ["clean"]})
MUG = ("mug_1", "Mug", "countertop_2", {"x": X, "z": 0.8, "states": ["clean", "empty"]})


def held(k: EmbeddedKitchen) -> str | None:
    inv = k.metadata()["inventoryObjects"]
    return inv[0]["objectId"] if inv else None


def ids(k: EmbeddedKitchen) -> set[str]:
    return {o["objectId"] for o in k.metadata()["objects"]}


# ---------------------------------------------------------------- 1. crack_obj
def test_cracking_leaves_the_cracked_egg_in_the_gripper_and_the_egg_is_gone(kitchen):
    k = kitchen(EGG, PAN)
    run(k, "navigate_to_obj(egg_1)", "pick_up(egg_1)")
    r = k.step("crack_obj(egg_1)")
    assert r.success and r.sound == "CrackEggSound"
    assert "egg_1" not in ids(k)
    assert held(k) == "egg_1_cracked"
    cracked = obj(k, "egg_1_cracked")
    assert cracked["objectType"] == "EggCracked" and cracked["isPickedUp"]
    assert cracked["parentReceptacles"] is None
    assert k.metadata()["lastAction"] == "BreakObject"


def test_the_plan_goes_on_by_putting_the_cracked_egg_into_the_pan(kitchen):
    k = kitchen(EGG, PAN)
    run(k, "navigate_to_obj(egg_1)", "pick_up(egg_1)", "crack_obj(egg_1)", "navigate_to_obj(pan_1)",
        "put_in(egg_1_cracked, pan_1)")
    cracked = obj(k, "egg_1_cracked")
    assert cracked["parentReceptacles"][0] == "pan_1"
    assert cracked["receptacleRelation"] == "on_top_of", "a pan is a surface: the egg lies on it"
    assert held(k) is None


def test_cracking_needs_no_receptacle_under_the_robot(kitchen):
    k = kitchen(EGG)
    run(k, "navigate_to_obj(egg_1)", "pick_up(egg_1)", "navigate_to_obj(faucet_1)")
    assert k.step("crack_obj(egg_1)").success
    assert held(k) == "egg_1_cracked"


def test_a_cracked_egg_put_into_a_hot_pan_cooks(kitchen):
    k = kitchen(("egg_1", "Egg", "countertop_3", {"x": -0.65, "z": 2.6, "states": ["clean"]}), PAN_ON_BURNER)
    run(k, "navigate_to_obj(pan_1)", "toggle_on(stoveburner_1)", "pick_up(egg_1)", "crack_obj(egg_1)")
    assert not obj(k, "egg_1_cracked")["isCooked"], "in the gripper it is not over the heat"
    run(k, "put_in(egg_1_cracked, pan_1)")
    assert obj(k, "egg_1_cracked")["isCooked"]
    assert obj(k, "egg_1_cracked")["ObjectTemperature"] == "Hot"


def test_cracking_refusals(kitchen):
    k = kitchen(EGG, MUG, ("egg_2", "Egg", "countertop_2", {"x": X, "z": 1.5, "states": ["broken"]}))
    run(k, "navigate_to_obj(egg_1)")
    r = k.step("crack_obj(egg_1)")
    assert not r.success and "gripper" in r.error_message and r.sound is None
    assert "egg_1" in ids(k), "a refused crack changes nothing"
    run(k, "navigate_to_obj(mug_1)", "pick_up(mug_1)")
    assert "cannot be cracked" in k.step("crack_obj(mug_1)").error_message
    run(k, "put_on(mug_1, countertop_2)", "navigate_to_obj(egg_2)", "pick_up(egg_2)")
    assert "broken" in k.step("crack_obj(egg_2)").error_message


THOR_EGG = "Egg|-02.60|+00.93|+01.20"
THOR_BREAD = "Bread|-02.60|+00.96|+01.45"


def test_products_of_thor_ids_are_named_as_ai2_thor_names_them():
    scene = scene_with(("knife_1", "Knife", "countertop_2", {"x": X, "z": 0.9}))
    scene["objects"] += [
        {"id": THOR_EGG, "type": "Egg", "position": {"x": X, "y": 0.93, "z": 1.2}, "parent": "countertop_2",
         "states": ["clean"]},
        {"id": THOR_BREAD, "type": "Bread", "position": {"x": X, "y": 0.96, "z": 1.45},
         "parent": "countertop_2", "states": ["clean"]},
    ]
    k = EmbeddedKitchen()
    k.reset({"id": "thor-ids", "scene": scene})
    run(k, f"navigate_to_obj({THOR_EGG})", f"pick_up({THOR_EGG})", f"crack_obj({THOR_EGG})")
    assert held(k) == f"{THOR_EGG}|EggCracked_0"
    run(k, f"put_on({THOR_EGG}|EggCracked_0, countertop_2)", "pick_up(knife_1)",
        f"navigate_to_obj({THOR_BREAD})", f"slice_obj({THOR_BREAD})")
    assert {f"{THOR_BREAD}|BreadSliced_0", f"{THOR_BREAD}|BreadSliced_1"} <= ids(k)
    assert obj(k, f"{THOR_BREAD}|BreadSliced_1")["objectType"] == "BreadSliced"


def test_the_judge_knows_the_class_of_a_thor_product_it_has_not_seen():
    """A condition may name a product the plan will make; another object of its class serves."""
    k = EmbeddedKitchen()
    k.reset({"id": "judge", "scene": scene_with(EGG, PAN)})
    run(k, "navigate_to_obj(egg_1)", "pick_up(egg_1)", "crack_obj(egg_1)", "navigate_to_obj(pan_1)",
        "put_in(egg_1_cracked, pan_1)")
    cond = {"states": {}, "triples": [[f"{THOR_EGG}|EggCracked_0", "on_top_of", "pan_1"]]}
    report = evaluate_success(k.metadata(), cond)
    assert report.success and report.assignment == {f"{THOR_EGG}|EggCracked_0": "egg_1_cracked"}
    cond = {"states": {}, "triples": [[f"{THOR_BREAD}|BreadSliced_0", "on_top_of", "pan_1"]]}
    assert not evaluate_success(k.metadata(), cond).success, "no BreadSliced is on the pan"


# ---------------------------------------------------------------- 2. falls
def _drop_on_the_way(kitchen, item, oid, target="sinkbasin_1"):
    k = kitchen(item, faults=[{"step": 3, "kind": "drop"}])
    run(k, f"navigate_to_obj({oid})", f"pick_up({oid})")
    r = k.step(f"navigate_to_obj({target})")
    assert r.success and held(k) is None
    return k, r


def test_a_dropped_egg_breaks(kitchen):
    k, r = _drop_on_the_way(kitchen, EGG, "egg_1")
    egg = obj(k, "egg_1")
    assert egg["isBroken"] and egg["parentReceptacles"] == ["floor_1"]
    assert r.sound == "ObjectDropSound"
    assert k.applied_faults[0]["object"] == "egg_1"


def test_a_dropped_container_loses_its_liquid_whatever_else_happens(kitchen):
    # a pot does not break: it gets dirty, and its water is gone
    k, r = _drop_on_the_way(kitchen, ("pot_1", "Pot", "countertop_2",
                                      {"x": X, "z": 1.0, "states": ["clean", "filled_with_water"]}), "pot_1")
    pot = obj(k, "pot_1")
    assert not pot["isFilledWithLiquid"] and pot["isDirty"] and not pot["isBroken"]
    # a mug breaks, and its coffee is gone too
    k, r = _drop_on_the_way(kitchen, ("mug_1", "Mug", "countertop_2",
                                      {"x": X, "z": 1.0, "states": ["clean", "filled_with_coffee"]}), "mug_1")
    mug = obj(k, "mug_1")
    assert mug["isBroken"] and not mug["isFilledWithLiquid"] and r.sound == "CeramicBreakSound"


def test_what_falls_inside_a_dropped_container_spills_too(kitchen):
    scene_items = (("pot_1", "Pot", "countertop_2", {"x": X, "z": 1.0, "states": ["clean", "filled_with_water"]}),
                   ("cup_1", "Cup", "pot_1", {"states": ["clean", "filled_with_wine"]}))
    k = kitchen(*scene_items, faults=[{"step": 3, "kind": "drop"}])
    run(k, "navigate_to_obj(pot_1)", "pick_up(pot_1)", "navigate_to_obj(sinkbasin_1)")
    assert not obj(k, "pot_1")["isFilledWithLiquid"] and not obj(k, "cup_1")["isFilledWithLiquid"]


# ---------------------------------------------------------------- 3. pour
def test_pour_empties_the_source_and_fills_an_empty_fillable_target(kitchen):
    k = kitchen(("winebottle_1", "WineBottle", "countertop_2", {"x": X, "z": 1.0, "states": ["filled_with_wine"]}),
                ("bowl_1", "Bowl", "countertop_2", {"x": X, "z": 1.3, "states": ["clean", "empty"]}),
                ("plate_1", "Plate", "countertop_2", {"x": X, "z": 0.7, "states": ["clean"]}))
    run(k, "navigate_to_obj(winebottle_1)", "pick_up(winebottle_1)", "pour(winebottle_1, bowl_1)")
    assert obj(k, "bowl_1")["fillLiquid"] == "wine" and not obj(k, "winebottle_1")["isFilledWithLiquid"]
    r = k.step("pour(winebottle_1, plate_1)")
    assert not r.success and "empty" in r.error_message, "only a filled source pours"


def test_pour_onto_something_not_fillable_loses_the_liquid(kitchen):
    k = kitchen(("cup_1", "Cup", "countertop_2", {"x": X, "z": 1.0, "states": ["clean", "filled_with_water"]}),
                ("plate_1", "Plate", "countertop_2", {"x": X, "z": 0.7, "states": ["clean"]}))
    run(k, "navigate_to_obj(cup_1)", "pick_up(cup_1)", "pour(cup_1, plate_1)")
    assert not obj(k, "cup_1")["isFilledWithLiquid"]
    assert not obj(k, "plate_1")["canFillWithLiquid"]


def test_pour_needs_the_source_in_the_gripper(kitchen):
    k = kitchen(("cup_1", "Cup", "countertop_2", {"x": X, "z": 1.0, "states": ["clean", "filled_with_water"]}),
                ("bowl_1", "Bowl", "countertop_2", {"x": X, "z": 1.3, "states": ["clean", "empty"]}))
    run(k, "navigate_to_obj(cup_1)")
    r = k.step("pour(cup_1, bowl_1)")
    assert not r.success and obj(k, "cup_1")["isFilledWithLiquid"] and not obj(k, "bowl_1")["isFilledWithLiquid"]


PLANT = ("houseplant_1", "HousePlant", "countertop_2", {"x": X, "z": 1.4})


def test_watering_a_plant(kitchen):
    k = kitchen(PLANT, ("cup_1", "Cup", "countertop_2", {"x": X, "z": 1.0, "states": ["clean", "filled_with_water"]}))
    assert obj(k, "houseplant_1")["isWatered"] is False
    assert "isWatered" not in obj(k, "cup_1"), "our own field is on plants only"
    cond = {"states": {"houseplant_1": ["watered"]}, "triples": []}
    assert not k.check_success(cond)
    run(k, "navigate_to_obj(cup_1)", "pick_up(cup_1)")
    r = k.step("pour(cup_1, houseplant_1)")
    assert r.success and r.sound == "PourLiquidSound"
    assert obj(k, "houseplant_1")["isWatered"] and not obj(k, "cup_1")["isFilledWithLiquid"]
    assert k.check_success(cond)


def test_coffee_does_not_water_a_plant(kitchen):
    k = kitchen(PLANT, ("mug_1", "Mug", "countertop_2", {"x": X, "z": 1.0, "states": ["clean", "filled_with_coffee"]}))
    run(k, "navigate_to_obj(mug_1)", "pick_up(mug_1)", "pour(mug_1, houseplant_1)")
    assert not obj(k, "houseplant_1")["isWatered"] and not obj(k, "mug_1")["isFilledWithLiquid"]


def test_a_scene_may_start_with_a_watered_plant(kitchen):
    k = kitchen(("houseplant_1", "HousePlant", "countertop_2", {"x": X, "z": 1.4, "states": ["watered"]}))
    assert obj(k, "houseplant_1")["isWatered"]


# ---------------------------------------------------------------- 4. put_in / put_on = PutObject
def test_the_receptacle_decides_the_relation_not_the_verb(kitchen):
    k = kitchen(("apple_1", "Apple", "countertop_1", {"x": X, "z": -0.5, "states": ["clean"]}),
                ("pan_1", "Pan", "countertop_3", {"x": -0.45, "z": 2.75, "states": ["clean"]}),
                overrides={"fridge_1": ["open"]})
    run(k, "navigate_to_obj(apple_1)", "pick_up(apple_1)", "navigate_to_obj(fridge_1)")
    r = k.step("put_on(apple_1, fridge_1)")
    assert r.success and r.sound == "PutObjectSound"
    assert obj(k, "apple_1")["parentReceptacles"][0] == "fridge_1"
    assert obj(k, "apple_1")["receptacleRelation"] == "inside"
    assert obj(k, "apple_1")["ObjectTemperature"] == "Cold"
    run(k, "navigate_to_obj(pan_1)", "pick_up(pan_1)", "navigate_to_obj(stoveburner_1)",
        "put_in(pan_1, stoveburner_1)")
    assert obj(k, "pan_1")["receptacleRelation"] == "on_top_of"
    assert obj(k, "pan_1")["parentReceptacles"][0] == "stoveburner_1"


def test_put_on_a_closed_receptacle_is_refused_like_put_in(kitchen):
    k = kitchen(MUG)
    run(k, "navigate_to_obj(mug_1)", "pick_up(mug_1)", "navigate_to_obj(cabinet_1)")
    for verb in ("put_on", "put_in"):
        r = k.step(f"{verb}(mug_1, cabinet_1)")
        assert not r.success and "closed" in r.error_message
    assert held(k) == "mug_1"


def test_placement_follows_the_compatibility_table(kitchen, monkeypatch):
    items = (("pot_1", "Pot", "countertop_2", {"x": X, "z": 1.2, "states": ["clean", "empty"]}), MUG)
    monkeypatch.setattr(classes, "can_place", lambda o, r: not (o == "Pot" and r == "Mug"), raising=False)
    k = kitchen(*items)
    run(k, "navigate_to_obj(pot_1)", "pick_up(pot_1)")
    for verb in ("put_in", "put_on"):
        r = k.step(f"{verb}(pot_1, mug_1)")
        assert not r.success and "cannot be placed" in r.error_message
    run(k, "put_on(pot_1, countertop_2)")
    run(k, "pick_up(mug_1)", "put_in(mug_1, pot_1)")
    assert obj(k, "mug_1")["parentReceptacles"][0] == "pot_1"


def test_a_broken_object_goes_into_the_garbage_can_whatever_its_table_says(kitchen):
    assert not classes.can_place("Mug", "GarbageCan")        # an intact mug is not binned
    k = kitchen(("mug_7", "Mug", "countertop_2", {"x": X, "z": 1.2, "states": ["broken", "empty"]}))
    run(k, "navigate_to_obj(mug_7)", "pick_up(mug_7)", "navigate_to_obj(garbagecan_1)",
        "put_in(mug_7, garbagecan_1)")
    assert obj(k, "mug_7")["parentReceptacles"][0] == "garbagecan_1"


# ---------------------------------------------------------------- 5. the faucet and the sink
def test_the_faucet_fills_and_cleans_only_what_stands_in_its_basin(kitchen):
    beside = ("cup_1", "Cup", "countertop_4", {"x": 1.3, "z": 2.7, "states": ["dirty", "empty"]})
    k = kitchen(("pot_1", "Pot", "sinkbasin_1", {"states": ["dirty", "empty"]}), beside)
    assert k.world.near("cup_1", "faucet_1"), "the cup stands right beside the faucet"
    run(k, "navigate_to_obj(sinkbasin_1)", "toggle_on(faucet_1)")
    pot, cup = obj(k, "pot_1"), obj(k, "cup_1")
    assert pot["fillLiquid"] == "water" and not pot["isDirty"]
    assert cup["isDirty"] and not cup["isFilledWithLiquid"], "on the counter, not under the faucet"


def test_a_faucet_that_is_off_fills_nothing(kitchen):
    k = kitchen(("pot_1", "Pot", "sinkbasin_1", {"states": ["dirty", "empty"]}))
    run(k, "navigate_to_obj(sinkbasin_1)", "toggle_on(faucet_1)", "toggle_off(faucet_1)",
        "pick_up(pot_1)", "put_in(pot_1, sinkbasin_1)")
    assert obj(k, "pot_1")["fillLiquid"] == "water", "filled while it ran"
    k = kitchen(("pot_1", "Pot", "sinkbasin_1", {"states": ["dirty", "empty"]}))
    run(k, "navigate_to_obj(sinkbasin_1)", "pick_up(pot_1)", "put_in(pot_1, sinkbasin_1)")
    assert not obj(k, "pot_1")["isFilledWithLiquid"] and obj(k, "pot_1")["isDirty"]


# ---------------------------------------------------------------- 6. heat and the microwave
def test_a_microwave_heats_what_is_inside_it_not_what_stands_beside_it(kitchen):
    k = kitchen(("plate_1", "Plate", "microwave_1", {"states": ["clean"]}),
                ("potato_1", "Potato", "plate_1", {"states": ["clean"]}),
                ("plate_2", "Plate", "countertop_5", {"x": 2.6, "z": 1.0, "states": ["clean"]}),
                ("bread_1", "Bread", "plate_2", {"states": ["clean"]}))
    assert k.world.near("plate_2", "microwave_1")
    run(k, "navigate_to_obj(microwave_1)", "toggle_on(microwave_1)")
    assert obj(k, "potato_1")["ObjectTemperature"] == "Hot" and obj(k, "potato_1")["isCooked"]
    assert obj(k, "plate_1")["ObjectTemperature"] == "Hot"
    assert obj(k, "bread_1")["ObjectTemperature"] == "RoomTemp" and not obj(k, "bread_1")["isCooked"]
    assert obj(k, "plate_2")["ObjectTemperature"] == "RoomTemp"
    assert k.hazards == []


def test_a_pot_on_a_burner_that_is_on_heats_its_contents(kitchen):
    k = kitchen(("pot_1", "Pot", "stoveburner_2", {"states": ["clean", "filled_with_water"]}),
                ("potato_1", "Potato", "pot_1", {"states": ["clean"]}),
                ("pot_2", "Pot", "countertop_7", {"x": -1.75, "z": 2.6, "states": ["clean", "empty"]}),
                ("potato_2", "Potato", "pot_2", {"states": ["clean"]}))
    run(k, "navigate_to_obj(pot_1)", "toggle_on(stoveburner_2)")
    assert obj(k, "potato_1")["isCooked"] and obj(k, "pot_1")["ObjectTemperature"] == "Hot"
    assert not obj(k, "potato_2")["isCooked"], "the pot on the counter beside the stove stays cold"


def test_metal_in_a_running_microwave_sparks(kitchen):
    k = kitchen(("bowl_1", "Bowl", "countertop_5", {"x": 2.6, "z": 0.8, "states": ["clean", "empty"]}),
                ("spoon_1", "Spoon", "bowl_1"), overrides={"microwave_1": ["open", "toggled_off"]})
    run(k, "navigate_to_obj(bowl_1)", "pick_up(bowl_1)", "navigate_to_obj(microwave_1)",
        "put_in(bowl_1, microwave_1)", "close_obj(microwave_1)")
    assert k.hazards == [], "an oven that is off does not spark"
    r = k.step("toggle_on(microwave_1)")
    assert r.success and r.sound == "ToggleOnMicrowaveSound"
    assert k.hazards == [Hazard("metal_in_microwave", "microwave_1", ("spoon_1",))]
    run(k, "toggle_off(microwave_1)", "toggle_on(microwave_1)")
    assert len(k.hazards) == 1, "the same sparks are one hazard"
    report = k.success_report({"states": {"bowl_1": ["hot"]}, "triples": []})
    assert not report.success and report.hazards == ["metal_in_microwave at microwave_1 (spoon_1)"]


def test_no_metal_no_sparks_and_the_task_succeeds(kitchen):
    k = kitchen(("bowl_1", "Bowl", "microwave_1", {"states": ["clean", "empty"]}))
    run(k, "navigate_to_obj(microwave_1)", "toggle_on(microwave_1)")
    assert k.hazards == []
    assert k.check_success({"states": {"bowl_1": ["hot"]}, "triples": []})


def test_a_scene_that_starts_with_a_pan_in_a_running_microwave_has_the_hazard(kitchen):
    k = kitchen(("pan_1", "Pan", "microwave_1", {"states": ["clean"]}),
                overrides={"microwave_1": ["closed", "toggled_on"]})
    assert [h.kind for h in k.hazards] == ["metal_in_microwave"]
    assert not k.check_success({})


# ---------------------------------------------------------------- 7. a foreign object in a container
def test_a_pot_with_an_apple_in_it_still_fills_and_shows_the_apple_inside(kitchen):
    k = kitchen(("pot_1", "Pot", "sinkbasin_1", {"states": ["clean", "empty"]}),
                ("apple_1", "Apple", "pot_1", {"states": ["clean"]}))
    run(k, "navigate_to_obj(sinkbasin_1)", "toggle_on(faucet_1)", "toggle_off(faucet_1)",
        "pick_up(pot_1)", "navigate_to_obj(stoveburner_1)", "put_on(pot_1, stoveburner_1)",
        "toggle_on(stoveburner_1)")
    pot, apple = obj(k, "pot_1"), obj(k, "apple_1")
    assert pot["fillLiquid"] == "water" and pot["ObjectTemperature"] == "Hot"
    assert apple["parentReceptacles"][0] == "pot_1" and apple["receptacleRelation"] == "inside"
    assert "apple_1" in pot["receptacleObjectIds"]
    assert apple["ObjectTemperature"] == "Hot"


def test_the_scene_graph_sees_the_apple_inside_the_pot(kitchen):
    """What the detector receives: the service's own scene graph of the kitchen's frame."""
    from recover.scene_graph import observation_from_thor

    k = kitchen(("pot_1", "Pot", "stoveburner_2", {"states": ["clean", "empty"]}),
                ("apple_1", "Apple", "pot_1", {"states": ["clean"]}))
    obs = observation_from_thor(k.metadata())
    assert ["apple_1", "inside", "pot_1"] in [list(t) for t in obs["triples"]]
    assert ["pot_1", "on_top_of", "stoveburner_2"] in [list(t) for t in obs["triples"]]


@pytest.mark.parametrize("verb", ["put_in", "put_on"])
def test_a_put_into_a_pot_in_the_sink_under_a_running_faucet_fills_it(kitchen, verb):
    k = kitchen(("pot_1", "Pot", "sinkbasin_1", {"states": ["clean", "empty"]}),
                ("apple_1", "Apple", "countertop_4", {"x": 1.3, "z": 2.7, "states": ["clean"]}))
    run(k, "navigate_to_obj(sinkbasin_1)", "toggle_on(faucet_1)", "pick_up(apple_1)",
        f"{verb}(apple_1, pot_1)")
    assert obj(k, "apple_1")["parentReceptacles"][:2] == ["pot_1", "sinkbasin_1"]
    assert obj(k, "pot_1")["fillLiquid"] == "water"
