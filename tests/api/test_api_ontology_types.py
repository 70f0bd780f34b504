"""Every iTHOR object type through the HTTP app, and a lab's own class (RECOVER_ONTOLOGY_PATH).

* ``GET /v1/ontology/classes/{name}`` answers 200 for all 125 types of
  ``ontology_ttl/data/ithor_object_types.csv`` with the table's properties (the deliberate
  differences of ``ontothor_differences.csv`` excepted), and sessions accept living-room
  objects that issue #9 saw refused.
* An unknown class is a 422 with did-you-mean suggestions and a message saying how to add one.
* A lab's extra Turtle file defining ``Thermos`` (a Fillable Container) works end to end in a
  real ``recover serve`` process: a session whose observation has a thermos, a pour into it,
  no failure.  A separate process because SWI-Prolog is embedded once per process and the
  extra file changes what it loads.
"""

from __future__ import annotations

import csv
from typing import Any

import httpx
import pytest
from fastapi.testclient import TestClient

from api_support import REPO, Server

DATA = REPO / "ontology_ttl" / "data"
COLUMNS = {
    "pickupable": "Pickupable", "receptacle": "Receptacle", "openable": "Openable",
    "toggleable": "Toggleable", "sliceable": "Sliceable", "breakable": "Breakable",
    "dirtyable": "Dirtyable", "fillable": "Fillable", "can_be_used_up": "CanBeUsedUp",
    "cookable": "Cookable", "moveable": "Moveable",
}


def _rows(name: str) -> list[dict[str, str]]:
    with (DATA / name).open(encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(line for line in handle if not line.startswith("#")))


ROWS = _rows("ithor_object_types.csv")
DIFFERENCES = {(r["object_type"], r["property"]) for r in _rows("ontothor_differences.csv")}


def test_the_data_file_is_the_125_types() -> None:
    assert len({r["object_type"] for r in ROWS}) == len(ROWS) == 125


def test_every_ithor_type_is_a_class_with_the_tables_properties(client: TestClient) -> None:
    problems: list[str] = []
    for row in ROWS:
        name = row["object_type"]
        r = client.get(f"/v1/ontology/classes/{name}")
        if r.status_code != 200:
            problems.append(f"{name}: {r.status_code}")
            continue
        info = r.json()
        props = set(info["properties"])
        for column, prop in COLUMNS.items():
            if (name, prop) in DIFFERENCES:
                continue
            if (row[column] == "1") != (prop in props):
                problems.append(f"{name}.{prop}: table {row[column]}, service {sorted(props)}")
        if "PhysicalObject" not in info["ancestors"]:
            problems.append(f"{name}: not a PhysicalObject")
        if row["salient_material"] and info["materials"] != [row["salient_material"]]:
            problems.append(f"{name}: materials {info['materials']}")
        if not info["comment"]:
            problems.append(f"{name}: no comment")
    assert not problems, "\n".join(problems)


def test_house_plant_is_watered_by_filling_it(client: TestClient) -> None:
    props = client.get("/v1/ontology/classes/HousePlant").json()["properties"]
    assert "Waterable" in props and "Fillable" in props


def _living_room() -> dict[str, Any]:
    objects = [
        {"id": "sofa_1", "class": "Sofa", "states": []},
        {"id": "tvstand_1", "class": "TVStand", "states": []},
        {"id": "television_1", "class": "Television", "states": ["toggled_off"]},
        {"id": "laptop_1", "class": "Laptop", "states": ["closed", "toggled_off"]},
        {"id": "remote_1", "class": "RemoteControl", "states": []},
        {"id": "floorlamp_1", "class": "FloorLamp", "states": ["toggled_on"]},
        {"id": "pillow_1", "class": "Pillow", "states": []},
        {"id": "phone_1", "class": "CellPhone", "states": ["toggled_off"]},
        {"id": "floor_1", "class": "Floor", "states": []},
    ]
    triples = [["remote_1", "on_top_of", "sofa_1"], ["television_1", "on_top_of", "tvstand_1"],
               ["pillow_1", "on_top_of", "sofa_1"], ["phone_1", "on_top_of", "tvstand_1"],
               ["laptop_1", "on_top_of", "sofa_1"], ["nothing", "inside", "robot_gripper"]]
    return {"objects": objects, "triples": triples}


def test_living_room_objects_are_accepted(client: TestClient) -> None:
    """Issue #9: these classes were refused with 422."""
    task = {"name": "Remote to the TV stand", "goal": "The remote control is on the TV stand.",
            "success": {"triples": [["remote_1", "on_top_of", "tvstand_1"]]},
            "plan": ["navigate_to_obj(remote_1)", "pick_up(remote_1)",
                     "navigate_to_obj(tvstand_1)", "put_on(remote_1, tvstand_1)"]}
    r = client.post("/v1/sessions", json={"task": task, "observation": _living_room()})
    assert r.status_code == 201, r.text


def test_an_unknown_class_is_a_422_that_says_how_to_add_one(client: TestClient) -> None:
    obs = _living_room()
    obs["objects"][0]["class"] = "Sofaa"
    task = {"name": "t", "goal": "g", "success": {"triples": []}, "plan": []}
    r = client.post("/v1/sessions", json={"task": task, "observation": obs})
    assert r.status_code == 422, r.text
    error = r.json()["error"]
    assert error["code"] == "unknown_vocabulary"
    assert "Sofa" in error["details"]["did_you_mean"]
    assert "RECOVER_ONTOLOGY_PATH" in error["message"] and "Turtle" in error["message"]
    assert "did you mean 'Sofa'" in error["message"]
    assert "RECOVER_ONTOLOGY_PATH" in error["details"]["how_to_add"]


# ------------------------------------------------------------------------------------------
# A lab's own class, in a real server process.

THERMOS_TTL = """\
@prefix ot:   <http://recover.dev/ontothor#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .

ot:Thermos a owl:Class ;
    rdfs:subClassOf ot:Container ;
    ot:hasProperty ot:Fillable ;
    ot:hasMaterial ot:Metal ;
    rdfs:comment "Our lab's vacuum flask: a pickupable, fillable container that does not break." .
"""


def _thermos_scene(poured: bool) -> dict[str, Any]:
    return {
        "objects": [
            {"id": "jug_7", "class": "Cup", "states": ["clean", "empty" if poured else "filled_with_water"]},
            {"id": "flask_3", "class": "Thermos", "states": ["filled_with_water" if poured else "empty"]},
            {"id": "bench_2", "class": "CounterTop", "states": []},
            {"id": "floor_1", "class": "Floor", "states": []},
        ],
        "triples": [["flask_3", "on_top_of", "bench_2"], ["jug_7", "inside", "robot_gripper"]],
    }


@pytest.fixture(scope="module")
def lab_server(tmp_path_factory: pytest.TempPathFactory) -> Any:
    tmp = tmp_path_factory.mktemp("lab")
    (tmp / "lab_ttl").mkdir()
    (tmp / "lab_ttl" / "thermos.ttl").write_text(THERMOS_TTL, encoding="utf-8")
    cache = tmp / "cache"
    with Server(tmp / "recover.db", RECOVER_ONTOLOGY_PATH=str(tmp / "lab_ttl"),
                XDG_CACHE_HOME=str(cache)) as server:
        yield server, cache


def test_a_labs_thermos_works_in_a_real_session(lab_server: Any) -> None:
    server, cache = lab_server
    task = {"name": "Fill the flask", "goal": "The thermos holds water.",
            "success": {"states": {"flask_3": ["filled_with_water"]}},
            "plan": ["navigate_to_obj(flask_3)", "pour(jug_7, flask_3)"]}
    with httpx.Client(base_url=server.url, timeout=60) as http:
        info = http.get("/v1/ontology/classes/Thermos")
        assert info.status_code == 200, info.text
        assert {"Fillable", "Pickupable"} <= set(info.json()["properties"])
        session = http.post("/v1/sessions", json={"task": task, "observation": _thermos_scene(False)})
        assert session.status_code == 201, session.text
        body = session.json()
        assert body["next_action"]["name"] == "navigate_to_obj", body
        step = http.post(f"/v1/sessions/{body['id']}/steps", json={
            "action": {"name": "navigate_to_obj", "args": ["flask_3"]}, "action_success": True,
            "observation": _thermos_scene(False)})
        assert step.status_code == 200 and step.json()["failures"] == [], step.text
        assert step.json()["next_action"]["name"] == "pour", step.text
        step = http.post(f"/v1/sessions/{body['id']}/steps", json={
            "action": {"name": "pour", "args": ["jug_7", "flask_3"]}, "action_success": True,
            "observation": _thermos_scene(True)})
        assert step.status_code == 200, step.text
        verdict = step.json()
        assert verdict["failures"] == [], verdict
        assert verdict["done"] is True, verdict
        # A near miss of the lab's class is suggested like any other.
        bad = _thermos_scene(False)
        bad["objects"][1]["class"] = "Thermoss"
        r = http.post("/v1/sessions", json={"task": task, "observation": bad})
        assert r.status_code == 422 and "Thermos" in r.json()["error"]["details"]["did_you_mean"]
    compiled = list(cache.rglob("ontothor.pl"))
    assert len(compiled) == 1, "the extra ontology is compiled into the cache directory"
    text = compiled[0].read_text(encoding="utf-8")
    assert "ot('Thermos', type, 'owl:Class')." in text
    repo_file = (REPO / "prolog" / "generated" / "ontothor.pl").read_text(encoding="utf-8")
    assert "Thermos" not in repo_file, "the repository's compiled ontology must not change"
