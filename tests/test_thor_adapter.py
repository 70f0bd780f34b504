"""The AI2-THOR adapter against a fake controller (never Unity): action mapping, ids, faults."""

from __future__ import annotations

import copy
import math
import sys
from typing import Any

import pytest
from ai2thor.server import Event

from recover_client.kitchen import Environment
from recover_client.thor_adapter import IdResolver, ThorEnvironment, ThorNotInstalled

CT1 = "CounterTop|-01.50|+00.95|+00.50"
CT2 = "CounterTop|+01.20|+00.95|-00.75"
MUG = "Mug|-01.60|+01.00|+00.40"
CM = "CoffeeMachine|-01.40|+00.95|+00.70"
BURNER = "StoveBurner|+00.20|+00.92|-01.60"
KNOB = "StoveKnob|+00.20|+00.88|-01.40"
PAN = "Pan|+00.20|+00.96|-01.60"
FRIDGE = "Fridge|-02.10|+00.00|+01.90"
EGG = "Egg|-02.05|+00.80|+01.95"
TOMATO = "Tomato|+01.10|+01.00|-00.80"
KNIFE = "Knife|+01.35|+00.96|-00.70"
CUP = "Cup|+01.25|+01.00|-00.60"


def _obj(oid: str, otype: str, pos: tuple[float, float, float], **kw: Any) -> dict[str, Any]:
    o = {"objectId": oid, "objectType": otype, "name": otype + "_a1", "visible": True, "distance": 1.0,
         "position": {"x": pos[0], "y": pos[1], "z": pos[2]}, "rotation": {"x": 0, "y": 0, "z": 0},
         "receptacle": False, "receptacleObjectIds": None, "parentReceptacles": None, "pickupable": False,
         "isPickedUp": False, "openable": False, "isOpen": False, "toggleable": False, "isToggled": False,
         "breakable": False, "isBroken": False, "canFillWithLiquid": False, "isFilledWithLiquid": False,
         "fillLiquid": None, "dirtyable": False, "isDirty": False, "cookable": False, "isCooked": False,
         "sliceable": False, "isSliced": False, "ObjectTemperature": "RoomTemp", "isHeatSource": False,
         "isColdSource": False, "salientMaterials": None, "controlledObjects": None,
         "axisAlignedBoundingBox": {"center": {"x": pos[0], "y": pos[1], "z": pos[2]},
                                    "size": {"x": 0.1, "y": 0.1, "z": 0.1}}}
    o.update(kw)
    return o


def scene() -> dict[str, Any]:
    objs = [
        _obj(CT1, "CounterTop", (-1.5, 0.95, 0.5), receptacle=True, receptacleObjectIds=[MUG, CM]),
        _obj(CT2, "CounterTop", (1.2, 0.95, -0.75), receptacle=True, receptacleObjectIds=[TOMATO, KNIFE, CUP]),
        _obj(MUG, "Mug", (-1.6, 1.0, 0.4), pickupable=True, receptacle=True, receptacleObjectIds=[],
             parentReceptacles=[CT1], breakable=True, canFillWithLiquid=True, dirtyable=True,
             salientMaterials=["Ceramic"]),
        _obj(CM, "CoffeeMachine", (-1.4, 0.95, 0.7), receptacle=True, receptacleObjectIds=[], toggleable=True,
             parentReceptacles=[CT1]),
        _obj(BURNER, "StoveBurner", (0.2, 0.92, -1.6), receptacle=True, receptacleObjectIds=[PAN]),
        _obj(KNOB, "StoveKnob", (0.2, 0.88, -1.4), toggleable=True, controlledObjects=[BURNER]),
        _obj(PAN, "Pan", (0.2, 0.96, -1.6), pickupable=True, receptacle=True, receptacleObjectIds=[],
             parentReceptacles=[BURNER], dirtyable=True),
        _obj(FRIDGE, "Fridge", (-2.1, 0.9, 1.9), receptacle=True, openable=True, receptacleObjectIds=[EGG]),
        _obj(EGG, "Egg", (-2.05, 0.8, 1.95), pickupable=True, parentReceptacles=[FRIDGE], breakable=True,
             sliceable=True, cookable=True),
        _obj(TOMATO, "Tomato", (1.1, 1.0, -0.8), pickupable=True, parentReceptacles=[CT2], sliceable=True),
        _obj(KNIFE, "Knife", (1.35, 0.96, -0.7), pickupable=True, parentReceptacles=[CT2]),
        _obj(CUP, "Cup", (1.25, 1.0, -0.6), pickupable=True, receptacle=True, receptacleObjectIds=[],
             parentReceptacles=[CT2], canFillWithLiquid=True, isFilledWithLiquid=True, fillLiquid="coffee",
             breakable=True, dirtyable=True, salientMaterials=["Glass"]),
    ]
    return {"objects": objs, "agent": {"position": {"x": 0.0, "y": 0.9, "z": 0.0}, "rotation": {"x": 0, "y": 0, "z": 0},
                                       "cameraHorizon": 0.0, "isStanding": True},
            "inventoryObjects": [], "lastAction": "Initialize", "lastActionSuccess": True, "errorMessage": "",
            "sceneName": "FloorPlan16", "screenWidth": 300, "screenHeight": 300, "actionReturn": None}


class FakeController:
    """Just enough of ai2thor.controller.Controller: it answers with ai2thor.server.Event objects."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, dict[str, Any]]] = []
        self.md = scene()

    # helpers
    def _o(self, oid: str) -> dict[str, Any]:
        return next(o for o in self.md["objects"] if o["objectId"] == oid)

    def _event(self, action: str, ok: bool = True, error: str = "", ret: Any = None) -> Event:
        self.md.update(lastAction=action, lastActionSuccess=ok, errorMessage=error, actionReturn=ret)
        return Event(copy.deepcopy(self.md))

    def _detach(self, oid: str) -> None:
        for o in self.md["objects"]:
            if o.get("receptacleObjectIds") and oid in o["receptacleObjectIds"]:
                o["receptacleObjectIds"].remove(oid)
        self._o(oid)["parentReceptacles"] = None

    # the Controller API
    def reset(self, scene: str = "FloorPlan1") -> Event:
        self.calls.append(("reset", {"scene": scene}))
        self.md = globals()["scene"]()
        self.md["sceneName"] = scene
        return self._event("Initialize")

    def step(self, action: str, **kw: Any) -> Event:
        self.calls.append((action, kw))
        held = self.md["inventoryObjects"][0]["objectId"] if self.md["inventoryObjects"] else None
        if action == "GetReachablePositions":
            grid = [{"x": x / 4, "y": 0.9, "z": z / 4} for x in range(-8, 9) for z in range(-8, 9)]
            return self._event(action, ret=grid)
        if action == "Teleport":
            self.md["agent"].update(position=kw["position"], rotation=kw["rotation"], cameraHorizon=kw["horizon"])
            return self._event(action)
        if action == "PickupObject":
            if held:
                return self._event(action, False, "Agent hand is full")
            self._detach(kw["objectId"])
            self._o(kw["objectId"])["isPickedUp"] = True
            otype = self._o(kw["objectId"])["objectType"]
            self.md["inventoryObjects"] = [{"objectId": kw["objectId"], "objectType": otype}]
            return self._event(action)
        if action == "PutObject":
            if not held:
                return self._event(action, False, "Nothing in hand")
            r = self._o(kw["objectId"])
            r.setdefault("receptacleObjectIds", [])
            r["receptacleObjectIds"] = (r["receptacleObjectIds"] or []) + [held]
            o = self._o(held)
            o.update(isPickedUp=False, parentReceptacles=[kw["objectId"]])
            self.md["inventoryObjects"] = []
            return self._event(action)
        if action in ("OpenObject", "CloseObject"):
            self._o(kw["objectId"])["isOpen"] = action == "OpenObject"
            return self._event(action)
        if action in ("ToggleObjectOn", "ToggleObjectOff"):
            o = self._o(kw["objectId"])
            if not o["toggleable"]:
                return self._event(action, False, "not toggleable")
            o["isToggled"] = action == "ToggleObjectOn"
            return self._event(action)
        if action == "SliceObject":
            o = self._o(kw["objectId"])
            o["isSliced"] = True
            parent = (o.get("parentReceptacles") or [None])[0]
            if o["objectType"] == "Egg":
                new = [(f"{o['objectId']}|EggCracked_0", "EggCracked")]
            else:
                new = [(f"{o['objectId']}|{o['objectType']}Sliced_{i}", o["objectType"] + "Sliced") for i in (1, 2)]
            for nid, nt in new:
                p = o["position"]
                self.md["objects"].append(_obj(nid, nt, (p["x"], p["y"], p["z"]), pickupable=True,
                                               parentReceptacles=[parent] if parent else None))
            if o["objectType"] == "Egg":
                self.md["objects"] = [x for x in self.md["objects"] if x["objectId"] != o["objectId"]]
            return self._event(action)
        if action == "EmptyLiquidFromObject":
            self._o(kw["objectId"]).update(isFilledWithLiquid=False, fillLiquid=None)
            return self._event(action)
        if action == "FillObjectWithLiquid":
            self._o(kw["objectId"]).update(isFilledWithLiquid=True, fillLiquid=kw["fillLiquid"])
            return self._event(action)
        if action == "DropHandObject":
            o = self._o(held)
            o["isPickedUp"] = False
            self.md["inventoryObjects"] = []
            return self._event(action)
        if action == "BreakObject":
            o = self._o(kw["objectId"])
            if o["objectType"] == "Egg":        # AI2-THOR: a broken egg becomes an EggCracked
                p = o["position"]
                self.md["objects"].append(_obj(f"{o['objectId']}|EggCracked_0", "EggCracked",
                                               (p["x"], p["y"] - 0.5, p["z"]), pickupable=True))
                self.md["objects"] = [x for x in self.md["objects"] if x["objectId"] != o["objectId"]]
                if held == o["objectId"]:
                    self.md["inventoryObjects"] = []
            else:
                o["isBroken"] = True
            return self._event(action)
        if action == "DirtyObject":
            self._o(kw["objectId"])["isDirty"] = True
            return self._event(action)
        return self._event(action, False, f"unknown action {action}")


def actions(fake: FakeController) -> list[str]:
    return [a for a, _ in fake.calls]


@pytest.fixture
def env() -> tuple[ThorEnvironment, FakeController]:
    fake = FakeController()
    e = ThorEnvironment(fake, scene="FloorPlan16")
    e.reset({"name": "t", "thor": {"scene": "FloorPlan16"}})
    return e, fake


def test_it_is_an_environment(env):
    assert isinstance(env[0], Environment)


def test_missing_ai2thor_gives_an_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "ai2thor.controller", None)
    with pytest.raises(ThorNotInstalled, match=r"recover\[thor\]"):
        ThorEnvironment(scene="FloorPlan1")


def test_reset_uses_the_tasks_floor_plan_and_setup_actions():
    fake = FakeController()
    e = ThorEnvironment(fake)
    md = e.reset({"thor": {"scene": "FloorPlan16", "setup": [{"action": "DirtyObject", "objectId": "mug_1",
                                                              "forceAction": True}]}})
    assert fake.calls[0] == ("reset", {"scene": "FloorPlan16"})
    assert ("DirtyObject", {"objectId": MUG, "forceAction": True}) in fake.calls
    assert md["sceneName"] == "FloorPlan16"


def test_readable_and_reflect_ids_resolve_to_objectids(env):
    e, _ = env
    md = e.metadata()
    r = e.resolver
    assert r.resolve(MUG, md) == MUG
    assert r.resolve("mug_1", md) == MUG
    assert r.resolve("Mug", md) == MUG
    # numbering follows objectId order: "CounterTop|+01.20..." sorts before "CounterTop|-01.50..."
    assert r.resolve("countertop_1", md) == CT2 and r.resolve("CounterTop-1", md) == CT2
    assert r.resolve("countertop_2", md) == CT1 and r.resolve("CounterTop-2", md) == CT1
    assert r.resolve("ghost_1", md) is None


def test_navigation_teleports_to_the_nearest_reachable_pose_facing_the_object(env):
    e, fake = env
    r = e.step("navigate_to_obj(mug_1)")
    assert r.success and r.sound is None
    tele = [kw for a, kw in fake.calls if a == "Teleport"][-1]
    assert (tele["position"]["x"], tele["position"]["z"]) == (-1.5, 0.5)
    e.step("navigate_to_obj(tomato_1)")
    tele = [kw for a, kw in fake.calls if a == "Teleport"][-1]
    assert (tele["position"]["x"], tele["position"]["z"]) == (1.0, -0.75)
    yaw = math.degrees(math.atan2(1.1 - 1.0, -0.8 - -0.75)) % 360
    assert tele["rotation"]["y"] == pytest.approx(yaw), "turned to face the tomato"
    assert 0 < tele["horizon"] <= 60, "looking down at the counter"
    assert actions(fake).count("GetReachablePositions") == 1, "reachable positions are cached"


def test_pick_and_put_map_to_pickup_and_putobject(env):
    e, fake = env
    e.step("navigate_to_obj(mug_1)")
    r = e.step("pick_up(mug_1)")
    assert r.success and r.sound == "PickUpObjectSound"
    assert fake.calls[-1] == ("PickupObject", {"objectId": MUG, "forceAction": False})
    r = e.step(f"put_in({MUG}, coffeemachine_1)")
    assert r.success and r.sound == "PutObjectSound"
    assert fake.calls[-1] == ("PutObject", {"objectId": CM, "forceAction": False, "placeStationary": True})
    r = e.step("put_in(mug_1, coffeemachine_1)")
    assert not r.success and "gripper" in r.error_message


def test_stove_burner_is_switched_through_its_knob(env):
    e, fake = env
    e.step("navigate_to_obj(stoveburner_1)")
    r = e.step("toggle_on(stoveburner_1)")
    assert r.success and r.sound == "ToggleOnStoveBurnerSound"
    assert fake.calls[-1] == ("ToggleObjectOn", {"objectId": KNOB, "forceAction": False})


def test_open_and_close(env):
    e, fake = env
    e.step("navigate_to_obj(fridge_1)")
    assert e.step("open_obj(fridge_1)").sound == "OpenFridgeSound"
    assert fake.calls[-1][0] == "OpenObject"
    assert e.step("close_obj(fridge_1)").sound == "CloseFridgeSound"


def test_slicing_needs_a_knife_and_names_the_slices(env):
    e, fake = env
    e.step("navigate_to_obj(tomato_1)")
    n = len(fake.calls)
    r = e.step("slice_obj(tomato_1)")
    assert not r.success and "knife" in r.error_message and len(fake.calls) == n, "refused locally"
    e.step("pick_up(knife_1)")
    r = e.step("slice_obj(tomato_1)")
    assert r.success and r.sound == "SliceVeggySound"
    assert e.resolver.resolve("tomato_1_slice_2", e.metadata()) == f"{TOMATO}|TomatoSliced_2"


def test_cracking_breaks_the_held_egg_and_picks_the_cracked_egg_up_again(env):
    e, fake = env
    e.step("navigate_to_obj(fridge_1)")
    e.step("open_obj(fridge_1)")
    e.step("pick_up(egg_1)")
    e.step("navigate_to_obj(pan_1)")
    r = e.step("crack_obj(egg_1)")
    assert r.success and r.sound == "CrackEggSound"
    assert actions(fake)[-2:] == ["BreakObject", "PickupObject"]
    assert fake.calls[-1][1] == {"objectId": f"{EGG}|EggCracked_0", "forceAction": True}
    assert e.resolver.resolve("egg_1_cracked", e.metadata()) == f"{EGG}|EggCracked_0"
    assert fake.md["inventoryObjects"][0]["objectType"] == "EggCracked"
    r = e.step("put_in(egg_1_cracked, pan_1)")
    assert r.success and fake.calls[-1][1]["objectId"] == PAN


def test_pouring_empties_the_source_and_fills_the_target(env):
    e, fake = env
    e.step("navigate_to_obj(cup_1)")
    e.step("pick_up(cup_1)")
    e.step("navigate_to_obj(mug_1)")
    r = e.step("pour(cup_1, mug_1)")
    assert r.success and r.sound == "PourLiquidSound"
    assert actions(fake)[-2:] == ["EmptyLiquidFromObject", "FillObjectWithLiquid"]
    assert fake.calls[-1][1]["fillLiquid"] == "coffee"


def test_readable_ids_mode_renames_the_metadata_and_judges_success():
    fake = FakeController()
    e = ThorEnvironment(fake, readable_ids=True)
    md = e.reset({"thor": {"scene": "FloorPlan16"}})
    ids = {o["objectId"] for o in md["objects"]}
    assert {"mug_1", "countertop_1", "countertop_2", "stoveburner_1"} <= ids
    mug = next(o for o in md["objects"] if o["objectId"] == "mug_1")
    assert mug["parentReceptacles"] == ["countertop_2"]
    for a in ("navigate_to_obj(mug_1)", "pick_up(mug_1)", "navigate_to_obj(coffeemachine_1)",
              "put_in(mug_1, coffeemachine_1)"):
        assert e.step(a).success
    assert e.check_success({"states": {}, "triples": [["mug_1", "inside", "coffeemachine_1"]]})


def test_success_with_readable_ids_over_thor_ids(env):
    e, _ = env
    assert e.check_success({"states": {"cup_1": ["filled_with_coffee"]}, "triples": []})
    assert not e.check_success({"states": {"mug_1": ["filled_with_coffee"]}, "triples": []})


def test_faults_no_effect_and_drop(env):
    e, fake = env
    e.apply_faults([{"step": 2, "kind": "no_effect", "action": "pick_up(mug_1)"},
                    {"step": 4, "kind": "drop", "action": "navigate_to_obj(coffeemachine_1)"}])
    e.step("navigate_to_obj(mug_1)")
    n = len(fake.calls)
    r = e.step("pick_up(mug_1)")
    assert r.success and r.sound is None and len(fake.calls) == n, "not sent to AI2-THOR"
    assert e.metadata()["inventoryObjects"] == []
    assert e.step("pick_up(mug_1)").success
    r = e.step("navigate_to_obj(coffeemachine_1)")
    assert r.success and r.sound == "CeramicBreakSound"
    assert actions(fake)[-2:] == ["DropHandObject", "BreakObject"]


def test_unknown_ids_fail_without_calling_thor(env):
    e, fake = env
    n = len(fake.calls)
    r = e.step("pick_up(unicorn_1)")
    assert not r.success and "unicorn_1" in r.error_message and len(fake.calls) == n


def test_resolver_numbers_by_type_in_objectid_order():
    r = IdResolver()
    r.reset({"objects": [{"objectId": "Mug|b", "objectType": "Mug"}, {"objectId": "Mug|a", "objectType": "Mug"}]})
    assert r.readable("Mug|a") == "mug_1" and r.readable("Mug|b") == "mug_2"


def test_a_put_into_a_sink_goes_into_its_basin(env):
    """REFLECT writes ``put_in Pot Sink``; AI2-THOR's receptacle is the Sink's SinkBasin."""
    e, fake = env
    sink = "Sink|+01.00|+00.92|+01.00"
    fake.md["objects"] += [_obj(sink, "Sink", (1.0, 0.92, 1.0)),
                           _obj(sink + "|SinkBasin", "SinkBasin", (1.0, 0.85, 1.0), receptacle=True,
                                receptacleObjectIds=[], parentReceptacles=[sink])]
    e.step("navigate_to_obj(mug_1)")
    e.step("pick_up(mug_1)")
    r = e.step(f"put_in(mug_1, {sink})")
    assert r.success
    assert fake.calls[-1] == ("PutObject", {"objectId": sink + "|SinkBasin", "forceAction": False,
                                            "placeStationary": True})
    e.step("pick_up(mug_1)")
    e.step("put_in(mug_1, coffeemachine_1)")             # a receptacle is used as it is
    assert fake.calls[-1][1]["objectId"] == CM
