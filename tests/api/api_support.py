"""Helpers of the API tests: the cup episode, a tiny world for it, and a real server process.

The cup episode is the one of ``contract-check`` (a cup carried from the dining table to the
sink basin, dropped on the way when ``drop_at`` is set). :class:`CupWorld` plays the world:
it answers each action with the observation a robot would report, so an episode can be
driven by following the service's ``next_action`` — including its recovery plan.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import httpx

from recover.actions import string_safe

REPO = Path(__file__).resolve().parents[2]
CONTRACT_CHECK = REPO / ".." / "shared" / "contract-check"


def scene(cup: str, where: list[str] | None, held: str | None) -> dict[str, Any]:
    """The contract-check scene with one cup (``where`` = [relation, receptacle])."""
    objects = [
        {"id": cup, "class": "Cup", "states": ["clean", "empty"]},
        {"id": "diningtable_1", "class": "DiningTable", "states": []},
        {"id": "sinkbasin_1", "class": "SinkBasin", "states": []},
        {"id": "floor_1", "class": "Floor", "states": []},
    ]
    triples = [["sinkbasin_1", "near", "diningtable_1"]]
    if where:
        triples.append([cup, *where])
    triples.append([held or "nothing", "inside", "robot_gripper"])
    return {"objects": objects, "triples": triples}


def task(cup: str = "cup_4") -> dict[str, Any]:
    return {
        "name": "Cup to the sink",
        "goal": "The cup is in the sink basin.",
        "success": {"triples": [[cup, "inside", "sinkbasin_1"]]},
        "plan": [f"navigate_to_obj({cup})", f"pick_up({cup})", "navigate_to_obj(sinkbasin_1)",
                 f"put_in({cup}, sinkbasin_1)"] if string_safe(cup) else [
            {"name": "navigate_to_obj", "args": [cup]}, {"name": "pick_up", "args": [cup]},
            {"name": "navigate_to_obj", "args": ["sinkbasin_1"]},
            {"name": "put_in", "args": [cup, "sinkbasin_1"]}],
    }


class CupWorld:
    """A deterministic world for the cup episode; drops the cup at step ``drop_at``."""

    def __init__(self, cup: str = "cup_4", drop_at: int | None = None) -> None:
        self.cup = cup
        self.drop_at = drop_at
        self.where: list[str] | None = ["on_top_of", "diningtable_1"]
        self.held = False
        self.steps = 0

    def observation(self) -> dict[str, Any]:
        return scene(self.cup, None if self.held else self.where, self.cup if self.held else None)

    def act(self, action: dict[str, Any]) -> tuple[dict[str, Any], bool, str | None]:
        """Execute; return (observation, action_success, sound)."""
        self.steps += 1
        name, args = action["name"], action["args"]
        sound = None
        ok = True
        if name == "pick_up" and args == [self.cup] and not self.held:
            self.held, self.where, sound = True, None, "PickUpObjectSound"
        elif name in ("put_in", "put_on") and self.held and args[0] == self.cup:
            rel = "inside" if name == "put_in" else "on_top_of"
            self.held, self.where, sound = False, [rel, args[1]], "PutObjectSound"
        elif name == "navigate_to_obj":
            pass
        else:
            ok = False
        if self.drop_at is not None and self.steps == self.drop_at and self.held:
            self.held, self.where, sound = False, ["on_top_of", "floor_1"], "ObjectDropSound"
        return self.observation(), ok, sound


Post = Callable[[str, dict[str, Any]], dict[str, Any]]


def run_episode(post: Post, world: CupWorld, *, observe_first: bool = True,
                max_steps: int = 30, start: dict[str, Any] | None = None,
                stop_after: int | None = None) -> tuple[str, list[dict[str, Any]]]:
    """Create a session (or continue ``start``) and follow next_action; the verdicts."""
    if start is None:
        body: dict[str, Any] = {"task": task(world.cup)}
        if observe_first:
            body["observation"] = world.observation()
        session = post("/v1/sessions", body)
        sid, action = session["id"], session["next_action"]
    else:
        sid, action = start["id"], start["next_action"]
    verdicts: list[dict[str, Any]] = []
    while action is not None and len(verdicts) < max_steps:
        if stop_after is not None and len(verdicts) >= stop_after:
            break
        act = {"name": action["name"], "args": action["args"]}
        obs, ok, sound = world.act(act)
        body = {"action": act, "action_success": ok, "observation": obs}
        if sound:
            body["sound"] = sound
        v = post(f"/v1/sessions/{sid}/steps", body)
        verdicts.append(v)
        if v["done"]:
            break
        action = v["next_action"]
    return sid, verdicts


def comparable(verdict: dict[str, Any]) -> dict[str, Any]:
    """A verdict without what legitimately differs between runs (session id, timing)."""
    return {k: val for k, val in verdict.items() if k not in ("session_id", "latency_ms")}


# ---------------------------------------------------------------------------- servers
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def child_env(**extra: str) -> dict[str, str]:
    env = dict(os.environ)
    paths = [str(REPO / "service"), str(REPO / "clients")]
    if env.get("PYTHONPATH"):
        paths.append(env["PYTHONPATH"])
    env["PYTHONPATH"] = os.pathsep.join(paths)
    env.update(extra)
    return env


class Server:
    """``recover serve`` in a subprocess on a free loopback port."""

    def __init__(self, db: Path, *, api_key: str | None = None, **env: str) -> None:
        self.db = db
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        extra = {"RECOVER_DB": str(db), **env}
        if api_key:
            extra["RECOVER_API_KEY"] = api_key
        self.env = child_env(**extra)
        self.proc: subprocess.Popen[bytes] | None = None
        self.log = db.parent / f"server-{self.port}.log"

    def start(self, timeout: float = 90.0) -> Server:
        # The log goes to a file: a pipe nobody reads would block a chatty server.
        with open(self.log, "ab") as log:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "recover_client.cli", "serve", "--host", "127.0.0.1",
                 "--port", str(self.port), "--log-level", "warning", "--no-access-log"],
                env=self.env, stdout=log, stderr=subprocess.STDOUT,
            )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                err = self.log.read_text(errors="replace")[-4000:]
                raise RuntimeError(f"recover serve exited with {self.proc.returncode}:\n{err}")
            try:
                if httpx.get(self.url + "/healthz", timeout=1.0).status_code == 200:
                    return self
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        self.stop()
        raise RuntimeError("recover serve did not become healthy in time")

    def kill9(self) -> None:
        assert self.proc is not None
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=10)

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)

    def __enter__(self) -> Server:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


if TYPE_CHECKING:  # imported at call time: recover may not be importable yet
    from recover.settings import Settings


def make_settings(tmp: Path, **overrides: Any) -> Settings:
    """Settings on a temporary database (shared by conftest and the test modules)."""
    from recover.settings import Settings

    return Settings(db=str(tmp / "recover.db"), **overrides)
