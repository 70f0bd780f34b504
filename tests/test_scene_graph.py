"""The scene graph: AI2-THOR metadata -> objects with states and triples (service side)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from recover.scene_graph import observation_from_thor

FIXTURE = Path(__file__).parent / "fixtures" / "thor_kitchen_metadata.json"

CT = "CounterTop|+00.69|+00.95|-00.75"
SINK = "Sink|-01.33|+00.92|-01.23"
BASIN = SINK + "|SinkBasin"
MUG = "Mug|-01.36|+00.84|-01.20"
BURNER = "StoveBurner|-00.04|+00.92|-01.50"
PAN = "Pan|-00.04|+00.96|-01.50"
FRIDGE = "Fridge|-02.10|+00.00|+01.07"
EGG = "Egg|-02.04|+00.81|+01.24"
BOWL = "Bowl|+00.27|+00.97|-00.75"
APPLE = "Apple|+00.27|+01.04|-00.75"
KNIFE = "Knife|-00.70|+01.28|-00.50"
POT = "Pot|+00.50|+01.00|-00.72"
SPATULA = "Spatula|+00.50|+00.96|-00.90"
SALT = "SaltShaker|+01.20|+01.30|-01.05"
PEPPER = "PepperShaker|+01.20|+01.00|-01.05"
BUTTERKNIFE = "ButterKnife|+01.45|+00.97|-01.05"


@pytest.fixture
def metadata() -> dict:
    return json.loads(FIXTURE.read_text())


@pytest.fixture
def obs(metadata) -> dict:
    return observation_from_thor(metadata)


def triples(obs, pred=None):
    return {tuple(t) for t in obs["triples"] if pred is None or t[1] == pred}


def states(obs, oid):
    return next(o["states"] for o in obs["objects"] if o["id"] == oid)


def test_ai2thor_ids_and_types_pass_unchanged(obs, metadata):
    assert [o["id"] for o in obs["objects"]] == [o["objectId"] for o in metadata["objects"]]
    assert {o["class"] for o in obs["objects"]} >= {"Mug", "SinkBasin", "StoveKnob", "TomatoSliced"}


def test_states_follow_the_flags(obs):
    assert states(obs, MUG) == ["dirty", "empty"]
    assert states(obs, "Cup|+00.05|+00.99|-00.62") == ["clean", "filled_with_coffee"]
    assert states(obs, FRIDGE) == ["closed"]
    assert states(obs, "Microwave|-01.23|+00.90|-01.68") == ["open", "toggled_off"]
    assert states(obs, EGG) == ["cold"]
    assert states(obs, PAN) == ["clean", "hot"]
    assert states(obs, "Tomato|-00.39|+01.14|-00.81") == ["sliced"]


def test_every_openable_toggleable_dirtyable_fillable_reports_a_state(obs, metadata):
    by_id = {o["objectId"]: o for o in metadata["objects"]}
    for o in obs["objects"]:
        m, s = by_id[o["id"]], set(o["states"])
        if m["openable"]:
            assert s & {"open", "closed"}, o["id"]
        if m["toggleable"]:
            assert s & {"toggled_on", "toggled_off"}, o["id"]
        if m["dirtyable"]:
            assert s & {"dirty", "clean"}, o["id"]
        if m["canFillWithLiquid"]:
            assert any(x == "empty" or x.startswith("filled_with_") for x in s), o["id"]


def test_a_knob_switched_burner_reports_the_knobs_state(obs):
    assert states(obs, BURNER) == ["toggled_on"]


def test_inside_and_on_top_of_from_the_innermost_parent(obs):
    t = triples(obs)
    assert (MUG, "inside", BASIN) in t and (MUG, "inside", SINK) not in t
    assert (APPLE, "inside", BOWL) in t and (APPLE, "on_top_of", CT) not in t
    assert (BOWL, "on_top_of", CT) in t
    assert (PAN, "on_top_of", BURNER) in t
    assert (EGG, "inside", FRIDGE) in t


def test_the_gripper(obs, metadata):
    t = triples(obs)
    assert (KNIFE, "inside", "robot_gripper") in t and ("nothing", "inside", "robot_gripper") not in t
    assert not [x for x in t if x[0] == KNIFE and x[1] != "inside" and x[1] != "near"]
    empty = copy.deepcopy(metadata)
    empty["inventoryObjects"] = []
    for o in empty["objects"]:
        o["isPickedUp"] = False
    assert ("nothing", "inside", "robot_gripper") in triples(observation_from_thor(empty))


def test_near_is_horizontal_within_half_a_metre_and_ignores_the_floor(obs):
    near = triples(obs, "near")
    assert ("Faucet|-01.37|+01.17|-01.48", "near", BASIN) in near
    assert (PAN, "near", BURNER) in near
    assert not [x for x in near if "Floor" in x[0] or "Floor" in x[2]]
    assert not any({x[0], x[2]} == {MUG, PAN} for x in near)
    for a, _, b in near:
        assert a < b, "one triple per pair, ids in order"


def test_above_under_left_right_with_reflects_thresholds(obs):
    t = triples(obs)
    assert (SALT, "above", PEPPER) in t and (PEPPER, "under", SALT) in t
    # the agent looks along -z, so its right is -x: the pepper (x 1.20) is right of the butter knife (x 1.50)
    assert (PEPPER, "right_of", BUTTERKNIFE) in t and (BUTTERKNIFE, "left_of", PEPPER) in t
    spatial = [x for x in t if x[1] in ("above", "under", "left_of", "right_of")]
    bulky = ("CounterTop", "Sink", "StoveBurner", "Fridge", "Shelf", "Floor", "Microwave")
    assert not [x for x in spatial if x[0].split("|")[0] in bulky or x[2].split("|")[0] in bulky]
    assert not [x for x in spatial if EGG in x], "the egg in the closed fridge is not seen"
    assert not [x for x in spatial if KNIFE in x], "what the robot carries takes no such edges"
    assert not [x for x in spatial if {x[0], x[2]} == {APPLE, BOWL}], "nor an object and its bowl"


def test_blocking_from_the_robots_viewpoint(obs, metadata):
    assert (POT, "blocking", SPATULA) in triples(obs, "blocking")
    behind = copy.deepcopy(metadata)
    behind["agent"]["position"]["z"] = -2.2   # seen from the other side, the spatula is in front
    behind["agent"]["rotation"]["y"] = 0.0
    assert (POT, "blocking", SPATULA) not in triples(observation_from_thor(behind), "blocking")


def test_without_an_agent_pose_there_are_no_view_relations(metadata):
    del metadata["agent"]
    obs = observation_from_thor(metadata)
    assert not triples(obs, "left_of") and not triples(obs, "blocking")
    assert triples(obs, "above")


def test_bad_input_is_refused():
    with pytest.raises(ValueError):
        observation_from_thor({"agent": {}})
    assert observation_from_thor({"objects": []})["triples"] == [["nothing", "inside", "robot_gripper"]]


def test_the_embedded_kitchens_relation_hint_decides_in_or_on():
    from recover_client.kitchen import EmbeddedKitchen
    from recover_client.tasks import load_task

    t = load_task("T2")
    k = EmbeddedKitchen()
    k.reset(t)
    for a in t["plan"][:4]:
        k.step(a)
    obs = observation_from_thor(k.metadata())
    assert ("mug_1", "inside", "coffeemachine_1") in triples(obs)
    assert ("coffeemachine_1", "on_top_of", "countertop_1") in triples(obs)
    md = k.metadata()
    for o in md["objects"]:
        if o["objectId"] == "mug_1":
            o["receptacleRelation"] = "on_top_of"
    assert ("mug_1", "on_top_of", "coffeemachine_1") in triples(observation_from_thor(md))
    for a in t["plan"][4:]:
        k.step(a)
    obs = observation_from_thor(k.metadata())
    assert ("mug_1", "on_top_of", "diningtable_1") in triples(obs)
    assert "filled_with_coffee" in states(obs, "mug_1")
    assert ("nothing", "inside", "robot_gripper") in triples(obs)


def test_contents_of_a_held_plate_travel_with_the_gripper():
    from recover_client.kitchen import EmbeddedKitchen
    from recover_client.tasks import load_task

    t = load_task("T10")
    k = EmbeddedKitchen()
    k.reset(t)
    for a in t["plan"][:28]:  # ... pick_up(plate_1) with the sandwich on it
        k.step(a)
    obs = observation_from_thor(k.metadata())
    assert ("plate_1", "inside", "robot_gripper") in triples(obs)
    assert ("bread_1_slice_2", "on_top_of", "plate_1") in triples(obs)
    spatial = [x for x in triples(obs) if x[1] in ("above", "under", "left_of", "right_of", "blocking")]
    assert not [x for x in spatial if "plate_1" in x or "bread_1_slice_2" in x]


def test_an_object_touching_two_unrelated_receptacles_rests_on_the_one_under_it(metadata):
    """AI2-THOR lists every receptacle an object touches, in no fixed order: a pan on its burner
    whose handle lies over the counter rests on the burner, whichever comes first."""
    for o in metadata["objects"]:
        if o["objectId"] == PAN:
            o["parentReceptacles"] = [CT, BURNER]
    obs = observation_from_thor(metadata)
    assert (PAN, "on_top_of", BURNER) in triples(obs)
    assert (PAN, "on_top_of", CT) not in triples(obs)


def test_the_innermost_receptacle_whatever_the_order_of_the_list(metadata):
    for o in metadata["objects"]:
        if o["objectId"] == APPLE:
            o["parentReceptacles"] = [CT, BOWL]
        if o["objectId"] == MUG:
            o["parentReceptacles"] = [BASIN, SINK]
    obs = observation_from_thor(metadata)
    assert (APPLE, "inside", BOWL) in triples(obs)
    assert (MUG, "inside", BASIN) in triples(obs)


def test_a_knob_is_near_the_burner_it_switches_whatever_the_distance(metadata):
    """A rear burner's knob sits at the front of the stove, more than half a metre away: the
    robot at the burner still reaches the knob that works it (and only that one)."""
    knob = next(o for o in metadata["objects"] if o["objectType"] == "StoveKnob")
    far = {"x": 0.86, "y": 0.9, "z": -1.50}  # 0.9 m beside the burner
    knob["position"] = dict(far)
    knob["axisAlignedBoundingBox"]["center"] = dict(far)
    obs = observation_from_thor(metadata)
    near = {frozenset((a, b)) for a, _, b in triples(obs, "near")}
    assert frozenset((knob["objectId"], BURNER)) in near
    assert len([t for t in obs["triples"] if t[1] == "near" and knob["objectId"] in t]) == 1

