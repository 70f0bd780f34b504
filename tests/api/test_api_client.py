"""recover_client: the typed client (in-process and over a socket) and the controller loop."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

import recover_client
from api_support import CupWorld, Server, make_settings, task
from recover.api.app import create_app
from recover_client import (
    APIError,
    Controller,
    NotFound,
    RecoverClient,
    RecoverError,
    TransportError,
    Unauthorized,
    ValidationFailed,
)


@pytest.fixture(scope="module")
def rc(module_tmp: Path) -> Iterator[RecoverClient]:
    with RecoverClient(app=create_app(make_settings(module_tmp / "client"))) as c:
        yield c


def test_public_api_of_the_package() -> None:
    assert {"RecoverClient", "Controller", "RecoverError", "APIError", "NotFound",
            "Unauthorized", "ValidationFailed"} <= set(recover_client.__all__)
    assert issubclass(NotFound, APIError) and issubclass(APIError, RecoverError)


def test_every_endpoint_in_process(rc: RecoverClient) -> None:
    assert rc.healthz()["status"] == "ok"
    assert "recover_up" in rc.metrics()
    assert "paths" in rc.openapi()
    world = CupWorld()
    s = rc.create_session(task(), observation=world.observation())
    assert s["next_action"] is not None and s["next_action"]["text"] == "navigate_to_obj(cup_4)"
    obs, ok, sound = world.act(s["next_action"])
    v = rc.step(s["id"], s["next_action"], observation=obs, action_success=ok, sound=sound)
    assert v["status"] == "success" and v["step"] == 1
    assert rc.observe(s["id"], obs)["step"] == 1
    assert rc.get_session(s["id"])["steps"] == 1
    assert [e["kind"] for e in rc.events(s["id"])] == ["step", "observation"]
    assert any(x["id"] == s["id"] for x in rc.list_sessions(limit=1000)["sessions"])
    assert rc.class_info("Mug")
    assert isinstance(rc.sounds(), list)
    rc.delete_session(s["id"])
    with pytest.raises(NotFound) as err:
        rc.get_session(s["id"])
    assert err.value.status == 404 and err.value.code == "session_not_found"


def test_errors_are_typed_exceptions(rc: RecoverClient) -> None:
    s = rc.create_session(task())
    with pytest.raises(ValidationFailed) as err:
        rc.step(s["id"], "teleport(cup_4)", observation=CupWorld().observation())
    assert err.value.status == 422 and "pick_up" in err.value.details["accepted"]
    with pytest.raises(NotFound):
        rc.class_info("NoSuchClass")


def test_api_key_and_transport_errors(tmp_path: Path) -> None:
    app = create_app(make_settings(tmp_path, api_key="k"))
    with RecoverClient(app=app) as anonymous:
        with pytest.raises(Unauthorized):
            anonymous.list_sessions()
    with RecoverClient(app=create_app(make_settings(tmp_path, api_key="k")), api_key="k") as c:
        assert c.list_sessions()["total"] == 0
    with RecoverClient("http://127.0.0.1:9", timeout=2) as dead:  # nothing listens on port 9
        with pytest.raises(TransportError):
            dead.healthz()


def test_over_a_real_socket(tmp_path: Path) -> None:
    with Server(tmp_path / "s.db") as server, RecoverClient(server.url) as c:
        s = c.create_session(task(), observation=CupWorld().observation())
        assert c.get_session(s["id"])["id"] == s["id"]


# ---------------------------------------------------------------------------- controller
@dataclass
class _Result:
    metadata: Mapping[str, Any]
    success: bool
    error_message: str | None
    sound: str | None


class CupEnv:
    """An Environment over CupWorld that reports explicit observations."""

    def __init__(self, drop_at: int | None = None) -> None:
        self.drop_at = drop_at
        self.world = CupWorld(drop_at=drop_at)

    def reset(self, task: Any) -> Mapping[str, Any]:
        self.world = CupWorld(drop_at=self.drop_at)
        return self.world.observation()

    def step(self, action: Mapping[str, Any]) -> _Result:
        obs, ok, sound = self.world.act(dict(action))
        return _Result(obs, ok, None if ok else "cannot", sound)

    def check_success(self, success: Any) -> bool:
        return self.world.where == ["inside", "sinkbasin_1"] and not self.world.held


def test_controller_runs_a_clean_episode(rc: RecoverClient) -> None:
    seen: list[int] = []
    result = Controller(rc, CupEnv(), to_observation=lambda m: m,
                        on_step=lambda step, i: seen.append(i)).run(task())
    assert result.completed and not result.detected and not result.recovered
    assert seen == [1, 2, 3, 4] and result.stopped == "done"
    assert result.steps[0].action == {"name": "navigate_to_obj", "args": ["cup_4"]}
    assert result.cost["llm_calls"] == 0


def test_controller_adopts_the_recovery(rc: RecoverClient) -> None:
    result = Controller(rc, CupEnv(drop_at=3), to_observation=lambda m: m).run(task())
    assert result.detected and result.recovered and result.completed
    assert result.steps[2].response["failures"][0]["class"] == "DroppingObjFailure"
    assert [s.action["name"] for s in result.steps[3:5]] == ["navigate_to_obj", "pick_up"]
    d = result.to_dict()
    assert set(d) >= {"task", "steps", "detected", "recovered", "completed"}
    assert d["steps"][2]["response"]["status"] == "failure"


def test_controller_stops_at_the_step_bound(rc: RecoverClient) -> None:
    result = Controller(rc, CupEnv(), to_observation=lambda m: m, max_steps=2).run(task())
    assert len(result.steps) == 2 and result.stopped == "step_bound" and not result.completed
