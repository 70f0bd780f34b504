"""Tests of the OntoThor compiler (recover.compiler) and of the ontology it compiles.

Two halves: the compiler as a program (deterministic, golden, staleness, validation, safe
quoting, loads in SWI-Prolog) and the ontology as a contract (the public names of
DESIGN.md §4 and the vocabulary of docs/INTERNALS.md §2–§4 are all there, with the right
parents and a recovery strategy for every concrete failure).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
try:
    from recover import compiler
except ImportError:  # running from a checkout without the package installed
    sys.path.insert(0, str(ROOT / "service"))
    from recover import compiler

from recover.compiler import (  # noqa: E402
    Atom,
    OntologyError,
    compile_ontology,
    compile_text,
    ensure_compiled,
    is_stale,
    quote_atom,
    quote_string,
    swipl_load_check,
)

TTL_DIR = ROOT / "ontology_ttl"
GENERATED = ROOT / "prolog" / "generated" / "ontothor.pl"
FIXTURES = Path(__file__).resolve().parent / "fixtures"
SWIPL = shutil.which("swipl")
needs_swipl = pytest.mark.skipif(SWIPL is None, reason="SWI-Prolog (swipl) is not installed")

PREFIXES = """\
@prefix ot:   <http://recover.dev/ontothor#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
"""


# ------------------------------------------------------------------------------------------
# Helpers.


@pytest.fixture(scope="module")
def ontology() -> compiler.CompiledOntology:
    return compile_text(TTL_DIR)


class Facts:
    """The compiled facts indexed for the questions the tests ask."""

    def __init__(self, facts: tuple[compiler.Fact, ...]) -> None:
        self.by_sp: dict[tuple[str, str], list[object]] = defaultdict(list)
        self.by_po: dict[tuple[str, object], list[str]] = defaultdict(list)
        for s, p, o in facts:
            assert isinstance(s, Atom) and isinstance(p, Atom)
            value = o.name if isinstance(o, Atom) else o
            self.by_sp[(s.name, p.name)].append(value)
            self.by_po[(p.name, value)].append(s.name)

    def values(self, subject: str, predicate: str) -> list[object]:
        return self.by_sp.get((subject, predicate), [])

    def parents(self, cls: str) -> list[object]:
        return self.values(cls, "subClassOf")

    def ancestors(self, cls: str) -> set[str]:
        seen: set[str] = set()
        stack = [str(p) for p in self.parents(cls)]
        while stack:
            node = stack.pop()
            if node not in seen:
                seen.add(node)
                stack.extend(str(p) for p in self.parents(node))
        return seen

    def children(self, cls: str) -> list[str]:
        return self.by_po.get(("subClassOf", cls), [])

    def is_class(self, name: str) -> bool:
        return "owl:Class" in self.values(name, "type")

    def instances(self, cls: str) -> list[str]:
        return self.by_po.get(("type", cls), [])

    def properties(self, cls: str) -> set[str]:
        """ot:hasProperty with inheritance, minus ot:lacksProperty (as the access layer does)."""
        lineage = [cls, *self.ancestors(cls)]
        has = {str(v) for c in lineage for v in self.values(c, "hasProperty")}
        lacks = {str(v) for c in lineage for v in self.values(c, "lacksProperty")}
        return has - lacks


@pytest.fixture(scope="module")
def facts(ontology: compiler.CompiledOntology) -> Facts:
    return Facts(ontology.facts)


def write_ttl(directory: Path, name: str, body: str) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    path.write_text(PREFIXES + body, encoding="utf-8")
    return path


def mini_dir(tmp_path: Path) -> Path:
    directory = tmp_path / "ttl"
    directory.mkdir()
    shutil.copy(FIXTURES / "mini.ttl", directory / "mini.ttl")
    return directory


def swipl_query(pl_file: Path, goal: str) -> subprocess.CompletedProcess[str]:
    """Load ``pl_file`` and run ``goal``; the file path travels as an argument."""
    assert SWIPL is not None
    return subprocess.run(
        [SWIPL, "-q", "-g",
         f"current_prolog_flag(argv, Argv), last(Argv, F), use_module(F), {goal}",
         "-t", "halt(1)", "--", str(pl_file)],
        capture_output=True, text=True, timeout=60, check=False,
        env={**os.environ, "LANG": "C", "LC_ALL": "C"},
    )


# ------------------------------------------------------------------------------------------
# The compiler as a program.


def test_two_compiles_are_byte_identical_across_hash_seeds(tmp_path: Path) -> None:
    outputs = []
    for seed in ("0", "1", "12345"):
        out = tmp_path / f"ontothor_{seed}.pl"
        subprocess.run(
            [sys.executable, "-c",
             ("import sys; from pathlib import Path; sys.path.insert(0, sys.argv[3]); "
              "from recover.compiler import compile_ontology; "
              "compile_ontology(Path(sys.argv[1]), Path(sys.argv[2]))"),
             str(TTL_DIR), str(out), str(ROOT / "service")],
            check=True, env={**os.environ, "PYTHONHASHSEED": seed}, timeout=120,
        )
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1] == outputs[2], "compiler output depends on the hash seed"
    assert outputs[0] == compile_text(TTL_DIR).text.encode("utf-8")


def test_committed_output_is_current(ontology: compiler.CompiledOntology) -> None:
    assert GENERATED.is_file(), "prolog/generated/ontothor.pl is missing: run `recover compile`"
    assert GENERATED.read_bytes() == ontology.text.encode("utf-8"), (
        "prolog/generated/ontothor.pl is out of date with ontology_ttl/: run `recover compile`"
    )
    assert not is_stale(TTL_DIR, GENERATED)


def test_golden_mini_ontology(tmp_path: Path) -> None:
    text = compile_text(mini_dir(tmp_path)).text
    golden = FIXTURES / "mini.pl.golden"
    if os.environ.get("RECOVER_UPDATE_GOLDEN") == "1":
        golden.write_bytes(text.encode("utf-8"))
    assert text.encode("utf-8") == golden.read_bytes(), (
        "compiled mini.ttl differs from tests/fixtures/mini.pl.golden; if the change is "
        "intended, rerun with RECOVER_UPDATE_GOLDEN=1 and review the diff"
    )


def test_compile_ontology_reports_whether_it_wrote(tmp_path: Path) -> None:
    ttl = mini_dir(tmp_path)
    out = tmp_path / "generated" / "ontothor.pl"  # the directory does not exist yet
    assert compile_ontology(ttl, out) is True
    first = out.stat().st_mtime_ns
    assert compile_ontology(ttl, out) is False, "an unchanged compile must not rewrite the file"
    assert out.stat().st_mtime_ns == first
    assert [p.name for p in out.parent.iterdir()] == ["ontothor.pl"], "temporary file left over"


def test_staleness_detection(tmp_path: Path) -> None:
    ttl = mini_dir(tmp_path)
    out = tmp_path / "out" / "ontothor.pl"
    assert is_stale(ttl, out), "a missing output is stale"
    assert ensure_compiled(ttl, out) is True
    assert not is_stale(ttl, out)
    assert ensure_compiled(ttl, out) is False, "a current output is not recompiled"

    with (ttl / "mini.ttl").open("a", encoding="utf-8") as handle:
        handle.write("\n# an edit that changes the bytes but not the meaning\n")
    assert is_stale(ttl, out), "editing a TTL file must make the output stale"
    assert ensure_compiled(ttl, out) is True
    assert not is_stale(ttl, out)

    write_ttl(ttl, "extra.ttl", 'ot:Extra a owl:Class ; rdfs:subClassOf owl:Thing ; '
                                'rdfs:comment "An extra class." .\n')
    assert is_stale(ttl, out), "adding a TTL file must make the output stale"
    ensure_compiled(ttl, out)
    assert "ot('Extra', type, 'owl:Class')." in out.read_text(encoding="utf-8")

    text = out.read_text(encoding="utf-8")
    out.write_text(text.replace("% Compiler format: 1", "% Compiler format: 0"), encoding="utf-8")
    assert is_stale(ttl, out), "output of another compiler format is stale"
    tampered = "\n".join("source_sha256('not-a-digest')." if line.startswith("source_sha256(")
                         else line for line in text.splitlines())
    out.write_text(tampered, encoding="utf-8")
    assert is_stale(ttl, out), "output without a readable source_sha256 fact is stale"


def test_blank_nodes_are_rejected(tmp_path: Path) -> None:
    ttl = tmp_path / "ttl"
    write_ttl(ttl, "bad.ttl", """
ot:Thing1 a owl:Class ; rdfs:subClassOf owl:Thing ; rdfs:comment "ok" .
ot:Thing2 a owl:Class ;
    rdfs:subClassOf [ a owl:Restriction ] ;
    rdfs:comment "a blank node hides here" .
""")
    out = tmp_path / "ontothor.pl"
    with pytest.raises(OntologyError) as info:
        compile_ontology(ttl, out)
    message = str(info.value)
    assert "bad.ttl" in message and "blank node" in message, message
    assert not out.exists(), "an invalid ontology must not produce output"


def test_validation_names_every_offender(tmp_path: Path) -> None:
    ttl = tmp_path / "ttl"
    write_ttl(ttl, "bad.ttl", """
ot:Failure a owl:Class ; rdfs:subClassOf owl:Thing ; rdfs:comment "Failures." .
ot:NoCommentClass a owl:Class ; rdfs:subClassOf owl:Thing .
ot:OrphanFailure a owl:Class ; rdfs:subClassOf ot:Failure ; rdfs:comment "No strategy." .
ot:Typo a owl:Class ; rdfs:subClassOf ot:Tomatoe ; rdfs:comment "Parent misspelt." .
ot:LoopA a owl:Class ; rdfs:subClassOf ot:LoopB ; rdfs:comment "Cycle." .
ot:LoopB a owl:Class ; rdfs:subClassOf ot:LoopA ; rdfs:comment "Cycle." .
ot:treats a owl:AnnotationProperty ; rdfs:comment "treats" .
ot:template a owl:DatatypeProperty ; rdfs:comment "template" .
ot:RecoveryStrategy a owl:Class ; rdfs:subClassOf owl:Thing ; rdfs:comment "Strategies." .
ot:TreatedFailure a owl:Class ; rdfs:subClassOf ot:Failure ; rdfs:comment "Has a bad one." .
ot:BadStrategy a ot:RecoveryStrategy ; ot:treats ot:TreatedFailure ;
    ot:template "jump(?obj), pick_up(?unknown_var)" .
""")
    with pytest.raises(OntologyError) as info:
        compile_text(ttl)
    problems = "\n".join(info.value.problems)
    for expected in (
        "class ot:NoCommentClass has no rdfs:comment",
        "failure class ot:OrphanFailure has no recovery strategy",
        "ot:Tomatoe is used but never declared",
        "ot:LoopA is its own ancestor",
        "strategy ot:BadStrategy needs exactly one ot:priority",
        "strategy ot:BadStrategy needs exactly one ot:edit",
        "unknown template variable ?unknown_var",
    ):
        assert expected in problems, f"missing problem {expected!r} in:\n{problems}"
    assert "TreatedFailure has no recovery strategy" not in problems


def test_syntax_error_names_the_file(tmp_path: Path) -> None:
    ttl = tmp_path / "ttl"
    write_ttl(ttl, "broken.ttl", "ot:A a owl:Class ; rdfs:comment \"unterminated .\n")
    with pytest.raises(OntologyError, match=r"broken\.ttl: cannot parse Turtle"):
        compile_text(ttl)


def test_empty_directory_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(OntologyError, match=r"no \*.ttl files"):
        compile_text(tmp_path)


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("type", "type"),
        ("subClassOf", "subClassOf"),
        ("Mug", "'Mug'"),
        ("owl:Class", "'owl:Class'"),
        ("is", "'is'"),  # an operator: quoted so that it can never parse as one
        ("dynamic", "'dynamic'"),
        ("", "''"),
        ("[]", "'[]'"),
        ("it's", "'it\\'s'"),
        ("a\\b", "'a\\\\b'"),
        ("line\nbreak", "'line\\nbreak'"),
        ("café", "'café'"),
        ("bell\x07", "'bell\\a'"),
        ("escape\x1b", "'escape\\x1b\\'"),
        ("zero\x00width\u200b", "'zero\\0\\width\\x200b\\'"),
    ],
)
def test_quote_atom(name: str, expected: str) -> None:
    assert quote_atom(name) == expected


def test_quote_string_escapes_the_double_quote_only() -> None:
    assert quote_string('say "hi" it\'s') == '"say \\"hi\\" it\'s"'


def test_lone_surrogate_is_rejected_not_written(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="surrogate"):
        quote_string("bad \ud800")
    ttl = tmp_path / "ttl"
    write_ttl(ttl, "s.ttl", 'ot:S a owl:Class ; rdfs:subClassOf owl:Thing ; '
                            'rdfs:comment "bad \\uD800 surrogate" .\n')
    with pytest.raises(OntologyError):
        compile_text(ttl)


HOSTILE = "it's \"quoted\" \\ back\\\\slash `), halt, (` line\nbreak\ttab \x07 nul\x00 ü ✓ 😀 '), halt, (' \u2028 end"


def _turtle_string(text: str) -> str:
    """Write ``text`` as a Turtle long-form-free string literal with explicit escapes."""
    out = []
    for char in text:
        if char in '"\\':
            out.append("\\" + char)
        elif char == "\n":
            out.append("\\n")
        elif char == "\t":
            out.append("\\t")
        elif ord(char) < 0x20:
            out.append(f"\\u{ord(char):04X}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


@needs_swipl
def test_hostile_literals_round_trip_through_swipl(tmp_path: Path) -> None:
    ttl = tmp_path / "ttl"
    hostile_iri = "http://recover.dev/ontothor#a'),halt,('b"
    write_ttl(ttl, "hostile.ttl", f"""
ot:Hostile a owl:Class ;
    rdfs:subClassOf owl:Thing ;
    rdfs:comment {_turtle_string(HOSTILE)} .
<{hostile_iri}> a ot:Hostile ;
    rdfs:comment "an individual whose name is an injection attempt" .
""")
    out = tmp_path / "ontothor.pl"
    compile_ontology(ttl, out)
    assert swipl_load_check(out) == ""
    result = swipl_query(
        out,
        "ot('Hostile', comment, S), string_codes(S, Cs), "
        "ot(Name, type, 'Hostile'), atom_codes(Name, Ns), "
        "findall(ot(A,B,C), ot(A,B,C), L), msort(L, M), (L == M -> Sorted = sorted ; Sorted = unsorted), "
        "format('~w~n~w~n~w~n', [Cs, Ns, Sorted]), halt",
    )
    assert result.returncode == 0, result.stderr
    assert result.stderr == "", result.stderr
    codes, name_codes, order = result.stdout.strip().splitlines()
    assert codes == str([ord(c) for c in HOSTILE]).replace(" ", ""), "the string changed in Prolog"
    local = hostile_iri.split("#", 1)[1]
    assert name_codes == str([ord(c) for c in local]).replace(" ", ""), "the atom changed in Prolog"
    assert order == "sorted", "facts are not in the standard order of terms"


@needs_swipl
def test_generated_file_loads_without_warnings() -> None:
    assert swipl_load_check(GENERATED) == ""
    result = swipl_query(
        GENERATED,
        "aggregate_all(count, ot(_,_,_), N), source_sha256(H), atom_length(H, Len), "
        "findall(ot(A,B,C), ot(A,B,C), L), msort(L, M), (L == M -> S = sorted ; S = unsorted), "
        "format('~w ~w ~w~n', [N, Len, S]), halt",
    )
    assert result.returncode == 0 and result.stderr == "", result.stderr
    count, length, order = result.stdout.split()
    assert int(count) == len(compile_text(TTL_DIR).facts)
    assert (length, order) == ("64", "sorted")


def test_main_compiles_and_reports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "o.pl"
    argv = ["--ttl-dir", str(mini_dir(tmp_path)), "--out", str(out)]
    assert compiler.main(argv) == 0
    assert "wrote" in capsys.readouterr().out
    assert compiler.main([*argv, "--if-stale"]) == 0
    assert "up to date" in capsys.readouterr().out
    bad = tmp_path / "bad"
    write_ttl(bad, "b.ttl", "ot:X a owl:Class .\n")
    assert compiler.main(["--ttl-dir", str(bad), "--out", str(tmp_path / "b.pl")]) == 1
    assert "ot:X has no rdfs:comment" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------
# The ontology as a contract.

TAXONOMY = {
    "AgentFailure": ["DroppingObjFailure", "ActionExecutionFailure", "PerceptionFailure"],
    "DroppingObjFailure": ["DroppingAndDirtyObjFailure", "DroppingAndBreakingObjFailure"],
    "EnvironmentalFailure": ["EnclosedObjectFailure", "DirtyObjFailure", "OccupiedPutFailure",
                             "OccupiedByLiquidFailure", "BlockedObjectFailure"],
    "PlanningFailure": ["MissingStepFailure", "WrongStepFailure", "MissingNavigationFailure"],
    "PreferenceViolationFailure": ["DietaryConstraintsViolationFailure",
                                   "AllergyViolationFailure"],
    "SafetyFailure": ["HeatSourceLeftOnFailure", "WaterLeftRunningFailure",
                      "BrokenObjectHazardFailure"],
}


def test_failure_taxonomy_has_the_public_names_and_parents(facts: Facts) -> None:
    assert facts.parents("Failure") == ["Event"]
    for category, members in TAXONOMY.items():
        assert facts.is_class(category), category
        expected_parent = "AgentFailure" if category == "DroppingObjFailure" else "Failure"
        assert facts.parents(category) == [expected_parent], category
        for member in members:
            assert facts.is_class(member), member
            assert facts.parents(member) == [category], f"{member} should be under {category}"
    for safety in TAXONOMY["SafetyFailure"]:
        rules = facts.values(safety, "safetyRule")
        assert len(rules) == 1 and isinstance(rules[0], str) and len(rules[0]) > 30, safety


def test_every_leaf_failure_class_has_a_strategy(facts: Facts) -> None:
    strategies = facts.instances("RecoveryStrategy")
    treated = {str(t) for s in strategies for t in facts.values(s, "treats")}
    leaves = [c for c in facts.instances("owl:Class")
              if "Failure" in facts.ancestors(c) and not facts.children(c)]
    assert len(leaves) >= 17
    assert sorted(c for c in leaves if c not in treated) == []
    for strategy in strategies:
        for prop in ("priority", "instruction", "template", "edit"):
            assert len(facts.values(strategy, prop)) == 1, f"{strategy} lacks ot:{prop}"
        assert isinstance(facts.values(strategy, "priority")[0], int)


REQUIRED_STRATEGIES = {
    # id: (treats, applies_when, edit, template, priority or None)
    "PickUpDroppedObject": ({"DroppingObjFailure"}, {"ObjectNotBroken"}, "PrefixNow",
                            "navigate_to_obj(?obj), pick_up(?obj), navigate_to_obj(?resume)", None),
    "WashDroppedFood": ({"DroppingAndDirtyObjFailure"}, {"SinkAvailable"}, "PrefixNow",
                        ("navigate_to_obj(?obj), pick_up(?obj), navigate_to_obj(?sink), "
                         "put_in(?obj, ?sink), toggle_on(?faucet), toggle_off(?faucet), "
                         "pick_up(?obj), navigate_to_obj(?resume)"), None),
    "ReplaceDirtiedObject": ({"DroppingAndDirtyObjFailure"}, {"ReplacementAvailable"},
                             "ReplaceObject", None, 2),
    "ReplaceBrokenObject": ({"DroppingAndBreakingObjFailure"},
                            {"ObjectBroken", "ReplacementAvailable"}, "ReplaceObject", None, None),
    "RetrieveUnbrokenObject": ({"DroppingAndBreakingObjFailure"}, {"MaterialDoesNotShatter", "ObjectNotBroken"},
                               "PrefixNow", None, 2),
    "DisposeOfBrokenObject": ({"BrokenObjectHazardFailure"}, {"GarbageAvailable"}, "PrefixNow",
                              ("navigate_to_obj(?obj), pick_up(?obj), navigate_to_obj(?garbage), "
                               "put_in(?obj, ?garbage)"), None),
    "RetryFailedAction": ({"ActionExecutionFailure"}, set(), "RetryAction", "?action", None),
    "ReobservePerceivedObject": ({"PerceptionFailure"}, set(), "PrefixNow",
                                 "navigate_to_obj(?obj)", None),
    "OpenEnclosingReceptacle": ({"EnclosedObjectFailure"}, set(), "InsertBeforeFailedStep",
                                "open_obj(?container)", None),
    "WashDirtyObject": ({"DirtyObjFailure"}, {"SinkAvailable"}, "InsertBeforeFailedStep",
                        ("navigate_to_obj(?obj), pick_up(?obj), navigate_to_obj(?sink), "
                         "put_in(?obj, ?sink), toggle_on(?faucet), toggle_off(?faucet), "
                         "pick_up(?obj), pour(?obj, ?sink)"), None),
    "UseCleanReplacement": ({"DirtyObjFailure"}, {"ReplacementAvailable"}, "ReplaceObject", "", 2),
    "ClearOccupiedSpot": ({"OccupiedPutFailure"}, set(), "InsertBeforeFailedStep", None, None),
    "UseAnotherFreeSpot": ({"OccupiedPutFailure"}, {"FreeSpotAvailable"}, "ReplaceFailedStep",
                           None, 2),
    "EmptyContainer": ({"OccupiedByLiquidFailure"}, set(), "InsertBeforeFailedStep",
                       ("navigate_to_obj(?obj), pick_up(?obj), navigate_to_obj(?sink), "
                        "pour(?obj, ?sink)"), None),
    "RemoveBlockingObject": ({"BlockedObjectFailure"}, set(), "InsertBeforeFailedStep",
                             "pick_up(?blocker), put_on(?blocker, ?counter)", None),
    "InsertMissingStep": ({"MissingStepFailure"}, set(), "InsertBeforeFailedStep", "", None),
    "ReplaceWrongStep": ({"WrongStepFailure"}, set(), "ReplaceFailedStep", "", None),
    "NavigateFirst": ({"MissingNavigationFailure"}, set(), "InsertBeforeFailedStep",
                      "navigate_to_obj(?target)", None),
    "LeaveOutForbiddenIngredient": ({"DietaryConstraintsViolationFailure",
                                     "AllergyViolationFailure"}, set(), "RemoveObjectSteps", "", 1),
    "SubstituteForbiddenIngredient": ({"DietaryConstraintsViolationFailure",
                                       "AllergyViolationFailure"}, {"ReplacementAvailable"},
                                      "ReplaceObject", "", 2),
    "TurnOffHeatSource": ({"HeatSourceLeftOnFailure"}, set(), "PrefixNow",
                          "navigate_to_obj(?obj), toggle_off(?obj)", None),
    "TurnOffWater": ({"WaterLeftRunningFailure"}, set(), "PrefixNow",
                     "navigate_to_obj(?obj), toggle_off(?obj)", None),
}


@pytest.mark.parametrize("strategy", sorted(REQUIRED_STRATEGIES))
def test_required_strategy(facts: Facts, strategy: str) -> None:
    treats, applies_when, edit, template, priority = REQUIRED_STRATEGIES[strategy]
    assert "RecoveryStrategy" in facts.values(strategy, "type")
    assert set(facts.values(strategy, "treats")) == treats
    assert set(facts.values(strategy, "appliesWhen")) == applies_when
    assert facts.values(strategy, "edit") == [edit]
    if template is not None:
        assert facts.values(strategy, "template") == [template]
    if priority is not None:
        assert facts.values(strategy, "priority") == [priority]
    (instruction,) = facts.values(strategy, "instruction")
    assert isinstance(instruction, str) and instruction.endswith(".") and len(instruction) > 30


def test_conditions_and_plan_edits_are_declared(facts: Facts) -> None:
    conditions = {"ObjectBroken", "ObjectNotBroken", "ObjectDirty", "ObjectNotDirty",
                  "ReplacementAvailable", "MaterialShatters", "MaterialDoesNotShatter",
                  "SinkAvailable", "GarbageAvailable", "FreeSpotAvailable"}
    assert conditions <= set(facts.instances("RecoveryCondition"))
    assert compiler.PLAN_EDITS == set(facts.instances("PlanEdit"))


SOUND_LABELS = (
    [f"{verb}{c}Sound" for c in ("Fridge", "Microwave", "Cabinet", "Drawer")
     for verb in ("Open", "Close")]
    + [f"{verb}{c}Sound" for c in ("Microwave", "StoveBurner", "Toaster", "CoffeeMachine", "Faucet")
       for verb in ("ToggleOn", "ToggleOff")]
    + ["SliceVeggySound", "SliceBreadSound", "CrackEggSound", "PourLiquidSound",
       "PickUpObjectSound", "PutObjectSound", "ObjectDropSound", "GlassBreakSound",
       "CeramicBreakSound"]
)


@pytest.mark.parametrize("label", SOUND_LABELS)
def test_sound_label_is_a_class(facts: Facts, label: str) -> None:
    assert facts.is_class(label), label
    categories = facts.ancestors(label) & {"AppliancesSound", "DroppingSound",
                                           "ObjectInteractionSound"}
    assert len(categories) == 1 and "Sound" in facts.ancestors(label), label


def test_drop_sounds_are_dropping_sounds(facts: Facts) -> None:
    for label in ("ObjectDropSound", "GlassBreakSound", "CeramicBreakSound"):
        assert "DroppingSound" in facts.ancestors(label)


STATES = ("open closed toggled_on toggled_off dirty clean broken sliced cooked filled_with_water "
          "filled_with_coffee filled_with_wine empty hot cold").split()
RELATIONS = "inside on_top_of above under left_of right_of near blocking".split()


def test_state_and_relation_names(facts: Facts) -> None:
    state_names = {v: s for (s, p), vs in facts.by_sp.items() if p == "stateName" for v in vs}
    assert sorted(state_names) == sorted(STATES)
    for individual in state_names.values():
        assert any("State" in facts.ancestors(t) for t in facts.values(individual, "type"))
    relation_names = {v: s for (s, p), vs in facts.by_sp.items() if p == "relationName" for v in vs}
    assert sorted(relation_names) == sorted(RELATIONS)
    for individual in relation_names.values():
        assert facts.values(individual, "type") == ["SpatialRelation"]


ACTIONS = {
    "CrackObj": ("crack_obj", "ActionWithHeldObject"), "Pour": ("pour", "ActionWithHeldObject"),
    "SliceObj": ("slice_obj", "ActionWithHeldObject"),
    "OpenObj": ("open_obj", "ActionWithoutHeldObject"),
    "CloseObj": ("close_obj", "ActionWithoutHeldObject"),
    "ToggleOn": ("toggle_on", "ActionWithoutHeldObject"),
    "ToggleOff": ("toggle_off", "ActionWithoutHeldObject"),
    "PickUp": ("pick_up", "ObjectMovementAction"), "PutIn": ("put_in", "ObjectMovementAction"),
    "PutOn": ("put_on", "ObjectMovementAction"),
    "NavigateToObj": ("navigate_to_obj", "NonInteractiveAction"),
    "Observe": ("observe", "NonInteractiveAction"),
}


def test_action_classes(facts: Facts) -> None:
    for cls, (name, parent) in ACTIONS.items():
        assert facts.values(cls, "actionName") == [name], cls
        assert facts.parents(cls) == [parent], cls
        assert facts.parents(parent) == ["Action"]


def test_the_classes_of_design_section_3_exist(facts: Facts) -> None:
    for cls in ("Action", "Agent", "PhysicalObject", "PhysicalProperty", "Sound",
                "SpatialRelation", "State", "Time", "Location", "Event", "Triple",
                "RecoveryStrategy", "Failure", "Human", "Robot", "RobotGripper"):
        assert facts.is_class(cls), cls
    for prop in ("hasAction", "hasPreconditions", "hasPostconditions", "hasTriple", "hasSubject",
                 "hasPredicate", "hasObject", "hasSound", "hasProperty", "hasMaterial",
                 "slicesInto", "cracksInto", "containsIngredient", "forbidsFood",
                 "forbidsIngredient", "actionName", "treats", "appliesWhen", "priority",
                 "instruction", "template", "edit", "safetyRule"):
        assert facts.values(prop, "comment"), f"property ot:{prop} is not declared"


KITCHEN_TYPES = (
    "Apple AppleSliced Bowl Bread BreadSliced ButterKnife Cabinet CoffeeMachine CounterTop Cup "
    "DiningTable DishSponge Drawer Egg EggCracked Faucet Floor Fork Fridge GarbageCan Kettle Knife "
    "Ladle Lettuce LettuceSliced LightSwitch Microwave Mug Pan PaperTowelRoll PepperShaker Plate "
    "Pot Potato PotatoSliced SaltShaker Shelf Sink SinkBasin SoapBottle Spatula Spoon StoveBurner "
    "StoveKnob Stool Toaster Tomato TomatoSliced Vase Window WineBottle Bottle Chair SideTable "
    "Statue HousePlant Book CreditCard"
).split()


def test_kitchen_object_types_are_physical_objects(facts: Facts) -> None:
    for cls in KITCHEN_TYPES:
        assert facts.is_class(cls), cls
        assert "PhysicalObject" in facts.ancestors(cls), cls


@pytest.mark.parametrize(
    ("cls", "has", "lacks"),
    [
        ("Mug", {"Fillable", "Breakable", "Pickupable", "Receptacle", "Dirtyable"}, set()),
        ("Egg", {"Crackable", "Breakable", "Cookable", "Food", "Dirtyable"}, set()),
        ("EggCracked", {"Cookable", "Food"}, {"Crackable", "Breakable"}),
        ("Tomato", {"Sliceable", "Food", "Dirtyable", "Pickupable"}, set()),
        ("TomatoSliced", {"Food"}, {"Sliceable"}),
        ("BreadSliced", {"Cookable", "Food"}, {"Sliceable"}),
        ("PotatoSliced", {"Cookable"}, {"Sliceable"}),
        ("StoveBurner", {"HeatSource", "SingleSlot", "Toggleable", "Receptacle"}, {"Pickupable"}),
        ("Microwave", {"HeatSource", "SingleSlot", "Openable", "Toggleable"}, set()),
        ("Toaster", {"HeatSource", "SingleSlot"}, set()),
        ("CoffeeMachine", {"CoffeeSource", "SingleSlot", "Toggleable"}, {"HeatSource"}),
        ("Faucet", {"WaterSource", "Toggleable"}, set()),
        ("Fridge", {"ColdSource", "Openable", "Receptacle"}, {"Toggleable"}),
        ("Cabinet", {"Openable", "Receptacle"}, set()),
        ("Drawer", {"Openable", "Receptacle"}, set()),
        ("Knife", {"SlicingTool", "Pickupable"}, set()),
        ("ButterKnife", {"SlicingTool"}, set()),
        ("Pot", {"Fillable", "Receptacle"}, set()),
        ("Kettle", {"Fillable"}, set()),
        ("WineBottle", {"Fillable", "Breakable"}, set()),
        ("Bottle", {"Fillable", "Breakable"}, set()),
        ("Plate", {"Breakable", "Receptacle"}, {"Fillable"}),
        ("SinkBasin", {"Receptacle"}, {"Pickupable"}),
    ],
)
def test_physical_properties(facts: Facts, cls: str, has: set[str], lacks: set[str]) -> None:
    properties = facts.properties(cls)
    assert has <= properties, f"{cls} lacks {sorted(has - properties)}"
    assert not (lacks & properties), f"{cls} should not have {sorted(lacks & properties)}"


@pytest.mark.parametrize(
    ("cls", "material"),
    [("Mug", "Ceramic"), ("Cup", "Glass"), ("Bowl", "Ceramic"), ("Plate", "Ceramic"),
     ("WineBottle", "Glass"), ("Bottle", "Glass"), ("Pot", "Metal"), ("Pan", "Metal"),
     ("Knife", "Metal")],
)
def test_materials(facts: Facts, cls: str, material: str) -> None:
    lineage = [cls, *facts.ancestors(cls)]
    assert [m for c in lineage for m in facts.values(c, "hasMaterial")] == [material]


def test_materials_say_whether_they_shatter(facts: Facts) -> None:
    for material in facts.instances("Material"):
        assert facts.values(material, "shatters") in (["true"], ["false"]), material
    assert facts.values("Glass", "shatters") == ["true"]
    assert facts.values("Ceramic", "shatters") == ["true"]
    assert facts.values("Plastic", "shatters") == ["false"]


def test_slices_and_cracks(facts: Facts) -> None:
    for whole in ("Apple", "Bread", "Lettuce", "Potato", "Tomato"):
        (sliced,) = facts.values(whole, "slicesInto")
        assert sliced == f"{whole}Sliced" and facts.parents(sliced) == [whole]
    assert facts.values("Egg", "cracksInto") == ["EggCracked"]
    assert facts.parents("EggCracked") == ["Egg"]


def _forbidden(facts: Facts, human_class: str, food: str) -> bool:
    """What the failure rule decides: the food or an ancestor is forbidden, or an ingredient."""
    lineage = {food, *facts.ancestors(food)}
    if lineage & {str(f) for f in facts.values(human_class, "forbidsFood")}:
        return True
    ingredients = {str(i) for c in lineage for i in facts.values(c, "containsIngredient")}
    return bool(ingredients & {str(i) for i in facts.values(human_class, "forbidsIngredient")})


@pytest.mark.parametrize(
    ("human", "food", "forbidden"),
    [
        ("Vegan", "Egg", True), ("Vegan", "EggCracked", True), ("Vegan", "Cheese", True),
        ("Vegan", "Tomato", False), ("Vegan", "BreadSliced", False),
        ("Vegetarian", "Ham", True), ("Vegetarian", "Salmon", True),
        ("Vegetarian", "EggCracked", False),
        ("Celiac", "Bread", True), ("Celiac", "BreadSliced", True), ("Celiac", "Potato", False),
        ("LactoseIntolerant", "Butter", True), ("LactoseIntolerant", "Egg", False),
        ("EggAllergic", "EggCracked", True), ("TomatoAllergic", "TomatoSliced", True),
        ("TomatoAllergic", "LettuceSliced", False), ("NutAllergic", "PeanutButter", True),
        ("AppleAllergic", "AppleSliced", True),
    ],
)
def test_diets_and_allergies(facts: Facts, human: str, food: str, forbidden: bool) -> None:
    assert _forbidden(facts, human, food) is forbidden


def test_diet_and_allergy_classes(facts: Facts) -> None:
    assert facts.parents("DietaryPreference") == ["Human"]
    assert facts.parents("Allergy") == ["Human"]
    assert facts.parents("Human") == ["Agent"]
    for diet in ("Vegetarian", "Vegan", "Celiac", "LactoseIntolerant"):
        assert facts.parents(diet) == ["DietaryPreference"], diet
    for allergy in ("EggAllergic", "TomatoAllergic", "NutAllergic", "AppleAllergic"):
        assert facts.parents(allergy) == ["Allergy"], allergy


def test_every_class_has_a_readable_comment(facts: Facts) -> None:
    for cls in facts.instances("owl:Class"):
        comments = facts.values(cls, "comment")
        assert len(comments) == 1 and isinstance(comments[0], str), cls
        assert len(comments[0]) >= 8, f"{cls}: comment too short to help a newcomer"


def test_rules_of_concrete_failures_are_described(facts: Facts) -> None:
    for members in TAXONOMY.values():
        for cls in members:
            if not facts.children(cls):
                assert "Rule" in str(facts.values(cls, "comment")[0]), (
                    f"{cls}'s comment should say in words what its rule checks"
                )
