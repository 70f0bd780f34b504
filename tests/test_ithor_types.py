"""OntoThor against AI2-THOR's own facts: every iTHOR object type, every property column.

``ontology_ttl/data/ithor_object_types.csv`` is a transcription of AI2-THOR's "Object Types"
table and of the placement restrictions in its ``SimObjType.cs``; the Turtle is what the
service reasons with.  These tests read both and check, for every one of the 125 types and
every property column, that the class in the Turtle has the property exactly when the table
says so (inheritance down ``rdfs:subClassOf`` and ``ot:lacksProperty`` taken into account),
and that every compatible receptacle of the table is listed.  Where OntoThor differs on
purpose, ``ontology_ttl/data/ontothor_differences.csv`` says so with a reason, and an entry
there that no longer describes a real difference fails too (so the list cannot rot).

The comparison itself (:func:`disagreements`) is tested on small, deliberately wrong graphs,
so a regression that made it accept anything would be caught.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import pytest
from rdflib import Graph, URIRef
from rdflib.namespace import RDF, RDFS

from recover.compiler import OT, _load, source_files

REPO = Path(__file__).resolve().parents[1]
TTL_DIR = REPO / "ontology_ttl"
DATA = TTL_DIR / "data" / "ithor_object_types.csv"
DIFFERENCES = TTL_DIR / "data" / "ontothor_differences.csv"

#: Column of the data file -> the OntoThor physical property it stands for.
PROPERTY_COLUMNS: dict[str, str] = {
    "pickupable": "Pickupable",
    "receptacle": "Receptacle",
    "openable": "Openable",
    "toggleable": "Toggleable",
    "sliceable": "Sliceable",
    "breakable": "Breakable",
    "dirtyable": "Dirtyable",
    "fillable": "Fillable",
    "can_be_used_up": "CanBeUsedUp",
    "cookable": "Cookable",
    "moveable": "Moveable",
}


def read_rows(path: Path) -> list[dict[str, str]]:
    """The CSV rows of a data file, skipping its ``#`` comment lines."""
    with path.open(encoding="utf-8", newline="") as handle:
        lines = [line for line in handle if not line.startswith("#")]
    return list(csv.DictReader(lines))


@dataclass(frozen=True)
class Row:
    """One object type as the data file states it."""

    name: str
    properties: frozenset[str]
    material: str
    receptacles: tuple[str, ...]


def parse_rows(rows: Iterable[Mapping[str, str]]) -> list[Row]:
    out: list[Row] = []
    for row in rows:
        props = frozenset(p for col, p in PROPERTY_COLUMNS.items() if row[col].strip() == "1")
        out.append(Row(row["object_type"], props, row["salient_material"].strip(),
                       tuple(row["compatible_receptacles"].split())))
    return out


class Ontology:
    """Class-level reading of an OntoThor graph, with the same inheritance as ontology.pl."""

    def __init__(self, graph: Graph) -> None:
        self.graph = graph
        self.parents: dict[str, set[str]] = defaultdict(set)
        for child, parent in graph.subject_objects(RDFS.subClassOf):
            c, p = _local(child), _local(parent)
            if c and p:
                self.parents[c].add(p)
        self.classes = {_local(c) for c in graph.subjects(RDF.type, URIRef("http://www.w3.org/2002/07/owl#Class"))}

    def lineage(self, cls: str) -> list[str]:
        """``cls`` and all its superclasses."""
        seen: list[str] = []
        stack = [cls]
        while stack:
            node = stack.pop()
            if node not in seen:
                seen.append(node)
                stack.extend(sorted(self.parents.get(node, ())))
        return seen

    def _values(self, cls: str, prop: str) -> set[str]:
        return {_local(o) for o in self.graph.objects(URIRef(OT + cls), URIRef(OT + prop))} - {""}

    def properties(self, cls: str) -> set[str]:
        """What ``class_property/2`` answers: inherited hasProperty minus inherited lacksProperty."""
        line = self.lineage(cls)
        has = set().union(*(self._values(c, "hasProperty") for c in line))
        lacks = set().union(*(self._values(c, "lacksProperty") for c in line))
        return has - lacks

    def materials(self, cls: str) -> set[str]:
        return set().union(*(self._values(c, "hasMaterial") for c in self.lineage(cls)))

    def receptacles(self, cls: str) -> set[str]:
        return set().union(*(self._values(c, "canBePlacedIn") for c in self.lineage(cls)))


def _local(node: object) -> str:
    text = str(node)
    return text[len(OT):] if text.startswith(OT) else ""


def disagreements(rows: Iterable[Row], onto: Ontology,
                  allowed: Mapping[tuple[str, str], str] = {}) -> list[str]:
    """Every way the ontology disagrees with the rows, except the allowed (type, property) pairs.

    Also reports allowed pairs that are not (or no longer) a difference.
    """
    problems: list[str] = []
    used: set[tuple[str, str]] = set()
    for row in rows:
        if row.name not in onto.classes:
            problems.append(f"{row.name}: no such class in the Turtle")
            continue
        if "PhysicalObject" not in onto.lineage(row.name):
            problems.append(f"{row.name}: not a subclass of PhysicalObject")
        have = onto.properties(row.name)
        for prop in PROPERTY_COLUMNS.values():
            table, ours = prop in row.properties, prop in have
            if table == ours:
                if (row.name, prop) in allowed:
                    problems.append(f"{row.name}.{prop}: listed as a difference but both say {table}")
                continue
            if (row.name, prop) in allowed:
                used.add((row.name, prop))
                continue
            problems.append(f"{row.name}.{prop}: the table says {table}, the Turtle says {ours}")
        materials = onto.materials(row.name)
        if row.material and materials != {row.material}:
            problems.append(f"{row.name}: material {sorted(materials)}, the table says {row.material}")
        listed = onto.receptacles(row.name)
        for rec in row.receptacles:
            if rec not in onto.classes:
                problems.append(f"{row.name}: receptacle {rec} is not a class in the Turtle")
            if rec not in listed:
                problems.append(f"{row.name}: receptacle {rec} is missing from ot:canBePlacedIn")
        for extra in sorted(listed - set(row.receptacles)):
            if (row.name, f"canBePlacedIn:{extra}") in allowed:
                used.add((row.name, f"canBePlacedIn:{extra}"))
                continue
            problems.append(f"{row.name}: ot:canBePlacedIn {extra} is not in the table")
    return problems


# ------------------------------------------------------------------------------------------
# The shipped ontology against the data file.


@pytest.fixture(scope="module")
def shipped() -> Ontology:
    graph, problems = _load(source_files(TTL_DIR))
    assert not problems, problems
    return Ontology(graph)


@pytest.fixture(scope="module")
def rows() -> list[Row]:
    return parse_rows(read_rows(DATA))


def allowed_differences() -> dict[tuple[str, str], str]:
    out: dict[tuple[str, str], str] = {}
    for row in read_rows(DIFFERENCES):
        assert row["reason"].strip(), f"difference {row} needs a reason"
        assert (row["property"] in PROPERTY_COLUMNS.values()
                or row["property"].startswith("canBePlacedIn:")), row
        out[(row["object_type"], row["property"])] = row["reason"]
    return out


def test_the_data_file_has_all_125_types_once(rows: list[Row]) -> None:
    names = [r.name for r in rows]
    assert len(names) == 125 and len(set(names)) == 125
    for name in ("Sofa", "TVStand", "Television", "Laptop", "RemoteControl", "FloorLamp",
                 "Pillow", "CellPhone", "HousePlant", "Toilet", "EggCracked", "AppleSliced"):
        assert name in names, name


def test_every_type_agrees_with_the_turtle(rows: list[Row], shipped: Ontology) -> None:
    problems = disagreements(rows, shipped, allowed_differences())
    assert not problems, "\n".join(problems)


def test_differences_are_few_and_explained() -> None:
    allowed = allowed_differences()
    assert ("StoveBurner", "Toggleable") in allowed
    assert len(allowed) < 30, "OntoThor should follow AI2-THOR, not a list of exceptions"


def test_house_plant_is_watered_by_filling_it(shipped: Ontology) -> None:
    # REFLECT's pour fills the target (FillObjectWithLiquid): a watered plant is filled
    assert {"Waterable", "Fillable"} <= shipped.properties("HousePlant")
    assert "Fillable" in shipped.properties("WateringCan")


def test_our_additions_stay_where_they_were(shipped: Ontology) -> None:
    expected = {
        "StoveBurner": {"HeatSource", "SingleSlot"}, "Microwave": {"HeatSource", "SingleSlot"},
        "Toaster": {"HeatSource", "SingleSlot"}, "CoffeeMachine": {"CoffeeSource", "SingleSlot"},
        "Faucet": {"WaterSource"}, "Fridge": {"ColdSource"}, "Knife": {"SlicingTool"},
        "ButterKnife": {"SlicingTool"}, "Egg": {"Crackable", "Food"}, "Tomato": {"Food"},
    }
    for cls, props in expected.items():
        assert props <= shipped.properties(cls), cls
    for cls in ("Kettle", "Pot", "Mug", "Television", "Laptop"):
        assert "CoffeeSource" not in shipped.properties(cls), cls


# ------------------------------------------------------------------------------------------
# The comparison fails when a row and the Turtle disagree.

_SMALL = """
@prefix ot: <http://recover.dev/ontothor#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
ot:PhysicalObject a owl:Class ; rdfs:subClassOf owl:Thing .
ot:Tableware a owl:Class ; rdfs:subClassOf ot:PhysicalObject ;
    ot:hasProperty ot:Pickupable , ot:Receptacle , ot:Breakable .
ot:Mug a owl:Class ; rdfs:subClassOf ot:Tableware ; ot:hasProperty ot:Fillable ;
    ot:hasMaterial ot:Ceramic ; ot:canBePlacedIn ot:Shelf .
ot:Plate a owl:Class ; rdfs:subClassOf ot:Tableware ; ot:lacksProperty ot:Breakable ;
    ot:hasMaterial ot:Ceramic .
ot:Shelf a owl:Class ; rdfs:subClassOf ot:PhysicalObject ; ot:hasProperty ot:Receptacle ;
    ot:hasMaterial ot:Wood .
"""


def _small() -> Ontology:
    graph = Graph()
    graph.parse(data=_SMALL, format="turtle")
    return Ontology(graph)


def test_a_matching_small_graph_passes() -> None:
    rows = [Row("Mug", frozenset({"Pickupable", "Receptacle", "Breakable", "Fillable"}), "Ceramic",
                ("Shelf",)),
            Row("Plate", frozenset({"Pickupable", "Receptacle"}), "Ceramic", ())]
    assert disagreements(rows, _small()) == []


@pytest.mark.parametrize(
    ("row", "expected"),
    [
        (Row("Mug", frozenset({"Pickupable", "Receptacle", "Breakable"}), "Ceramic", ("Shelf",)),
         "Mug.Fillable: the table says False, the Turtle says True"),
        (Row("Plate", frozenset({"Pickupable", "Receptacle", "Breakable"}), "Ceramic", ()),
         "Plate.Breakable: the table says True, the Turtle says False"),  # lacksProperty counts
        (Row("Mug", frozenset({"Pickupable", "Receptacle", "Breakable", "Fillable", "Moveable"}),
             "Ceramic", ("Shelf",)),
         "Mug.Moveable: the table says True, the Turtle says False"),
        (Row("Mug", frozenset({"Pickupable", "Receptacle", "Breakable", "Fillable"}), "Glass",
             ("Shelf",)),
         "Mug: material ['Ceramic'], the table says Glass"),
        (Row("Mug", frozenset({"Pickupable", "Receptacle", "Breakable", "Fillable"}), "Ceramic",
             ("Shelf", "Sofa")),
         "Mug: receptacle Sofa is not a class in the Turtle"),
        (Row("Plate", frozenset({"Pickupable", "Receptacle"}), "Ceramic", ("Shelf",)),
         "Plate: receptacle Shelf is missing from ot:canBePlacedIn"),
        (Row("Sofa", frozenset(), "", ()), "Sofa: no such class in the Turtle"),
    ],
)
def test_a_disagreeing_row_fails(row: Row, expected: str) -> None:
    assert expected in disagreements([row], _small())


def test_an_allowed_difference_must_still_be_one() -> None:
    row = Row("Plate", frozenset({"Pickupable", "Receptacle"}), "Ceramic", ())
    assert disagreements([row], _small(), {("Plate", "Breakable"): "x"}) == [
        "Plate.Breakable: listed as a difference but both say False"]
    wrong = Row("Plate", frozenset({"Pickupable", "Receptacle", "Breakable"}), "Ceramic", ())
    assert disagreements([wrong], _small(), {("Plate", "Breakable"): "x"}) == []


def test_difference_rows_quote_the_table_and_the_turtle(rows: list[Row], shipped: Ontology) -> None:
    by_name = {r.name: r for r in rows}
    for row in read_rows(DIFFERENCES):
        name, prop = row["object_type"], row["property"]
        if prop.startswith("canBePlacedIn:"):     # a receptacle OntoThor adds or drops
            rec = prop.split(":", 1)[1]
            assert (rec in by_name[name].receptacles) == (row["table"] == "1"), row
            assert (rec in shipped.receptacles(name)) == (row["ontothor"] == "1"), row
            continue
        assert (prop in by_name[name].properties) == (row["table"] == "1"), row
        assert (prop in shipped.properties(name)) == (row["ontothor"] == "1"), row
