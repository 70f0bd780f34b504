"""The paper's 12 tasks: the counts of Table 1, and every plan completes its task when run clean."""

from __future__ import annotations

import json
import time

import pytest

from kitchen_helpers import obj
from recover_client.kitchen import EmbeddedKitchen, class_of, parse_action
from recover_client.tasks import TASK_IDS, all_tasks, load_task

#: The paper's Table 1: (name, steps, objects).
TABLE_1 = {
    "T1": ("Serve wine", 8, 2), "T2": ("Make coffee", 9, 2), "T3": ("Boil water in a pot", 10, 2),
    "T4": ("Fry egg in a pan", 11, 2), "T5": ("Toast bread", 12, 3),
    "T6": ("Warm water (in microwave)", 16, 3), "T7": ("Cook potato slice (in microwave)", 20, 3),
    "T8": ("Simple salad", 26, 4), "T9": ("Clean/order kitchen", 28, 7),
    "T10": ("Vegetarian sandwich", 30, 5), "T11": ("Cook egg and potato slice", 32, 7),
    "T12": ("Complex salad", 33, 7),
}


@pytest.mark.parametrize("tid", TASK_IDS)
def test_task_matches_the_papers_table_1(tid):
    t = load_task(tid)
    name, steps, objects = TABLE_1[tid]
    assert t["id"] == tid and t["name"] == name
    assert len(t["plan"]) == steps, f"{tid} has {len(t['plan'])} steps, the paper {steps}"
    assert len(t["objects"]) == objects, f"{tid} lists {len(t['objects'])} objects, the paper {objects}"
    assert t["category"] == ("easy" if int(tid[1:]) <= 7 else "complex")
    ids = {o["id"] for o in t["scene"]["objects"]}
    assert set(t["objects"]) <= ids, "every task object is in the scene"


@pytest.mark.parametrize("tid", TASK_IDS)
def test_plan_runs_clean_to_success(tid):
    t = load_task(tid)
    k = EmbeddedKitchen()
    k.reset(t)
    assert not k.check_success(t["success"]), "the goal must not hold before the robot acts"
    for i, a in enumerate(t["plan"], 1):
        r = k.step(a)
        assert r.success, f"{tid} step {i} {a}: {r.error_message}"
    report = k.success_report(t["success"])
    assert report.success, f"{tid}: {report.unmet}"
    assert report.assignment == {}, "a clean run uses the very objects the task names"


@pytest.mark.parametrize("tid", TASK_IDS)
def test_plan_switches_off_what_it_switches_on(tid):
    t = load_task(tid)
    k = EmbeddedKitchen()
    k.reset(t)
    for a in t["plan"]:
        k.step(a)
    for o in k.metadata()["objects"]:
        if o["toggleable"]:
            assert not o["isToggled"], f"{tid} leaves {o['objectId']} on"
    opened = [parse_action(a).args[0] for a in t["plan"] if a.startswith("open_obj(")]
    still_open = [o for o in opened if obj(k, o)["isOpen"]]
    if still_open:
        assert "notes" in t and "open" in t["notes"], f"{tid} leaves {still_open} open without saying why"


@pytest.mark.parametrize("tid", TASK_IDS)
def test_clean_run_shows_no_blocking_and_no_hazard(tid):
    """A clean run must give the detector nothing to report."""
    from recover.scene_graph import observation_from_thor

    t = load_task(tid)
    k = EmbeddedKitchen()
    k.reset(t)
    for a in t["plan"]:
        r = k.step(a)
        obs = observation_from_thor(r.metadata)
        assert not [tr for tr in obs["triples"] if tr[1] == "blocking"], f"{tid} {a}"
        broken = [o["id"] for o in obs["objects"] if "broken" in o["states"]]
        assert not broken


def test_vegetarian_sandwich_serves_a_vegetarian():
    assert load_task("T10")["humans"] == [{"id": "human_1", "classes": ["Vegetarian"]}]


def test_spares_for_recovery_exist():
    """Where the failure grid breaks or dirties a vessel, a same-class replacement is around."""
    needs = {"T2": "Mug", "T4": "Egg", "T6": "Cup", "T7": "Plate", "T8": "Bowl", "T10": "Plate",
             "T11": "Egg", "T12": "Bowl", "T1": "Cup"}
    for tid, t in needs.items():
        types = [o["type"] for o in load_task(tid)["scene"]["objects"]]
        assert types.count(t) >= 2, f"{tid} has no spare {t}"


def test_every_scene_has_a_floor_faucet_near_sink_and_garbage():
    for t in all_tasks():
        types = {o["type"] for o in t["scene"]["objects"]}
        assert {"Floor", "SinkBasin", "Faucet", "GarbageCan"} <= types, t["id"]


def test_state_words_in_scenes_match_the_object_classes():
    for t in all_tasks():
        for o in t["scene"]["objects"]:
            c = class_of(o["type"])
            for s in o.get("states", []):
                if s in ("clean", "dirty"):
                    assert c.dirtyable, (t["id"], o["id"], s)
                if s == "empty" or s.startswith("filled_with_"):
                    assert c.fillable, (t["id"], o["id"], s)
                if s in ("open", "closed"):
                    assert c.openable, (t["id"], o["id"], s)


def test_load_task_accepts_a_path_and_returns_fresh_copies(tmp_path):
    t = load_task("t2")
    t["plan"].clear()
    assert load_task("T2")["plan"], "load_task hands out copies"
    p = tmp_path / "mine.json"
    p.write_text(json.dumps(load_task("T1")))
    assert load_task(p)["id"] == "T1"
    with pytest.raises(FileNotFoundError):
        load_task("T13")
    assert [t["id"] for t in all_tasks()] == list(TASK_IDS)


def test_the_longest_task_runs_well_under_a_second():
    t = load_task("T12")
    k = EmbeddedKitchen()
    t0 = time.perf_counter()
    k.reset(t)
    for a in t["plan"]:
        k.step(a)
    assert k.check_success(t["success"])
    assert time.perf_counter() - t0 < 0.5
