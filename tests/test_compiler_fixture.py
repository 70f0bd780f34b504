"""The plunit fixture ontology is compiled from Turtle by the real compiler.

``tests/prolog/fixtures/ontothor.pl`` (the small ontology every plunit suite runs against) is
not hand-written: it is ``recover.compiler``'s output for ``tests/prolog/fixtures/ontothor.ttl``,
committed so that ``swipl -g run_all -t halt tests/prolog/run_all.pl`` needs no Python.  These
tests fail when the two drift apart (someone edited the .pl, or the .ttl without recompiling),
and pin that the fixture passes the same validation as OntoThor itself.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest

from recover.compiler import compile_text, is_stale, swipl_load_check

FIXTURES = Path(__file__).resolve().parent / "prolog" / "fixtures"
TTL = FIXTURES / "ontothor.ttl"
COMPILED = FIXTURES / "ontothor.pl"


def test_fixture_is_the_compilers_output_of_its_turtle() -> None:
    text = compile_text(FIXTURES).text
    if os.environ.get("RECOVER_UPDATE_GOLDEN") == "1":
        COMPILED.write_bytes(text.encode("utf-8"))
    assert text.encode("utf-8") == COMPILED.read_bytes(), (
        "tests/prolog/fixtures/ontothor.pl is not the compiled ontothor.ttl; recompile with "
        "`python -m recover.compiler --ttl-dir tests/prolog/fixtures --out "
        "tests/prolog/fixtures/ontothor.pl` (or RECOVER_UPDATE_GOLDEN=1) and review the diff"
    )
    assert not is_stale(FIXTURES, COMPILED)


def test_fixture_has_only_the_turtle_as_source() -> None:
    """One source file, so no stray .ttl beside it changes the fixture unnoticed."""
    assert sorted(p.name for p in FIXTURES.glob("*.ttl")) == ["ontothor.ttl"]
    header = COMPILED.read_text(encoding="utf-8").split("\not(", 1)[0]
    assert re.search(r"^% Sources: ontothor\.ttl$", header, re.MULTILINE)


def test_fixture_holds_the_facts_the_suites_rely_on() -> None:
    """A few facts of each kind the plunit suites read, spot-checked in the compiled text
    (subclass edges, properties, materials, action names, strategies with integer priority
    and template string, diets), so a lossy translation cannot go unnoticed."""
    text = COMPILED.read_text(encoding="utf-8")
    for fact in (
        "ot('Mug', subClassOf, 'PhysicalObject').",
        "ot('Cup', hasMaterial, 'Glass').",
        "ot('CoffeeMachine', hasProperty, 'SingleSlot').",
        "ot('PickUp', actionName, \"pick_up\").",
        "ot('ClearOccupiedSpot', priority, 1).",
        "ot('ClearOccupiedSpot', template, \"pick_up(?occupant), put_on(?occupant, ?counter)\").",
        "ot('ClearOccupiedSpot', type, 'RecoveryStrategy').",
        "ot('Celiac', forbidsIngredient, 'Gluten').",
    ):
        assert fact in text, fact


@pytest.mark.skipif(shutil.which("swipl") is None, reason="SWI-Prolog not installed")
def test_fixture_loads_cleanly_in_swipl() -> None:
    assert swipl_load_check(COMPILED) == ""
