"""A state and a relation added in Turtle reach validation and the vocabulary endpoints with
no code change: the names are read once from the knowledge base, which derives them from the
compiled ontology (OntoThor plus RECOVER_ONTOLOGY_PATH)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import httpx
import pytest

from ux_support import running_server

LAB_TTL = """@prefix ot: <http://recover.dev/ontothor#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .

ot:WetnessState a owl:Class ;
    rdfs:subClassOf ot:State ;
    rdfs:comment "Whether an object is wet (a lab's state group)." .

ot:Wet a ot:WetnessState ; ot:stateName "wet" ;
    rdfs:comment "The object is wet (it was just washed)." .

ot:FilledWithMilk a ot:FillState ; ot:stateName "filled_with_milk" ;
    rdfs:comment "The fillable object holds milk (a lab's fill state)." .

ot:Beside a ot:SpatialRelation ; ot:relationName "beside" ;
    rdfs:comment "The subject stands beside the object, touching it (a lab's relation)." .
"""


def _scene(states: list[str], relation: str) -> dict[str, Any]:
    return {"objects": [{"id": "mug_1", "class": "Mug", "states": ["clean", "empty", *states]},
                        {"id": "countertop_1", "class": "CounterTop", "states": []},
                        {"id": "bowl_1", "class": "Bowl", "states": []}],
            "triples": [["mug_1", "on_top_of", "countertop_1"],
                        ["bowl_1", "on_top_of", "countertop_1"],
                        ["mug_1", relation, "bowl_1"]]}


@pytest.fixture(scope="module")
def lab(tmp_path_factory: pytest.TempPathFactory) -> Iterator[httpx.Client]:
    tmp = tmp_path_factory.mktemp("vocab_lab")
    (tmp / "lab_ttl").mkdir()
    (tmp / "lab_ttl" / "wet.ttl").write_text(LAB_TTL, encoding="utf-8")
    with running_server(tmp, RECOVER_ONTOLOGY_PATH=str(tmp / "lab_ttl"),
                        XDG_CACHE_HOME=str(tmp / "cache")) as (url, _log), \
            httpx.Client(base_url=url, timeout=60) as c:
        yield c


def test_the_labs_state_and_relation_are_listed(lab: httpx.Client) -> None:
    states = {s["name"]: s for s in lab.get("/v1/ontology/states").json()["states"]}
    assert states["wet"]["group"] == "WetnessState"
    assert states["wet"]["description"].startswith("The object is wet")
    assert "filled_with_water" in states  # OntoThor's stay
    rels = {r["name"] for r in lab.get("/v1/ontology/relations").json()["relations"]}
    assert {"beside", "inside", "on_top_of"} <= rels


def test_the_labs_state_and_relation_pass_validation(lab: httpx.Client) -> None:
    task = {"name": "mug", "plan": ["navigate_to_obj(mug_1)", "pick_up(mug_1)"]}
    r = lab.post("/v1/sessions", json={"task": task, "observation": _scene(["wet"], "beside")})
    assert r.status_code == 201, r.text
    # names outside the (extended) vocabulary are still refused, and the lab's are offered
    bad = lab.post("/v1/sessions", json={"task": task, "observation": _scene(["soggy"], "beside")})
    assert bad.status_code == 422, bad.text
    assert "wet" in bad.json()["error"]["details"]["accepted"]
    bad = lab.post("/v1/sessions", json={"task": task, "observation": _scene([], "besides")})
    assert bad.status_code == 422, bad.text
    assert "beside" in bad.json()["error"]["details"]["did_you_mean"]


def test_a_labs_fill_state_excludes_the_other_fill_states(lab: httpx.Client) -> None:
    """The state groups come from the ontology too: milk is a FillState, so a mug cannot be
    empty and full of milk at once."""
    task = {"name": "mug", "plan": ["navigate_to_obj(mug_1)"]}
    scene = _scene([], "near")
    scene["objects"][0]["states"] = ["clean", "filled_with_milk"]
    assert lab.post("/v1/sessions", json={"task": task, "observation": scene}).status_code == 201
    scene["objects"][0]["states"] = ["clean", "empty", "filled_with_milk"]
    r = lab.post("/v1/sessions", json={"task": task, "observation": scene})
    assert r.status_code == 422, r.text
    assert r.json()["error"]["details"]["states"] == ["empty", "filled_with_milk"]


def test_without_the_lab_file_the_names_are_refused(client: Any) -> None:
    """The same requests against plain OntoThor (the shared test app): the test can fail."""
    task = {"name": "mug", "plan": ["navigate_to_obj(mug_1)"]}
    r = client.post("/v1/sessions", json={"task": task, "observation": _scene(["wet"], "near")})
    assert r.status_code == 422 and r.json()["error"]["details"]["value"] == "wet", r.text
    r = client.post("/v1/sessions", json={"task": task, "observation": _scene([], "beside")})
    assert r.status_code == 422 and r.json()["error"]["details"]["value"] == "beside", r.text
