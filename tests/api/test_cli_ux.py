"""The ``recover`` command as a new user meets it (issue 13, item 4): one-line errors with
exit 2, quiet ``| head``, validated ``--fault`` and ``--seed``, help texts that list what
can be given, and ``show`` / ``list`` / ``validate``. Run as real subprocesses.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from ux_support import REPO, cli_env, running_server

TASK_FILE = REPO / "examples" / "tasks" / "pot_to_table.json"


def recover(*args: str, cwd: Path | None = None, timeout: float = 180) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "recover_client.cli", *args], env=cli_env(),
                          capture_output=True, text=True, timeout=timeout, cwd=cwd)


def one_line_error(p: subprocess.CompletedProcess, prefix: str) -> str:
    assert p.returncode == 2, (p.returncode, p.stdout[-500:], p.stderr[-1500:])
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr and lines[0].startswith(prefix), p.stderr
    return lines[0]


@pytest.mark.parametrize("args, words", [
    (["run", "T13"], "no task 'T13'"),
    (["run", "T2", "--seed", "-1"], "must be 0 or more"),
    (["run", "T2", "--fault", "2:explode"], "--fault wants"),
    (["run", "T2", "--fault", "0:drop"], "--fault wants"),
    (["run", "T2", "--fault", "3:wrong_object"], "needs the object"),
    (["run", "T2", "--inject", "NoSuchFailure"], "NoSuchFailure"),
    (["run", "T2", "--mode", "magic"], "invalid choice"),
    (["show", "abc", "--url", "http://127.0.0.1:9"], "recover show:"),
    (["list", "nothing"], "invalid choice"),
    (["serve", "--port", "0"], "must be 1 or more"),
])
def test_every_error_is_one_line_exit_2(args: list[str], words: str, tmp_path: Path) -> None:
    line = one_line_error(recover(*args, cwd=tmp_path), "recover")
    assert words in line


def test_task_file_errors_name_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{\n  'name': 1\n}")
    line = one_line_error(recover("validate", str(bad)), "recover validate:")
    assert str(bad) in line and "line 2" in line
    incomplete = tmp_path / "incomplete.json"
    incomplete.write_text(json.dumps({"name": "x"}))
    assert "missing" in one_line_error(recover("run", str(incomplete)), "recover run:")


def test_head_ends_quietly(tmp_path: Path) -> None:
    proc = subprocess.Popen([sys.executable, "-m", "recover_client.cli", "run", "T7",
                             "--inject", "DroppingAndBreakingObjFailure"], env=cli_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    assert proc.stdout is not None and proc.stderr is not None
    first = proc.stdout.readline()
    proc.stdout.close()  # what `| head -1` does
    err = proc.stderr.read().decode()
    proc.wait(timeout=180)
    assert first.startswith(b"RECOVER")
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert proc.returncode == 141


def test_help_lists_tasks_failures_faults_modes_and_defaults() -> None:
    run_help = recover("run", "--help").stdout
    for word in ("T1", "T12", "EnclosedObjectFailure", "MissingNavigationFailure", "drop",
                 "no_effect", "wrong_object", "symbolic", "llm_baseline"):
        assert word in run_help
    serve_help = recover("serve", "--help").stdout
    assert "(default: 8000)" in serve_help and "(default: 127.0.0.1)" in serve_help
    top = recover("--help").stdout
    for cmd in ("show", "list", "validate"):
        assert cmd in top


def test_unfired_faults_are_reported_and_wrong_object_is_accepted(tmp_path: Path) -> None:
    p = recover("run", str(TASK_FILE), "--fault", "2:drop", "--fault", "99:no_effect",
                cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "--fault 2:drop did not fire" in p.stderr and "pick_up(pot_3)" in p.stderr
    assert "--fault 99:no_effect did not fire (the run executed only" in p.stderr
    # the kitchen's third kind: the 2nd action picks up the counter instead of the pot
    p = recover("run", str(TASK_FILE), "--fault", "2:wrong_object:countertop_9", cwd=tmp_path)
    assert "--fault wants" not in p.stderr and "did not fire" not in p.stderr, p.stderr
    assert "failure" in p.stdout
    assert not (tmp_path / "recover.db").exists()  # an in-process run leaves no file


def test_header_shows_the_mode_and_llm_without_config_says_so(tmp_path: Path) -> None:
    p = recover("run", str(TASK_FILE), cwd=tmp_path)
    assert " · mode symbolic" in p.stdout.splitlines()[0]
    p = recover("run", str(TASK_FILE), "--mode", "llm", cwd=tmp_path)
    assert "no LLM is configured" in p.stderr and "symbolic planner" in p.stderr


def test_list(tmp_path: Path) -> None:
    tasks = recover("list", "tasks").stdout
    assert re.search(r"^T12\s+Complex salad\s+33 steps", tasks, re.M)
    failures = json.loads(recover("list", "failures", "--json").stdout)
    assert failures[0] == {"number": 1, "failure": "EnclosedObjectFailure",
                           "tasks": ["T1", "T2", "T4", "T5", "T6", "T7", "T8", "T10", "T11",
                                     "T12"]}
    assert sum(len(f["tasks"]) for f in failures) == 90
    assert "wrong_object" in recover("list", "faults").stdout
    actions = recover("list", "actions", cwd=tmp_path).stdout
    assert "put_in(O, R)" in actions and "needs: the robot holds O" in actions


def test_validate(tmp_path: Path) -> None:
    ok = recover("validate", str(TASK_FILE))
    assert ok.returncode == 0 and "ok" in ok.stdout, ok.stderr
    task = json.loads(TASK_FILE.read_text())
    for o in task["scene"]["objects"]:  # the pot shut in the cabinet: the plan check sees it
        if o["id"] == "pot_3":
            o.update(parent="cabinet_7", position={"x": -2.1, "y": 1.6, "z": -1.0})
    enclosed = tmp_path / "enclosed.json"
    enclosed.write_text(json.dumps(task))
    p = recover("validate", str(enclosed))
    assert p.returncode == 1 and "EnclosedObjectFailure" in p.stdout
    assert "open_obj(cabinet_7)" in p.stdout


def test_run_url_prints_the_session_and_show_prints_its_timeline(tmp_path: Path) -> None:
    with running_server(tmp_path) as (url, log):
        p = recover("run", str(TASK_FILE), "--url", url, "--fault", "3:drop", cwd=tmp_path)
        assert p.returncode in (0, 1), p.stderr
        m = re.search(r"^session ([0-9a-f]{32})$", p.stdout, re.M)
        assert m, p.stdout
        sid = m.group(1)
        assert f"recover show {sid} --url {url}" in p.stdout
        assert f"{url}/ui/sessions/{sid}" in p.stdout
        shown = recover("show", sid, "--url", url)
        assert shown.returncode == 0, shown.stderr
        assert "navigate_to_obj(diningtable_4)" in shown.stdout
        assert "DroppingObjFailure" in shown.stdout or "Dropping" in shown.stdout
        assert shown.stdout.rstrip().splitlines()[-1].startswith("cost:")
        missing = one_line_error(recover("show", "0" * 32, "--url", url), "recover show:")
        assert "no session" in missing
        startup = log.read_text()
        assert f"{url.replace('127.0.0.1', '127.0.0.1')}/docs" in startup
        assert "/ui/" in startup and str(tmp_path / "recover.db") in startup


def test_in_process_client_without_with_exits(tmp_path: Path) -> None:
    """Item 1: the README's `RecoverClient(app=create_app(...))` with no `with` and no
    close() used to print its answer and then hang at exit (the portal thread)."""
    script = tmp_path / "client.py"
    script.write_text(
        "from recover.api.app import create_app\n"
        "from recover.settings import Settings\n"
        "from recover_client.client import RecoverClient\n"
        "c = RecoverClient(app=create_app(Settings(db=':memory:')))\n"
        "print(c.healthz()['status'])\n")
    p = subprocess.run([sys.executable, str(script)], env=cli_env(), capture_output=True,
                       text=True, timeout=60, cwd=tmp_path)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr


def test_the_python_example_runs(tmp_path: Path) -> None:
    """docs/README-ux.md's runnable example: the embedded kitchen with injected failures."""
    p = subprocess.run([sys.executable, str(REPO / "examples" / "embedded_kitchen.py")],
                       env=cli_env(), capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "pot: detected=True recovered=True completed=True" in p.stdout
    assert "T2: detected=True" in p.stdout and "DroppingAndBreakingObjFailure" in p.stdout
    assert not list(tmp_path.iterdir())  # nothing written where it ran
