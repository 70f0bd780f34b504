"""RECOVER as a wheel: the data files ship inside it and are found without the checkout.

``prolog/`` and ``ontology_ttl/`` are top-level folders of the repository, outside the
``recover`` package; ``setup.py``'s build hook copies them into ``recover/_data/`` of the
wheel and :mod:`recover.resources` finds either layout.  The fast tests check the source
tree's lookups, the wheel's file list (a real ``pip wheel`` of a copy of the tracked files,
offline) and that a stale installed ontology is recompiled into the user's cache instead of
site-packages.  The heavy test installs the wheel into a fresh venv and runs ``recover run``
and ``recover serve`` from a directory where no checkout is visible.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
import zipfile
from pathlib import Path

import pytest

from recover import resources
from recover.compiler import current_ontology, installed_output_path, is_stale

REPO = Path(__file__).resolve().parents[1]
FIXTURE_TTL = REPO / "tests" / "prolog" / "fixtures" / "ontothor.ttl"


# ------------------------------------------------------------------ the source tree
def test_resources_use_the_checkouts_top_level_folders() -> None:
    assert resources.from_source_tree()
    assert resources.data_root() == REPO
    assert resources.prolog_dir() == REPO / "prolog"
    assert resources.ontology_ttl_dir() == REPO / "ontology_ttl"
    assert resources.compiled_ontology() == REPO / "prolog" / "generated" / "ontothor.pl"


def test_resources_find_every_file_the_service_needs() -> None:
    files = resources.required_files()
    missing = [str(p) for p in files if not p.is_file()]
    assert not missing, missing
    names = {p.relative_to(REPO).as_posix() for p in files if REPO in p.parents}
    expected = {p.relative_to(REPO).as_posix() for p in (REPO / "prolog").glob("*.pl")}
    expected |= {p.relative_to(REPO).as_posix() for p in (REPO / "ontology_ttl").glob("*.ttl")}
    expected.add("prolog/generated/ontothor.pl")
    assert expected <= names, sorted(expected - names)
    assert (resources.static_dir() / "swagger-ui-bundle.js").is_file()


def test_the_bridge_and_the_kb_use_the_resources_module() -> None:
    from recover import kb
    from recover.bridge import PROLOG_DIR

    assert PROLOG_DIR == resources.prolog_dir()
    assert kb.ONTOLOGY_DIR == resources.ontology_ttl_dir()
    assert kb.COMPILED_ONTOLOGY == resources.compiled_ontology()


def test_the_clients_task_files_load_through_importlib_resources() -> None:
    from recover_client.tasks import TASK_IDS, load_task

    assert [load_task(t)["id"] for t in TASK_IDS] == list(TASK_IDS)


# ------------------------------------------------------------------ the wheel's file list
def _tracked_copy(dest: Path) -> Path:
    """The tracked files of the checkout copied to ``dest`` (a build never touches REPO)."""
    listed = subprocess.run(["git", "-C", str(REPO), "ls-files", "-z"], capture_output=True,
                            check=True, timeout=60).stdout.decode().split("\0")
    for rel in filter(None, listed):
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    return dest


def _build_wheel(tmp: Path, *, isolated: bool) -> Path:
    src = _tracked_copy(tmp / "src")
    out = tmp / "whl"
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(src)]
    if not isolated:
        cmd.insert(4, "--no-build-isolation")  # the test venv's setuptools: offline and fast
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    wheels = list(out.glob("recover-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory: pytest.TempPathFactory) -> set[str]:
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("needs the git checkout to list the tracked files")
    wheel = _build_wheel(tmp_path_factory.mktemp("wheel"), isolated=False)
    with zipfile.ZipFile(wheel) as zf:
        return set(zf.namelist())


def test_the_wheel_carries_prolog_and_ontology_ttl(wheel_names: set[str]) -> None:
    data = f"recover/{resources.DATA_PACKAGE_DIR}"
    want = {f"{data}/prolog/{p.name}" for p in (REPO / "prolog").glob("*.pl")}
    want |= {f"{data}/ontology_ttl/{p.name}" for p in (REPO / "ontology_ttl").glob("*.ttl")}
    want.add(f"{data}/prolog/generated/ontothor.pl")
    assert len(want) > 15
    assert want <= wheel_names, sorted(want - wheel_names)


def test_the_wheel_carries_both_packages_and_their_data(wheel_names: set[str]) -> None:
    for name in ("recover/__init__.py", "recover/resources.py", "recover/api/app.py",
                 "recover/static/swagger-ui-bundle.js", "recover_client/cli.py",
                 "recover_client/kitchen/world.py", "recover_client/generated/runner.py",
                 "recover_client/tasks/T1.json", "recover_client/tasks/T12.json"):
        assert name in wheel_names, name
    assert not any(n.startswith(("tests/", "bench/", "prolog/", "ontology_ttl/"))
                   for n in wheel_names), "only the two packages go to the top level"


# ------------------------------------------------------------------ no writes in site-packages
@pytest.fixture
def installed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[Path, Path, Path]:
    """A fake installed data root (the fixture Turtle and a stale compiled file) and a cache."""
    ttl = tmp_path / "site" / "ontology_ttl"
    ttl.mkdir(parents=True)
    shutil.copy(FIXTURE_TTL, ttl / "ontothor.ttl")
    shipped = tmp_path / "site" / "prolog" / "generated" / "ontothor.pl"
    shipped.parent.mkdir(parents=True)
    shipped.write_text(":- module(ontothor, [ot/3]).\n", encoding="utf-8")
    cache = tmp_path / "cache"
    monkeypatch.setattr(resources, "from_source_tree", lambda: False)
    monkeypatch.setattr(resources, "cache_dir", lambda: cache)
    return ttl, shipped, cache


def test_a_stale_installed_ontology_compiles_into_the_cache(
        installed: tuple[Path, Path, Path]) -> None:
    ttl, shipped, cache = installed
    before = shipped.read_bytes()
    out = current_ontology(ttl, shipped)
    assert out == installed_output_path(ttl) and cache in out.parents
    assert not is_stale(ttl, out)
    assert shipped.read_bytes() == before, "the installed file must never be rewritten"
    assert current_ontology(ttl, shipped) == out  # current now: not recompiled, same file


def test_a_current_installed_ontology_is_used_as_is(
        installed: tuple[Path, Path, Path]) -> None:
    ttl, shipped, cache = installed
    shutil.copy(REPO / "tests" / "prolog" / "fixtures" / "ontothor.pl", shipped)
    assert current_ontology(ttl, shipped) == shipped
    assert not cache.exists()


def test_from_a_checkout_the_shipped_file_itself_is_recompiled(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ttl = tmp_path / "ontology_ttl"
    ttl.mkdir()
    shutil.copy(FIXTURE_TTL, ttl / "ontothor.ttl")
    shipped = tmp_path / "prolog" / "generated" / "ontothor.pl"
    monkeypatch.setattr(resources, "from_source_tree", lambda: True)
    assert current_ontology(ttl, shipped) == shipped and not is_stale(ttl, shipped)


def test_the_cache_falls_back_to_tmp_when_the_home_cache_is_not_writable(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("x", encoding="utf-8")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))  # mkdir under a file fails, even as root
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)  # re-read TMPDIR
    got = resources.cache_dir()
    assert (tmp_path / "tmp") in got.parents and got.is_dir()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert resources.cache_dir() == tmp_path / "xdg" / "recover" / "ontology"


# ------------------------------------------------------------------ heavy: install and run
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _snapshot(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


@pytest.mark.heavy
def test_the_wheel_runs_from_a_fresh_venv_outside_the_checkout(tmp_path: Path) -> None:
    if shutil.which("git") is None or shutil.which("swipl") is None:
        pytest.skip("needs git and SWI-Prolog")
    wheel = _build_wheel(tmp_path, isolated=True)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    pip = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", str(wheel)],
                         capture_output=True, text=True, timeout=1800)
    assert pip.returncode == 0, pip.stdout + pip.stderr
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(HOME=str(tmp_path / "home"), XDG_CACHE_HOME=str(tmp_path / "cache"),
               RECOVER_DB=str(work / "recover.db"))
    py = str(venv / "bin" / "python")
    where = subprocess.run(
        [py, "-c", ("import json, recover, recover.resources as r; print(json.dumps("
                    "[recover.__file__, str(r.data_root()), r.from_source_tree()]))")],
        capture_output=True, text=True, timeout=120, cwd=work, env=env, check=True)
    module, data_root, from_tree = json.loads(where.stdout)
    assert str(venv) in module and not from_tree, where.stdout
    data = Path(data_root)
    before = _snapshot(data)

    run = subprocess.run(
        [str(venv / "bin" / "recover"), "run", "T2", "--inject", "DroppingAndBreakingObjFailure"],
        capture_output=True, text=True, timeout=600, cwd=work, env=env)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "DroppingAndBreakingObjFailure" in run.stdout and "completed ✓" in run.stdout

    port = _free_port()
    log = (tmp_path / "serve.log").open("w", encoding="utf-8")
    serve = subprocess.Popen(
        [str(venv / "bin" / "recover"), "serve", "--port", str(port), "--no-access-log"],
        cwd=work, env=env, stdout=log, stderr=subprocess.STDOUT, text=True)
    try:
        health = None
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and serve.poll() is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=5) as r:
                    health = json.loads(r.read())
                    break
            except OSError:
                time.sleep(0.5)
        assert health is not None, "no /healthz answer:\n" + (tmp_path / "serve.log").read_text()
        assert health["status"] == "ok" and health["knowledge_base"] is True, health
        # The descriptions come from the shipped Turtle (read by rdflib, not by Prolog).
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/v1/ontology/actions",
                                    timeout=30) as r:
            actions = json.loads(r.read())["actions"]
        assert actions and all(a["description"] for a in actions), actions[:2]
    finally:
        serve.terminate()
        try:
            serve.wait(timeout=30)
        except subprocess.TimeoutExpired:
            serve.kill()
            serve.wait(timeout=30)
        log.close()
    assert _snapshot(data) == before, "running from the wheel wrote inside site-packages"
