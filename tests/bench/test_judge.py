"""The benchmark's judge and its JSON, on synthetic episodes (no service needed).

These pin the scoring rules that define every figure `recover bench` prints: a detection that
comes too late or names the wrong class is no detection, a subclass counts, an incomplete task
is not completed, a failure in a clean run is a false positive, and the JSON has exactly the
keys issue 6 fixes. The last tests check that the paper's SPARQL rules (bench/sparql_baseline.py)
and, when the knowledge base is importable, the Prolog rules agree on a small episode.
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
try:  # the installed package; the source tree when the editable install is not there yet
    bench = importlib.import_module("recover_client.bench")
except ImportError:  # pragma: no cover - depends on the checkout state
    sys.path.insert(0, str(ROOT / "clients"))
    bench = importlib.import_module("recover_client.bench")

judge_pair = bench.judge_pair
judge_clean = bench.judge_clean
Taxonomy = bench.Taxonomy

TAXONOMY = Taxonomy.from_tree(
    {
        "class": "Failure",
        "children": [
            {
                "class": "AgentFailure",
                "children": [
                    {
                        "class": "DroppingObjFailure",
                        "children": [
                            {"class": "DroppingAndDirtyObjFailure", "children": []},
                            {"class": "DroppingAndBreakingObjFailure", "children": []},
                        ],
                    },
                    {"class": "ActionExecutionFailure", "children": []},
                ],
            },
            {
                "class": "EnvironmentalFailure",
                "children": [{"class": "EnclosedObjectFailure"}, {"class": "DirtyObjFailure"}],
            },
            {"class": "SafetyFailure", "children": [{"class": "BrokenObjectHazardFailure"}]},
        ],
    }
)


def _fail(cls: str, categories: list[str] | None = None) -> dict[str, Any]:
    return {"class": cls, "categories": categories or ["AgentFailure"], "explanation": "", "evidence": []}


def _ok_step(n: int) -> dict[str, Any]:
    return {"action": "navigate_to_obj(x)",
            "response": {"step": n, "status": "success", "failures": [], "recovery": None}}


def _failed_step(n: int, cls: str, *, validated: bool = True, plan: list[str] | None = None) -> dict[str, Any]:
    return {
        "action": "pick_up(x)",
        "response": {
            "step": n,
            "status": "failure",
            "failures": [_fail(cls)],
            "recovery": {
                "strategy": "s",
                "plan": ["pick_up(x)"] if plan is None else plan,
                "source": "symbolic",
                "validated": validated,
                "llm": {"calls": 0, "tokens": 0, "cost_usd": 0.0},
            },
        },
    }


def _episode(steps: list[dict[str, Any]], *, completed: bool = True, plan_check: Any = None) -> dict[str, Any]:
    return {"steps": steps, "plan_check": plan_check or {"failures": [], "repaired_plan": None}, "completed": completed}


RECORD = {"failure": "DroppingObjFailure", "expected_step": 3, "mechanism": "drop while navigating"}


def test_detection_at_the_expected_step_recovered_and_completed() -> None:
    ep = _episode([_ok_step(1), _ok_step(2), _failed_step(3, "DroppingObjFailure"), _ok_step(4)])
    row = judge_pair(RECORD, ep, task="T5", taxonomy=TAXONOMY)
    assert (row.detected, row.detected_step, row.recovered, row.completed) == (True, 3, True, True)
    assert bench.cell_symbol(row) == "✓"


def test_too_late_detection_is_not_detected() -> None:
    ep = _episode([_ok_step(1), _ok_step(2), _ok_step(3), _failed_step(4, "DroppingObjFailure")])
    row = judge_pair(RECORD, ep, task="T5", taxonomy=TAXONOMY)
    assert row.detected is False, "a detection one step after the first knowable step must not count"
    assert row.detected_step == 4, "the late step is still reported, for diagnosis"
    assert row.recovered is False
    assert bench.cell_symbol(row) == "!"


def test_wrong_class_is_not_detected() -> None:
    ep = _episode([_ok_step(1), _ok_step(2), _failed_step(3, "ActionExecutionFailure")])
    row = judge_pair(RECORD, ep, task="T5", taxonomy=TAXONOMY)
    assert row.detected is False and row.detected_step is None


def test_superclass_of_the_injected_class_is_not_detected() -> None:
    record = {"failure": "DroppingAndBreakingObjFailure", "expected_step": 3}
    ep = _episode([_ok_step(1), _ok_step(2), _failed_step(3, "DroppingObjFailure")])
    assert judge_pair(record, ep, task="T2", taxonomy=TAXONOMY).detected is False


def test_subclass_of_the_injected_class_is_detected() -> None:
    ep = _episode([_ok_step(1), _ok_step(2), _failed_step(3, "DroppingAndBreakingObjFailure")])
    row = judge_pair(RECORD, ep, task="T2", taxonomy=TAXONOMY)
    assert row.detected is True and row.detected_step == 3


def test_subclass_relation_comes_from_the_taxonomy_not_from_the_judge() -> None:
    ep = _episode([_ok_step(1), _ok_step(2), _failed_step(3, "DroppingAndBreakingObjFailure")])
    assert judge_pair(RECORD, ep, task="T2", taxonomy=Taxonomy()).detected is False


def test_plan_check_counts_as_step_zero() -> None:
    record = {"failure": "EnclosedObjectFailure", "expected_step": 0}
    pc = {"failures": [_fail("EnclosedObjectFailure")], "repaired_plan": ["open_obj(fridge_1)"], "recovery": None}
    row = judge_pair(record, _episode([_ok_step(1)], plan_check=pc), task="T1", taxonomy=TAXONOMY)
    assert (row.detected, row.detected_step, row.recovered) == (True, 0, True)


def test_incomplete_task_is_not_completed() -> None:
    ep = _episode([_ok_step(1), _ok_step(2), _failed_step(3, "DroppingObjFailure")], completed=False)
    row = judge_pair(RECORD, ep, task="T5", taxonomy=TAXONOMY)
    assert row.recovered is True and row.completed is False
    assert bench.cell_symbol(row) == "◐"


def test_unvalidated_recovery_is_not_recovered_in_symbolic_mode() -> None:
    ep = _episode([_ok_step(1), _ok_step(2), _failed_step(3, "DroppingObjFailure", validated=False)])
    assert judge_pair(RECORD, ep, task="T5", taxonomy=TAXONOMY).recovered is False
    # ... but the paper's Ont-RePl never validates: a returned plan is its recovery.
    row = judge_pair(RECORD, ep, task="T5", taxonomy=TAXONOMY, mode="llm_unvalidated")
    assert row.recovered is True


def test_later_unrecovered_failure_undoes_the_recovery() -> None:
    ep = _episode(
        [
            _failed_step(3, "DroppingObjFailure"),
            _failed_step(4, "ActionExecutionFailure", validated=False, plan=[]),
        ]
    )
    row = judge_pair(RECORD, ep, task="T5", taxonomy=TAXONOMY)
    assert row.detected is True and row.recovered is False
    assert bench.cell_symbol(row) == "✗"


def test_clean_run_with_a_reported_failure_is_a_false_positive() -> None:
    ep = _episode([_ok_step(1), _failed_step(2, "DirtyObjFailure"), _ok_step(3)])
    row = judge_clean(ep, task="T3")
    assert row.false_positives == 1 and row.completed is True
    pc = {"failures": [_fail("EnclosedObjectFailure")], "repaired_plan": None}
    assert judge_clean(_episode([_ok_step(1)], plan_check=pc), task="T3").false_positives == 1
    assert judge_clean(_episode([_ok_step(1)]), task="T3").false_positives == 0


def test_llm_cost_is_summed_from_recoveries_or_taken_from_the_session() -> None:
    step = _failed_step(3, "DroppingObjFailure")
    step["response"]["recovery"]["llm"] = {"calls": 2, "tokens": 900, "cost_usd": 0.03}
    row = judge_pair(RECORD, _episode([step]), task="T5", taxonomy=TAXONOMY, mode="llm")
    assert (row.llm_calls, row.tokens, row.cost_usd) == (2, 900, 0.03)
    ep = _episode([step])
    ep["cost"] = {"calls": 7, "tokens": 5000, "cost_usd": 0.11}
    row = judge_pair(RECORD, ep, task="T5", taxonomy=TAXONOMY, mode="llm")
    assert (row.llm_calls, row.tokens, row.cost_usd) == (7, 5000, 0.11)


def test_works_on_attribute_objects_like_the_controllers_episode_result() -> None:
    class Result:
        def __init__(self) -> None:
            self.steps = [_ok_step(1), _ok_step(2), _failed_step(3, "DroppingObjFailure")]
            self.plan_check = None
            self.completed = True

    assert judge_pair(RECORD, Result(), task="T5", taxonomy=TAXONOMY).detected is True


PAIR_KEYS = {
    "task", "failure", "detected", "detected_step", "expected_step", "recovered", "completed",
    "llm_calls", "tokens", "cost_usd", "seconds",
}


def test_json_has_exactly_the_keys_of_issue_6(tmp_path: Path) -> None:
    rows = [
        judge_pair(RECORD, _episode([_failed_step(3, "DroppingObjFailure")]), task="T5", taxonomy=TAXONOMY),
        judge_pair(RECORD, _episode([_ok_step(1)], completed=False), task="T9", taxonomy=TAXONOMY),
    ]
    clean = [judge_clean(_episode([_ok_step(1)]), task="T5")]
    report = bench.build_report("symbolic", rows, clean)
    doc = json.loads(json.dumps(report))  # must be plain JSON
    assert set(doc) == {"mode", "pairs", "clean", "summary"}
    assert all(set(r) == PAIR_KEYS for r in doc["pairs"])
    assert all(set(c) == {"task", "false_positives", "completed"} for c in doc["clean"])
    s = doc["summary"]
    assert set(s) == {"pairs", "detected", "recovered", "completed", "false_positives", "cost_usd", "easy", "complex"}
    assert s["easy"]["pairs"] == 1 and s["complex"]["pairs"] == 1
    assert (s["pairs"], s["detected"], s["recovered"], s["completed"]) == (2, 1, 1, 1)
    text = bench.render_table(report)
    assert "T5" in text and "63/90" in text


def test_paper_table4_transcription_reproduces_the_papers_totals() -> None:
    cells = "".join(bench.PAPER_TABLE4[t] for t in bench.TASK_IDS)
    assert len(cells) == 144
    assert sum(c != "g" for c in cells) == 90
    assert sum(c in "t*" for c in cells) == 63
    assert sum(c == "t" for c in cells) == 43
    easy = "".join(bench.PAPER_TABLE4[f"T{i}"] for i in range(1, 8))
    assert round(easy.count("t") / sum(c != "g" for c in easy), 2) == 0.59


def test_taxonomy_from_nested_dicts_and_explicit_superclasses() -> None:
    tax = Taxonomy.from_tree({"Failure": {"AgentFailure": {"DroppingObjFailure": {"DroppingAndDirtyObjFailure": {}}}}})
    assert tax.is_a("DroppingAndDirtyObjFailure", "DroppingObjFailure")
    tax = Taxonomy.from_tree([{"name": "DroppingAndDirtyObjFailure", "superclasses": ["DroppingObjFailure"]}])
    assert tax.is_a("DroppingAndDirtyObjFailure", "DroppingObjFailure")
    assert not tax.is_a("DroppingObjFailure", "DroppingAndDirtyObjFailure")


def test_plot_writes_a_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    rows = [judge_pair(RECORD, _episode([_failed_step(3, "DroppingObjFailure")]), task="T5", taxonomy=TAXONOMY)]
    out = tmp_path / "bench.png"
    bench.write_plot(bench.build_report("symbolic", rows, []), out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------------------------
# The paper's SPARQL rules and RECOVER's Prolog rules on the same recorded episodes

sys.path.insert(0, str(ROOT / "bench"))


@pytest.fixture(scope="module")
def episodes() -> list[Any]:
    pytest.importorskip("owlready2")
    import detection_bench

    return detection_bench.injected_episodes(clean_steps=6)  # whole-ontology SPARQL is slow


@pytest.fixture(scope="module")
def sparql_rows(episodes: list[Any]) -> list[dict[str, Any]]:
    import detection_bench

    return detection_bench.agreement(None, episodes)


def test_sparql_forms_find_each_injected_failure_at_its_step(sparql_rows: list[dict[str, Any]]) -> None:
    wrong = [r for r in sparql_rows if not (r["agree"] and r["as_labelled"])]
    assert not wrong, "SPARQL whole/newest disagree or miss a labelled failure: " + "; ".join(
        f"{r['episode']} step {r['step']} {r['action']}: label {r['label']}, "
        f"whole {r['sparql_whole']}, newest {r['sparql_newest']}" for r in wrong)


def test_sparql_and_prolog_agree_on_the_recorded_episodes(
    episodes: list[Any], sparql_rows: list[dict[str, Any]]
) -> None:
    import detection_bench

    try:
        prolog = detection_bench.PrologEngine.start()
    except Exception as exc:  # noqa: BLE001 - recover.kb or SWI-Prolog missing on this machine
        pytest.skip(f"the Prolog knowledge base is not available: {exc}")
    try:
        prolog_steps = [sorted(c) for ep in episodes for c in prolog.replay(ep)]
    finally:
        prolog.close()
    assert len(prolog_steps) == len(sparql_rows)
    wrong = [(r, p) for r, p in zip(sparql_rows, prolog_steps, strict=True) if p != r["sparql_newest"]]
    assert not wrong, "Prolog and the paper's SPARQL rules disagree: " + "; ".join(
        f"{r['episode']} step {r['step']} {r['action']}: prolog {p}, SPARQL {r['sparql_newest']}"
        for r, p in wrong)
