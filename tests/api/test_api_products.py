"""Objects made by actions (DESIGN.md §4): a plan names a product before it exists.

A toast-bread plan says ``put_in(breadsliced_1, toaster_7)`` before ``slice_obj`` has made
any slice. The world here names its slices AI2-THOR-style (``Bread|…|BreadSliced_1``), as a
real simulator would. The service must not call the unmade slice a perception failure, must
bind the plan's name to the perceived slice once it appears (``bindings``), rewrite the
remaining plan with the perceived id, and judge the success condition (which names
``breadsliced_1`` too) on the bound object. A plan that uses a slice no step makes has a
planning failure at the plan check.
"""

from __future__ import annotations

from typing import Any

BREAD = "Bread|+00.27|+00.98|-00.62"
SLICE_1 = BREAD + "|BreadSliced_1"
SLICE_2 = BREAD + "|BreadSliced_2"


class ToastWorld:
    """A small kitchen that slices bread into AI2-THOR-named slices and toasts one."""

    def __init__(self) -> None:
        self.objects: dict[str, dict[str, Any]] = {
            "countertop_2": {"class": "CounterTop", "states": []},
            "knife_4": {"class": "Knife", "states": []},
            BREAD: {"class": "Bread", "states": ["clean"]},
            "toaster_7": {"class": "Toaster", "states": ["toggled_off"]},
        }
        self.where: dict[str, tuple[str, str]] = {
            "knife_4": ("on_top_of", "countertop_2"), BREAD: ("on_top_of", "countertop_2"),
            "toaster_7": ("on_top_of", "countertop_2")}
        self.held: str | None = None

    def observation(self) -> dict[str, Any]:
        objs = [{"id": k, "class": v["class"], "states": list(v["states"])} for k, v in self.objects.items()]
        triples = [[o, r, t] for o, (r, t) in self.where.items()]
        triples.append([self.held or "nothing", "inside", "robot_gripper"])
        return {"objects": objs, "triples": triples}

    def act(self, action: dict[str, Any]) -> tuple[dict[str, Any], bool]:
        name, args = action["name"], action["args"]
        if name == "pick_up" and self.held is None and args[0] in self.where:
            self.held = args[0]
            del self.where[args[0]]
        elif name in ("put_in", "put_on") and self.held == args[0]:
            rel = "inside" if self.objects[args[1]]["class"] == "Toaster" else "on_top_of"
            self.where[args[0]] = (rel, args[1])
            self.held = None
        elif name == "slice_obj" and self.held == "knife_4" and args[0] == BREAD:
            del self.objects[BREAD]                      # AI2-THOR: the loaf becomes slices
            del self.where[BREAD]
            for sid in (SLICE_1, SLICE_2):
                self.objects[sid] = {"class": "BreadSliced", "states": ["clean"]}
                self.where[sid] = ("on_top_of", "countertop_2")
        elif name == "toggle_on":
            self.objects[args[0]]["states"] = ["toggled_on"]
            for o, (_rel, t) in self.where.items():
                if t == args[0]:
                    self.objects[o]["states"] = ["clean", "cooked", "hot"]
        elif name == "toggle_off":
            self.objects[args[0]]["states"] = ["toggled_off"]
        elif name != "navigate_to_obj":
            return self.observation(), False
        return self.observation(), True


PLAN = ["navigate_to_obj(knife_4)", "pick_up(knife_4)", {"name": "navigate_to_obj", "args": [BREAD]},
        {"name": "slice_obj", "args": [BREAD]}, "put_on(knife_4, countertop_2)",
        "pick_up(breadsliced_1)", "navigate_to_obj(toaster_7)", "put_in(breadsliced_1, toaster_7)",
        "toggle_on(toaster_7)", "toggle_off(toaster_7)"]
SUCCESS = {"states": {"breadsliced_1": ["cooked"], "toaster_7": ["toggled_off"]},
           "triples": [["breadsliced_1", "inside", "toaster_7"]]}


def _task(plan: list[Any]) -> dict[str, Any]:
    return {"name": "Toast a slice", "plan": plan, "success": SUCCESS}


def test_a_product_named_before_it_is_made_is_bound_when_it_appears(post) -> None:  # type: ignore[no-untyped-def]
    world = ToastWorld()
    s = post("/v1/sessions", {"task": _task(PLAN), "observation": world.observation()})
    assert s["plan_check"]["failures"] == [], s["plan_check"]   # no PerceptionFailure
    action, verdicts = s["next_action"], []
    while action is not None and len(verdicts) < 15:
        act = {"name": action["name"], "args": action["args"]}
        obs, ok = world.act(act)
        v = post(f"/v1/sessions/{s['id']}/steps", {"action": act, "action_success": ok, "observation": obs})
        verdicts.append(v)
        assert v["status"] == "success", v["failures"]
        action = v["next_action"]
    slicing = verdicts[3]
    assert slicing["bindings"] == {"breadsliced_1": SLICE_1}
    assert {"name": "pick_up", "args": [SLICE_1]} in [
        {"name": a["name"], "args": a["args"]} for a in slicing["remaining_plan"]]
    assert all(v["bindings"] == {} for v in verdicts if v is not slicing)
    assert len(verdicts) == len(PLAN) and verdicts[-1]["done"]
    assert "cooked" in world.objects[SLICE_1]["states"]


def test_the_client_may_keep_using_the_plan_name_after_the_binding(post) -> None:  # type: ignore[no-untyped-def]
    world = ToastWorld()
    s = post("/v1/sessions", {"task": _task(PLAN), "observation": world.observation()})
    for raw in PLAN[:5]:
        act = raw if isinstance(raw, dict) else {"name": raw.split("(")[0],
                                                 "args": [x.strip() for x in raw[raw.index("(") + 1:-1].split(",")]}
        obs, ok = world.act(act)
        v = post(f"/v1/sessions/{s['id']}/steps", {"action": act, "action_success": ok, "observation": obs})
    # the robot says pick_up(breadsliced_1): the service reads it as the bound slice
    world.act({"name": "pick_up", "args": [SLICE_1]})
    v = post(f"/v1/sessions/{s['id']}/steps", {"action": "pick_up(breadsliced_1)",
                                               "observation": world.observation()})
    assert v["status"] == "success" and v["deviated"] is False, v


def test_a_product_that_no_step_makes_is_a_missing_step_not_a_perception_failure(post) -> None:  # type: ignore[no-untyped-def]
    world = ToastWorld()
    no_slice = [a for a in PLAN if not (isinstance(a, dict) and a["name"] == "slice_obj")]
    s = post("/v1/sessions", {"task": _task(no_slice), "observation": world.observation()})
    classes = [f["class"] for f in s["plan_check"]["failures"]]
    assert classes and "PerceptionFailure" not in classes, s["plan_check"]
    assert classes[0] in ("MissingStepFailure", "WrongStepFailure"), classes
    assert "breadsliced_1" in s["plan_check"]["failures"][0]["explanation"]


def test_dirty_food_that_cannot_be_washed_is_said_so(post) -> None:  # type: ignore[no-untyped-def]
    # a bread slice fell on the floor: it must not be served, and AI2-THOR's slices do not go
    # into a sink basin, so the recovery says why there is none
    obs = {"objects": [{"id": "breadsliced_3", "class": "BreadSliced", "states": ["dirty"]},
                       {"id": "plate_2", "class": "Plate", "states": ["clean"]},
                       {"id": "floor_1", "class": "Floor", "states": []},
                       {"id": "countertop_1", "class": "CounterTop", "states": []},
                       {"id": "sinkbasin_1", "class": "SinkBasin", "states": []},
                       {"id": "faucet_1", "class": "Faucet", "states": ["toggled_off"]}],
           "triples": [["breadsliced_3", "on_top_of", "floor_1"], ["plate_2", "on_top_of", "countertop_1"],
                       ["faucet_1", "near", "sinkbasin_1"], ["nothing", "inside", "robot_gripper"]]}
    task = {"name": "Serve the slice", "plan": ["navigate_to_obj(breadsliced_3)", "pick_up(breadsliced_3)",
                                                 "navigate_to_obj(plate_2)", "put_on(breadsliced_3, plate_2)"],
            "success": {"triples": [["breadsliced_3", "on_top_of", "plate_2"]]}}
    s = post("/v1/sessions", {"task": task, "observation": obs})
    pc = s["plan_check"]
    assert [f["class"] for f in pc["failures"]] == ["DirtyObjFailure"], pc
    assert not pc["adopted"] and "cannot be washed" in pc["recovery"]["reason"], pc["recovery"]


def test_dirty_food_that_cannot_be_washed_is_replaced_by_a_clean_one(post) -> None:  # type: ignore[no-untyped-def]
    # the same fallen slice, with a clean one on the counter: that one is served instead
    obs = {"objects": [{"id": "breadsliced_3", "class": "BreadSliced", "states": ["dirty"]},
                       {"id": "breadsliced_4", "class": "BreadSliced", "states": ["clean"]},
                       {"id": "plate_2", "class": "Plate", "states": ["clean"]},
                       {"id": "floor_1", "class": "Floor", "states": []},
                       {"id": "countertop_1", "class": "CounterTop", "states": []},
                       {"id": "sinkbasin_1", "class": "SinkBasin", "states": []},
                       {"id": "faucet_1", "class": "Faucet", "states": ["toggled_off"]}],
           "triples": [["breadsliced_3", "on_top_of", "floor_1"], ["breadsliced_4", "on_top_of", "countertop_1"],
                       ["plate_2", "on_top_of", "countertop_1"],
                       ["faucet_1", "near", "sinkbasin_1"], ["nothing", "inside", "robot_gripper"]]}
    task = {"name": "Serve the slice", "plan": ["navigate_to_obj(breadsliced_3)", "pick_up(breadsliced_3)",
                                                 "navigate_to_obj(plate_2)", "put_on(breadsliced_3, plate_2)"],
            "success": {"triples": [["breadsliced_3", "on_top_of", "plate_2"]]}}
    s = post("/v1/sessions", {"task": task, "observation": obs})
    pc = s["plan_check"]
    assert [f["class"] for f in pc["failures"]] == ["DirtyObjFailure"], pc
    assert pc["adopted"], pc["recovery"]
    plan = [a["text"] for a in s["plan"]]
    assert "put_on(breadsliced_4, plate_2)" in plan and not any("breadsliced_3" in a for a in plan), plan


def test_a_dirty_mug_is_washed_not_replaced(post) -> None:  # type: ignore[no-untyped-def]
    # a mug can be washed: a clean mug nearby does not replace the one the task names
    obs = {"objects": [{"id": "mug_1", "class": "Mug", "states": ["dirty", "empty"]},
                       {"id": "mug_2", "class": "Mug", "states": ["clean", "empty"]},
                       {"id": "countertop_1", "class": "CounterTop", "states": []},
                       {"id": "diningtable_1", "class": "DiningTable", "states": []},
                       {"id": "sinkbasin_1", "class": "SinkBasin", "states": []},
                       {"id": "faucet_1", "class": "Faucet", "states": ["toggled_off"]}],
           "triples": [["mug_1", "on_top_of", "countertop_1"], ["mug_2", "on_top_of", "countertop_1"],
                       ["faucet_1", "near", "sinkbasin_1"], ["nothing", "inside", "robot_gripper"]]}
    task = {"name": "Serve a clean mug", "plan": ["navigate_to_obj(mug_1)", "pick_up(mug_1)",
                                                   "navigate_to_obj(diningtable_1)", "put_on(mug_1, diningtable_1)"],
            "success": {"states": {"mug_1": ["clean"]}, "triples": [["mug_1", "on_top_of", "diningtable_1"]]}}
    s = post("/v1/sessions", {"task": task, "observation": obs})
    plan = [a["text"] for a in s["plan"]]
    assert not any("mug_2" in a for a in plan), plan


def test_a_running_microwave_is_switched_off_before_it_is_opened(post) -> None:  # type: ignore[no-untyped-def]
    # AI2-THOR keeps a running microwave shut: a plan that opens it while it runs needs toggle_off first
    obs = {"objects": [{"id": "microwave_1", "class": "Microwave", "states": ["closed", "toggled_on"]},
                       {"id": "potato_1", "class": "Potato", "states": ["clean"]},
                       {"id": "countertop_1", "class": "CounterTop", "states": []}],
           "triples": [["potato_1", "inside", "microwave_1"], ["microwave_1", "on_top_of", "countertop_1"],
                       ["nothing", "inside", "robot_gripper"]]}
    task = {"name": "Take the potato out", "plan": ["navigate_to_obj(microwave_1)", "open_obj(microwave_1)",
                                                     "pick_up(potato_1)", "put_on(potato_1, countertop_1)"],
            "success": {"triples": [["potato_1", "on_top_of", "countertop_1"]]}}
    s = post("/v1/sessions", {"task": task, "observation": obs})
    pc = s["plan_check"]
    assert pc["failures"] and "switched off" in pc["failures"][0]["explanation"], pc
    plan = [a["text"] for a in s["plan"]]
    assert pc["adopted"] and plan.index("toggle_off(microwave_1)") < plan.index("open_obj(microwave_1)"), plan


def test_another_vessel_carries_the_water_when_the_mug_broke(post) -> None:  # type: ignore[no-untyped-def]
    # the plan's mug lies broken; no other mug, but a cup in a closed cabinet can carry the water
    obs = {"objects": [{"id": "mug_1", "class": "Mug", "states": ["broken", "empty"]},
                       {"id": "cup_1", "class": "Cup", "states": ["clean", "empty"]},
                       {"id": "cabinet_1", "class": "Cabinet", "states": ["closed"]},
                       {"id": "houseplant_1", "class": "HousePlant", "states": ["empty"]},
                       {"id": "floor_1", "class": "Floor", "states": []},
                       {"id": "countertop_1", "class": "CounterTop", "states": []},
                       {"id": "sinkbasin_1", "class": "SinkBasin", "states": []},
                       {"id": "faucet_1", "class": "Faucet", "states": ["toggled_off"]}],
           "triples": [["mug_1", "on_top_of", "floor_1"], ["cup_1", "inside", "cabinet_1"],
                       ["houseplant_1", "on_top_of", "countertop_1"], ["faucet_1", "near", "sinkbasin_1"],
                       ["nothing", "inside", "robot_gripper"]]}
    task = {"name": "Water the plant", "plan": [
        "navigate_to_obj(mug_1)", "pick_up(mug_1)", "navigate_to_obj(sinkbasin_1)", "put_in(mug_1, sinkbasin_1)",
        "toggle_on(faucet_1)", "toggle_off(faucet_1)", "pick_up(mug_1)", "navigate_to_obj(houseplant_1)",
        "pour(mug_1, houseplant_1)"],
        "success": {"states": {"houseplant_1": ["filled_with_water"], "faucet_1": ["toggled_off"]}}}
    s = post("/v1/sessions", {"task": task, "observation": obs})
    pc = s["plan_check"]
    assert pc["failures"] and pc["adopted"], pc
    plan = [a["text"] for a in s["plan"]]
    assert "pour(cup_1, houseplant_1)" in plan and "open_obj(cabinet_1)" in plan, plan
