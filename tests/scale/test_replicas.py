"""Two replicas on one PostgreSQL: alternating requests, nginx in front, a replica killed.

The topology of docker/compose.yaml without Docker: a real PostgreSQL server
(tests/pg_support.py), two `recover serve` on loopback ports, and the real nginx running
docker/nginx.conf with only its addresses rewritten (scale_support.nginx_conf). The episode is
a paper task with an injected failure, run by the unchanged Controller; its verdicts must
equal those of one in-process server on SQLite, and every acknowledged step must be in the
log exactly once — also when the replica that holds the session is killed with SIGKILL in
the middle of the episode (through nginx, and with the client's own list of URLs).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import httpx
import pytest
from scale_support import (
    Nginx,
    Serve,
    comparable,
    find_nginx,
    logged,
    reference_verdicts,
    run_episode,
    serving,
)

from recover_client.client import RecoverClient

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

#: The SIGKILL comes after this many steps of the 17 (mid-episode, after the failure).
KILL_AFTER = 5


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    return reference_verdicts(tmp_path_factory.mktemp("reference"))


@pytest.fixture(scope="module")
def pg_db(pg_server: Any) -> Iterator[str]:
    url = pg_server.create_database()
    yield url
    pg_server.drop_database(url.rsplit("/", 1)[1])


@pytest.fixture(scope="module")
def replicas(pg_db: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[list[Serve]]:
    """Two replicas on one PostgreSQL database; a test that kills one gets it restarted
    (on its port) by :func:`alive`."""
    with serving(pg_db, tmp_path_factory.mktemp("replicas"), ["recover-1", "recover-2"]) as servers:
        yield servers


@pytest.fixture
def alive(replicas: list[Serve]) -> list[Serve]:
    for s in replicas:
        if not s.alive:
            s.start()
    return replicas


class Alternate(httpx.BaseTransport):
    """Request i goes to port i % 2 (whatever the URL said)."""

    def __init__(self, ports: Sequence[int]) -> None:
        self.ports, self.n = list(ports), 0
        self.inner = httpx.HTTPTransport()

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        request.url = request.url.copy_with(port=self.ports[self.n % len(self.ports)])
        self.n += 1
        return self.inner.handle_request(request)

    def close(self) -> None:
        self.inner.close()


def _check_log(url: str, result: Any, reference: list[dict[str, Any]]) -> None:
    """The verdicts are the reference's, and the log holds each acknowledged step once."""
    assert [comparable(s.response) for s in result.steps] == reference
    events = logged(url, result.session_id)
    assert [e["seq"] for e in events] == list(range(1, len(reference) + 1))
    assert [e["verdict"] for e in events] == [s.response for s in result.steps]


def test_alternating_replicas_give_one_servers_verdicts(
        alive: list[Serve], reference: list[dict[str, Any]]) -> None:
    a, b = alive
    transport = Alternate([a.port, b.port])
    with RecoverClient(a.url, transport=transport) as client:
        result = run_episode(client)
    assert transport.n >= len(reference) + 2  # create, every step, the cost: both served
    assert a.served(result.session_id) > 3 and b.served(result.session_id) > 3
    _check_log(b.url, result, reference)


def _kill_holder(replicas: list[Serve], session_id: str) -> Serve:
    """SIGKILL the replica that served the session's requests so far."""
    holder = max(replicas, key=lambda s: s.served(session_id))
    assert holder.served(session_id) >= KILL_AFTER
    holder.kill9()
    return holder


def test_nginx_moves_the_session_when_its_replica_dies(
        alive: list[Serve], reference: list[dict[str, Any]], tmp_path: Path) -> None:
    binary = find_nginx()
    if binary is None:
        pytest.skip("nginx is not installed (make test installs it from apt)")
    nginx = Nginx(binary, [s.port for s in alive], tmp_path / "nginx").start()
    killed: list[Serve] = []
    try:
        with RecoverClient(nginx.url) as client:
            def on_step(step: Any, n: int) -> None:
                if n == KILL_AFTER:
                    killed.append(_kill_holder(alive, step.response["session_id"]))

            result = run_episode(client, on_step=on_step)
        assert killed, "the episode ended before the kill"
        survivor = next(s for s in alive if s is not killed[0])
        assert survivor.served(result.session_id) > 0  # it took the session over
        _check_log(survivor.url, result, reference)
    finally:
        nginx.stop()


def test_the_clients_url_list_moves_on_when_its_replica_dies(
        alive: list[Serve], reference: list[dict[str, Any]]) -> None:
    with RecoverClient([s.url for s in alive]) as client:
        def on_step(step: Any, n: int) -> None:
            if n == KILL_AFTER:
                first = alive[0]
                assert client.base_url == first.url
                first.kill9()

        result = run_episode(client, on_step=on_step)
        assert client.base_url == alive[1].url
    _check_log(alive[1].url, result, reference)
