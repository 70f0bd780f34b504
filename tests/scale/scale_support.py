"""Helpers of the scale-out tests: real ``recover serve`` processes, nginx, one episode.

Why real processes: what is tested is what several processes sharing one database do — two
workers appending to one session, a replica catching up with what another one logged, a
replica killed with SIGKILL — and none of that exists inside one process (each process has
its own Prolog; the store's sequence check is the only thing they share).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx

from api_support import child_env, free_port  # one copy: tests/api/api_support.py

REPO = Path(__file__).resolve().parents[2]
NGINX_CONF = REPO / "docker" / "nginx.conf"

#: The episode every test runs: a paper task with an injected failure (``make run``).
TASK, FAILURE, SEED = "T2", "DroppingAndBreakingObjFailure", 0




def wait_healthy(url: str, proc: subprocess.Popen[bytes] | None, log: Path,
                 timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc is not None and proc.poll() is not None:
            raise RuntimeError(f"{proc.args!r} exited with {proc.returncode}:\n"
                               + log.read_text(errors="replace")[-4000:])
        try:
            if httpx.get(url + "/healthz", timeout=2.0).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    raise RuntimeError(f"{url} did not become healthy in {timeout:.0f} s")


class Serve:
    """``recover serve`` on a free loopback port, its access log in a file (which requests
    it served is what tells a test which replica holds a session)."""

    def __init__(self, db: str, log_dir: Path, *, workers: int = 1, name: str = "serve",
                 port: int | None = None) -> None:
        self.db, self.workers = db, workers
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log = log_dir / f"{name}-{self.port}.log"
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self) -> Serve:
        with open(self.log, "ab") as log:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "recover_client.cli", "serve", "--host", "127.0.0.1",
                 "--port", str(self.port), "--workers", str(self.workers),
                 "--log-level", "info", "--access-log"],
                # unbuffered: the access log is read while the server runs
                env=child_env(RECOVER_DB=self.db, PYTHONUNBUFFERED="1"), stdout=log,
                stderr=subprocess.STDOUT)
        try:
            wait_healthy(self.url, self.proc, self.log)
        except BaseException:
            self.stop()
            raise
        return self

    @property
    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def served(self, session_id: str) -> int:
        """How many requests of ``session_id`` this server answered (its access log)."""
        text = self.log.read_text(errors="replace") if self.log.exists() else ""
        return len(re.findall(rf'"(?:GET|POST) /v1/sessions/{session_id}[/ ]', text))

    def kill9(self) -> None:
        """SIGKILL, as a crash: no shutdown, no flush (its workers die with it)."""
        assert self.proc is not None
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=10)

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)


def find_nginx() -> str | None:
    for candidate in (shutil.which("nginx"), "/usr/sbin/nginx"):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return candidate
    return None


def nginx_conf(upstreams: Sequence[int], listen: int, prefix: Path) -> str:
    """docker/nginx.conf with its upstream servers on the given loopback ports, ``listen``
    on a loopback port, and its pid and temporary files under ``prefix`` (nothing else of
    the file changes: the hash, the retries, the timeouts are the ones compose runs)."""
    text = NGINX_CONF.read_text()
    servers = re.findall(r"^(\s*)server\s+recover-\d+:8000(.*);$", text, flags=re.M)
    assert len(servers) == len(upstreams) == 2, servers
    for i, port in enumerate(upstreams, start=1):
        text, n = re.subn(rf"server\s+recover-{i}:8000", f"server 127.0.0.1:{port}", text)
        assert n == 1
    text, n = re.subn(r"listen\s+8000;", f"listen 127.0.0.1:{listen};", text)
    assert n == 1
    text, n = re.subn(r"^pid\s+\S+;", f"pid {prefix / 'nginx.pid'};", text, flags=re.M)
    assert n == 1
    temp = "\n".join(f"    {kind}_temp_path {prefix / kind};"
                     for kind in ("client_body", "proxy", "fastcgi", "uwsgi", "scgi"))
    text = text.replace("http {\n", "http {\n" + temp + "\n", 1)
    if os.geteuid() == 0:  # nginx's workers would run as `nobody`, unable to use prefix/
        text = "user root;\n" + text
    return text


class Nginx:
    """The real nginx with :func:`nginx_conf`, in the foreground (``daemon off``)."""

    def __init__(self, binary: str, upstreams: Sequence[int], prefix: Path) -> None:
        self.binary, self.prefix = binary, prefix
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        prefix.mkdir(parents=True, exist_ok=True)
        self.conf = prefix / "nginx.conf"
        self.conf.write_text(nginx_conf(upstreams, self.port, prefix))
        self.log = prefix / "nginx.log"
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self) -> Nginx:
        with open(self.log, "ab") as log:
            self.proc = subprocess.Popen(
                [self.binary, "-p", str(self.prefix), "-c", str(self.conf), "-e", "stderr",
                 "-g", "daemon off;"], stdout=log, stderr=subprocess.STDOUT)
        wait_healthy(self.url, self.proc, self.log, timeout=30)
        return self

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)


# ---------------------------------------------------------------------------- the episode
def run_episode(client: Any, on_step: Callable[[Any, int], None] | None = None) -> Any:
    """The paper task with its injected failure through the unchanged Controller and the
    embedded kitchen (deterministic: same seed, same world)."""
    from recover_client.cli import _load_episode, _make_env
    from recover_client.controller import Controller

    task, faults, _ = _load_episode(TASK, FAILURE, SEED)
    env = _make_env([{k: v for k, v in f.items() if k != "cli"} for f in faults], SEED)
    return Controller(client, env, on_step=on_step).run(task)


def comparable(verdict: dict[str, Any]) -> dict[str, Any]:
    """A verdict without what legitimately differs between runs (session id, timing)."""
    return {k: v for k, v in verdict.items() if k not in ("session_id", "latency_ms")}


def reference_verdicts(tmp: Path) -> list[dict[str, Any]]:
    """The same episode through one in-process server on SQLite (no replicas)."""
    from recover.api.app import create_app
    from recover.settings import Settings
    from recover_client.client import RecoverClient

    with RecoverClient(app=create_app(Settings(db=str(tmp / "reference.db")))) as client:
        result = run_episode(client)
    assert result.detected and result.completed, result
    return [comparable(s.response) for s in result.steps]


def logged(url: str, session_id: str) -> list[dict[str, Any]]:
    """The session's event log as a server reads it from the database."""
    r = httpx.get(f"{url}/v1/sessions/{session_id}/events", timeout=30)
    r.raise_for_status()
    events: list[dict[str, Any]] = r.json()["events"]
    return events


@contextmanager
def serving(db: str, logs: Path, names: Sequence[str]) -> Iterator[list[Serve]]:
    """`recover serve` processes (one worker each) on one database, stopped however the block ends."""
    servers = [Serve(db, logs, name=n) for n in names]
    try:
        for s in servers:
            s.start()
        yield servers
    finally:
        for s in servers:
            s.stop()
