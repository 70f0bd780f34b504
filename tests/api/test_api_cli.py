"""The `recover` command: help, `run` with an injected failure (timeline and --json)."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import pytest

from api_support import child_env
from recover_client.cli import main


def _missing(*modules: str) -> list[str]:
    out = []
    for m in modules:
        try:
            if importlib.util.find_spec(m) is None:
                out.append(m)
        except ImportError:
            out.append(m)
    return out


NEEDED = ("recover_client.tasks", "recover_client.injection", "recover_client.kitchen",
          "recover.scene_graph")
needs_kitchen = pytest.mark.skipif(
    bool(_missing(*NEEDED)),
    reason=f"recover run needs {', '.join(_missing(*NEEDED))} (not written yet)",
)


#: DroppingObjFailure and its subclasses (a ceramic mug that falls may also break).
DROPS = ("DroppingObjFailure", "DroppingAndDirtyObjFailure", "DroppingAndBreakingObjFailure")


def _recover(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "recover_client.cli", *args],
                          capture_output=True, text=True, timeout=300,
                          env=child_env(RECOVER_DB=":memory:"))


def test_help_lists_the_commands(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    for command in ("serve", "run", "bench", "compile"):
        assert command in out
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = capsys.readouterr().out
    for option in ("--inject", "--mode", "--url", "--json", "--seed"):
        assert option in out


# T2 (make coffee) carries a ceramic mug: a drop there breaks it, so the paper's grid has
# DroppingAndBreakingObjFailure for T2 and marks plain DroppingObjFailure impossible. The
# benchmark keeps to the grid; `recover run` injects the drop anyway (it breaks the mug: a
# DroppingObjFailure subclass) and says it is outside the paper's pairs.
@needs_kitchen
def test_t2_drop_outside_the_grid_is_injected_with_a_note() -> None:
    r = _recover("run", "T2", "--inject", "DroppingObjFailure")
    assert r.returncode == 0, r.stderr
    assert "not one of the paper's 90 pairs" in r.stderr
    assert "DroppingAndBreakingObjFailure" in r.stdout and "completed ✓" in r.stdout


@needs_kitchen
def test_an_impossible_injection_is_refused_with_a_message() -> None:
    r = _recover("run", "T3", "--inject", "DroppingAndBreakingObjFailure")  # a metal pot
    assert r.returncode != 0 and "T3" in r.stderr
    assert "Traceback" not in r.stderr


@needs_kitchen
def test_run_t2_with_a_drop_shows_detection_recovery_and_completion() -> None:
    r = _recover("run", "T2", "--inject", "DroppingAndBreakingObjFailure")
    assert r.returncode == 0, r.stdout + r.stderr
    out = r.stdout
    assert any(c in out for c in DROPS), out
    assert "recovery (symbolic, validated" in out
    assert "detected ✓" in out and "recovered ✓" in out and "completed ✓" in out


@needs_kitchen
def test_run_json_is_one_object_with_the_steps() -> None:
    r = _recover("run", "T2", "--inject", "DroppingAndBreakingObjFailure", "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    data = json.loads(r.stdout)
    assert {"task", "failure", "steps", "detected", "recovered", "completed"} <= set(data)
    assert data["task"] == "T2" and data["failure"] == "DroppingAndBreakingObjFailure"
    assert data["detected"] and data["recovered"] and data["completed"]
    classes = [f["class"] for s in data["steps"] for f in s["response"]["failures"]]
    assert set(classes) & set(DROPS), classes
    assert all({"action", "response"} <= set(s) for s in data["steps"])


@needs_kitchen
def test_run_a_clean_task_reports_no_failure() -> None:
    r = _recover("run", "T2", "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    data = json.loads(r.stdout)
    assert data["completed"] and not data["detected"] and data["failure"] is None


def test_a_failure_during_a_recovery_is_a_nested_failure_and_is_recovered_too() -> None:
    """T2: the mug breaks at step 3; while the recovery runs, the coffee machine does not start
    (step 13). The second failure is reported at depth 2, recovered, and the task completes."""
    import subprocess
    import sys

    from api_support import child_env

    out = subprocess.run(
        [sys.executable, "-m", "recover_client.cli", "run", "T2", "--inject",
         "DroppingAndBreakingObjFailure", "--fault", "13:no_effect", "--json"],
        capture_output=True, text=True, timeout=300, env=child_env())
    import json

    doc = json.loads(out.stdout)
    depths = [(i, f["class"], f.get("depth")) for i, s in enumerate(doc["steps"], 1)
              for f in s["response"]["failures"]]
    assert (3, "DroppingAndBreakingObjFailure", 1) in depths, depths
    assert (13, "ActionExecutionFailure", 2) in depths, depths
    assert doc["steps"][12]["response"]["recovery"]["validated"] is True
    assert doc["completed"] is True
