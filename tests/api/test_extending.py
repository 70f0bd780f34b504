"""docs/EXTENDING.md's worked examples: a lab's object class and recovery strategy, loaded
from examples/lab_ontology with RECOVER_ONTOLOGY_PATH, really used by the knowledge base."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import httpx
from fastapi.testclient import TestClient

from ux_support import running_server

REPO = Path(__file__).resolve().parents[2]
LAB = REPO / "examples" / "lab_ontology"
PLAN = ["navigate_to_obj(thermos_1)", "pick_up(thermos_1)", "navigate_to_obj(diningtable_2)",
        "put_on(thermos_1, diningtable_2)"]


def _scene(where: list[str] | None, held: str | None, cls: str = "Thermos") -> dict[str, Any]:
    objects = [{"id": "thermos_1", "class": cls, "states": ["empty"]},
               {"id": "countertop_5", "class": "CounterTop", "states": []},
               {"id": "diningtable_2", "class": "DiningTable", "states": []},
               {"id": "floor_9", "class": "Floor", "states": []}]
    triples = [["thermos_1", *where]] if where else []
    triples.append([held or "nothing", "inside", "robot_gripper"])
    return {"objects": objects, "triples": triples}


def _drop(c: TestClient | httpx.Client, cls: str = "Thermos") -> tuple[str, dict[str, Any]]:
    def post(path: str, body: dict[str, Any]) -> dict[str, Any]:
        r = c.post(path, json=body)
        assert r.status_code in (200, 201), r.text
        return r.json()

    s = post("/v1/sessions", {"task": {"name": "thermos to the table", "plan": PLAN, "success": {
        "triples": [["thermos_1", "on_top_of", "diningtable_2"]]}},
        "observation": _scene(["on_top_of", "countertop_5"], None, cls)})
    assert not s["plan_check"]["failures"]
    post(f"/v1/sessions/{s['id']}/steps", {
        "action": PLAN[0], "observation": _scene(["on_top_of", "countertop_5"], None, cls)})
    post(f"/v1/sessions/{s['id']}/steps", {"action": PLAN[1],
                                          "observation": _scene(None, "thermos_1", cls)})
    v = post(f"/v1/sessions/{s['id']}/steps", {
        "action": PLAN[2], "sound": "ObjectDropSound",
        "observation": _scene(["on_top_of", "floor_9"], None, cls)})
    return s["id"], v


def test_the_doc_shows_the_file_it_tests() -> None:
    doc = (REPO / "docs" / "EXTENDING.md").read_text()
    block = re.search(r"```turtle\n(.*?)```", doc, re.S)
    assert block and block.group(1) == (LAB / "lab.ttl").read_text()


def test_lab_class_and_strategy(tmp_path: Path) -> None:
    # its own server: one process holds one Prolog engine, with one ontology
    with running_server(tmp_path, RECOVER_ONTOLOGY_PATH=str(LAB),
                        XDG_CACHE_HOME=str(tmp_path / "cache")) as (url, _log), \
            httpx.Client(base_url=url, timeout=30) as c:
        info = c.get("/v1/ontology/classes/Thermos").json()
        assert {"Pickupable", "Fillable", "Receptacle"} <= set(info["properties"])
        assert info["materials"] == ["Metal"] and "Container" in info["ancestors"]
        sid, v = _drop(c)
        assert [f["class"] for f in v["failures"]] == ["DroppingObjFailure"]
        rec = v["recovery"]
        assert rec["strategy"] == "RegripOnCounter" and rec["validated"]
        # minimal: the regrip on the counter changes nothing the action model sees
        assert [a["text"] for a in rec["plan"]] == [
            "navigate_to_obj(thermos_1)", "pick_up(thermos_1)",
            "navigate_to_obj(diningtable_2)", "put_on(thermos_1, diningtable_2)"]
        # follow the recovery to the end
        states = {"navigate_to_obj(thermos_1)": (["on_top_of", "floor_9"], None),
                  "pick_up(thermos_1)": (None, "thermos_1"),
                  "navigate_to_obj(countertop_5)": (None, "thermos_1"),
                  "put_on(thermos_1, countertop_5)": (["on_top_of", "countertop_5"], None),
                  "navigate_to_obj(diningtable_2)": (None, "thermos_1"),
                  "put_on(thermos_1, diningtable_2)": (["on_top_of", "diningtable_2"], None)}
        last = v
        for a in rec["plan"]:
            where, held = states[a["text"]]
            r = c.post(f"/v1/sessions/{sid}/steps", json={"action": a["text"],
                                                         "observation": _scene(where, held)})
            last = r.json()
            assert last["status"] == "success", last
        assert last["done"]


def test_without_the_lab_file_the_shipped_strategy_answers(client: TestClient) -> None:
    assert client.get("/v1/ontology/classes/Thermos").status_code == 404
    _, v = _drop(client, cls="Pot")  # a metal pot, which OntoThor knows
    assert v["recovery"]["strategy"] == "PickUpDroppedObject"


# ---------------------------------------------------------------------------- section 4
ANCHOR = "%! event_failure(+Ev, -Failure) is nondet.\n"


def _copy_repo(dest: Path) -> Path:
    import shutil

    for part in ("service", "clients", "prolog", "ontology_ttl"):
        shutil.copytree(REPO / part, dest / part,
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return dest


def _mug_scene(states: list[str], held: bool, where: str | None = None) -> dict[str, Any]:
    triples = [["mug_7", "inside", "robot_gripper"]] if held else \
        [["mug_7", "on_top_of", where or "countertop_6"], ["nothing", "inside", "robot_gripper"]]
    return {"objects": [{"id": "mug_7", "class": "Mug", "states": states},
                        {"id": "countertop_6", "class": "CounterTop", "states": []},
                        {"id": "diningtable_8", "class": "DiningTable", "states": []}],
            "triples": triples}


def _carry_and_spill(url: str) -> dict[str, Any]:
    plan = ["navigate_to_obj(mug_7)", "pick_up(mug_7)", "navigate_to_obj(diningtable_8)",
            "put_on(mug_7, diningtable_8)"]
    full = ["clean", "filled_with_water"]
    with httpx.Client(base_url=url, timeout=30) as c:
        s = c.post("/v1/sessions", json={"task": {"name": "serve water", "plan": plan},
                                         "observation": _mug_scene(full, False)}).json()
        for action, obs in [(plan[0], _mug_scene(full, False)), (plan[1], _mug_scene(full, True))]:
            assert c.post(f"/v1/sessions/{s['id']}/steps",
                          json={"action": action, "observation": obs}).status_code == 200
        r = c.post(f"/v1/sessions/{s['id']}/steps",
                   json={"action": plan[2], "observation": _mug_scene(["clean", "empty"], True)})
        assert r.status_code == 200, r.text
        return r.json()


def test_the_failure_rule_of_section_4(tmp_path: Path) -> None:
    doc = (REPO / "docs" / "EXTENDING.md").read_text()
    section = doc[doc.index("## 4. A failure rule"):]
    ttl = re.search(r"```turtle\n(.*?)```", section, re.S).group(1)
    rule = re.search(r"```prolog\n(.*?)```", section, re.S).group(1)
    assert ttl in (REPO / "examples" / "lab_rule" / "spill.ttl").read_text()
    lab = str(REPO / "examples" / "lab_rule")

    copy = _copy_repo(tmp_path / "repo")
    rules = copy / "prolog" / "failure_rules.pl"
    text = rules.read_text()
    assert ANCHOR in text
    rules.write_text(text.replace(ANCHOR, ANCHOR + "\n" + rule + "\n", 1))
    (tmp_path / "with").mkdir()
    with running_server(tmp_path / "with", copy, RECOVER_ONTOLOGY_PATH=lab,
                        XDG_CACHE_HOME=str(tmp_path / "cache")) as (url, log):
        v = _carry_and_spill(url)
    classes = [f["class"] for f in v["failures"]]
    assert "SpilledWhileCarryingFailure" in classes, (classes, log.read_text()[-2000:])
    f = next(f for f in v["failures"] if f["class"] == "SpilledWhileCarryingFailure")
    assert f["categories"] == ["AgentFailure"] and f["step"] == 3
    assert f["explanation"].startswith(
        "The robot carried mug_7 full of water into navigate_to_obj(diningtable_8)")
    assert {"event": f["evidence"][0]["event"], "state": ["mug_7", "filled_with_water"]} \
        == f["evidence"][0]

    # the same episode on the shipped rules (and the same class file): not this failure
    (tmp_path / "without").mkdir()
    with running_server(tmp_path / "without", RECOVER_ONTOLOGY_PATH=lab,
                        XDG_CACHE_HOME=str(tmp_path / "cache")) as (url, _log):
        v = _carry_and_spill(url)
    assert "SpilledWhileCarryingFailure" not in [f["class"] for f in v["failures"]]


# ---------------------------------------------------------------------------- section 3
_WHERE = re.compile(r"^(?:#|%) in (\S+), after: (.*)$")


def apply_blocks(section: str, root: Path) -> int:
    """Insert every fenced block of ``section`` whose first line says ``in FILE, after: LINE``
    right after that line of ``root/FILE``; returns how many were applied."""
    n = 0
    for block in re.findall(r"```\w+\n(.*?)```", section, re.S):
        first, _, body = block.partition("\n")
        m = _WHERE.match(first)
        if not m:
            continue
        path, anchor = root / m.group(1), m.group(2)
        lines = path.read_text().split("\n")
        at = [i for i, line in enumerate(lines) if line == anchor]
        assert len(at) == 1, f"{m.group(1)}: the line {anchor!r} occurs {len(at)} times"
        lines[at[0] + 1:at[0] + 1] = body.rstrip("\n").split("\n")
        path.write_text("\n".join(lines))
        n += 1
    return n


def _plate(states: list[str]) -> dict[str, Any]:
    return {"objects": [{"id": "plate_2", "class": "Plate", "states": states},
                        {"id": "countertop_3", "class": "CounterTop", "states": []}],
            "triples": [["plate_2", "on_top_of", "countertop_3"], ["nothing", "inside", "robot_gripper"]]}


def test_the_action_of_section_3(tmp_path: Path) -> None:
    doc = (REPO / "docs" / "EXTENDING.md").read_text()
    section = doc[doc.index("## 3. An action"):doc.index("## 4. A failure rule")]
    copy = _copy_repo(tmp_path / "repo")
    assert apply_blocks(section, copy) == 7
    plan = ["navigate_to_obj(plate_2)", "wipe_obj(plate_2)"]
    (tmp_path / "with").mkdir()
    with running_server(tmp_path / "with", copy, XDG_CACHE_HOME=str(tmp_path / "cache")) \
            as (url, _log), httpx.Client(base_url=url, timeout=30) as c:
        actions = {a["name"]: a for a in c.get("/v1/ontology/actions").json()["actions"]}
        wipe = actions["wipe_obj"]
        assert wipe["signature"] == "wipe_obj(O)" and wipe["kind"] == "ActionWithoutHeldObject"
        assert wipe["preconditions"] == ["the robot is near O", "O can get dirty", "O is dirty"]
        # a clean plate: the plan check says why the wipe cannot run
        s = c.post("/v1/sessions", json={"task": {"name": "wipe", "plan": plan},
                                         "observation": _plate(["clean"])}).json()
        texts = [f["explanation"] for f in s["plan_check"]["failures"]]
        assert any("plate_2 is not dirty: there is nothing to wipe" in t for t in texts), s
        # a dirty plate: the plan is sound, and wiping it is a successful step
        s = c.post("/v1/sessions", json={"task": {"name": "wipe", "plan": plan, "success": {
            "states": {"plate_2": ["clean"]}}}, "observation": _plate(["dirty"])}).json()
        assert not s["plan_check"]["failures"], s["plan_check"]
        sid = s["id"]
        c.post(f"/v1/sessions/{sid}/steps", json={"action": plan[0], "observation": _plate(["dirty"])})
        v = c.post(f"/v1/sessions/{sid}/steps",
                   json={"action": plan[1], "observation": _plate(["clean"])}).json()
        assert v["status"] == "success" and v["done"], v
    # the unchanged repository refuses the action
    (tmp_path / "without").mkdir()
    with running_server(tmp_path / "without") as (url, _log), \
            httpx.Client(base_url=url, timeout=30) as c:
        r = c.post("/v1/sessions", json={"task": {"name": "wipe", "plan": plan}})
        assert r.status_code == 422 and "wipe_obj" in r.text
