"""`recover serve --workers N`: several processes, each with its own Prolog, on one database.

The kernel hands each connection to whichever worker accepts it, so one session's requests
land on both workers; every worker serves any session, catching up from the log.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest
from http_bench import episode
from scale_support import Serve, child_env, comparable, logged, reference_verdicts, run_episode

from recover.settings import Settings, default_workers
from recover_client.cli import CLIError, _serve_workers
from recover_client.client import RecoverClient

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _workers(*, flag: int | None, **settings: object) -> int:
    return _serve_workers(argparse.Namespace(workers=flag), Settings(**settings))  # type: ignore[arg-type]


def test_how_many_workers(tmp_path: Path) -> None:
    db = str(tmp_path / "x.db")
    assert _workers(flag=None, db=db) == default_workers() >= 1  # one per core
    assert _workers(flag=None, db=db, workers=3) == 3             # RECOVER_WORKERS
    assert _workers(flag=2, db=db, workers=3) == 2                # --workers wins
    assert _workers(flag=None, db=":memory:") == 1                # private to a process
    assert _workers(flag=1, db=":memory:") == 1
    for flag, env in ((2, None), (None, 3)):  # asked for, by the flag or RECOVER_WORKERS
        with pytest.raises(CLIError, match=f"--workers {flag or env} needs a database"):
            _workers(flag=flag, db=":memory:", workers=env)


def test_more_than_one_worker_on_memory_is_refused_in_one_line() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "recover_client.cli", "serve", "--workers", "2"],
        env=child_env(RECOVER_DB=":memory:"), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("recover serve: --workers 2 needs a "
                                                   "database the workers share"), done.stderr


def _pids(log: Path) -> set[int]:
    return {int(p) for p in re.findall(r"Started server process \[(\d+)\]",
                                       log.read_text(errors="replace"))}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_two_workers_serve_one_session(tmp_path: Path) -> None:
    """Two workers on one SQLite file: concurrent requests of one session are each logged
    once, an episode gives a single server's verdicts, and the workers die with a killed
    supervisor (nothing keeps the port)."""
    reference = reference_verdicts(tmp_path)
    serve = Serve(str(tmp_path / "sessions.db"), tmp_path, workers=2).start()
    try:
        deadline = time.monotonic() + 60
        while len(_pids(serve.log)) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        pids = _pids(serve.log)
        assert len(pids) == 2, serve.log.read_text()[-2000:]

        session, steps = episode("cup_9")
        sid = httpx.post(serve.url + "/v1/sessions", json=session, timeout=60).json()["id"]
        answers: list[httpx.Response] = []
        lock, barrier = threading.Lock(), threading.Barrier(8)

        def post() -> None:
            barrier.wait()
            with httpx.Client(timeout=120) as c:  # one connection each: both workers get some
                r = c.post(f"{serve.url}/v1/sessions/{sid}/observations",
                           json={"observation": steps[0]["observation"]})
            with lock:
                answers.append(r)

        threads = [threading.Thread(target=post) for _ in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=120)
        assert [r.status_code for r in answers] == [200] * 8, [r.text[:200] for r in answers]
        events = logged(serve.url, sid)
        assert [e["seq"] for e in events] == list(range(1, 9))
        for r in answers:
            assert [e["verdict"] for e in events].count(r.json()) == 1

        with RecoverClient(serve.url) as client:
            result = run_episode(client)
        assert [comparable(s.response) for s in result.steps] == reference
        assert len(logged(serve.url, result.session_id)) == len(reference)
    finally:
        serve.kill9()
    deadline = time.monotonic() + 10
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in pids), "a worker outlived its killed supervisor"
