"""A real PostgreSQL server for tests: ``initdb`` + ``pg_ctl`` in a temporary directory.

Why a real server: the PostgreSQL store's guarantees (one winner per seq under the row
lock, cascading deletes, reconnecting after the server went away) are properties of the
server, which no fake would have. Debian's PostgreSQL 15 is installed by ``make test``;
where its binaries are missing, the tests that need it are *skipped* with a message saying
so (and nothing else is).

Use it from a conftest.py::

    sys.path.insert(0, str(TESTS_DIR))          # tests/ itself
    from pg_support import pg_server, pg_url    # noqa: F401  (pytest fixtures)

``pg_server`` is one server for the whole pytest session (started on first use, stopped at
the end, even when several conftests import the fixture); ``pg_url`` is a fresh, empty
database on it per test, dropped afterwards. :class:`PgServer` can also be started on its
own (``with PgServer.start_new() as server: …``) for a test that stops or restarts it.

As root (initdb refuses root), the server runs as the ``postgres`` user via ``runuser``, in a
directory that user owns; otherwise it runs as the current user.
"""

from __future__ import annotations

import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

#: The user that runs the server when the tests run as root.
PG_USER = "postgres"

#: Settings that make a throw-away test server fast. They give up durability across a
#: *server* crash (never across a closed connection); a test that kills the server and
#: expects its data back starts one with ``fast=False``.
FAST_OPTIONS: tuple[str, ...] = ("-c", "fsync=off", "-c", "full_page_writes=off",
                                 "-c", "synchronous_commit=off")


def find_bindir() -> Path | None:
    """The directory holding ``initdb`` and ``pg_ctl`` (the newest Debian one first)."""
    candidates: list[str] = sorted(glob.glob("/usr/lib/postgresql/*/bin"),
                                   key=lambda p: int(Path(p).parent.name)
                                   if Path(p).parent.name.isdigit() else 0, reverse=True)
    pg_config = shutil.which("pg_config")
    if pg_config:
        try:
            candidates.append(subprocess.run([pg_config, "--bindir"], capture_output=True,
                                             text=True, timeout=10).stdout.strip())
        except (OSError, subprocess.SubprocessError):
            pass
    on_path = shutil.which("pg_ctl")
    if on_path:
        candidates.append(str(Path(on_path).resolve().parent))
    for c in candidates:
        if c and (Path(c) / "initdb").is_file() and (Path(c) / "pg_ctl").is_file() \
                and (Path(c) / "postgres").is_file():
            return Path(c)
    return None


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listened on a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class PgServer:
    """One PostgreSQL server in its own directory, on 127.0.0.1:``port``, trust auth.

    ``url(db)`` is a libpq URL for the superuser ``postgres``; :meth:`create_database` makes
    an empty database per test. :meth:`stop` / :meth:`start` keep the data and the port
    (a restart, as a server that went away and came back); :meth:`destroy` removes it all.
    """

    def __init__(self, bindir: Path, *, fast: bool = True) -> None:
        self.bindir = bindir
        self.fast = fast
        self.as_root = os.geteuid() == 0
        self.root = Path(tempfile.mkdtemp(prefix="recover-pg-"))
        self.data = self.root / "data"
        self.log = self.root / "server.log"
        self.port = free_port()
        self.running = False
        self._started = False  # once started, the port is part of every URL handed out
        if self.as_root:
            try:
                user = pwd.getpwnam(PG_USER)
            except KeyError:
                shutil.rmtree(self.root, ignore_errors=True)
                raise RuntimeError(f"running as root, but there is no '{PG_USER}' user to run "
                                   "PostgreSQL as (initdb refuses root)") from None
            os.chown(self.root, user.pw_uid, user.pw_gid)
        self._run("initdb", "-D", str(self.data), "-A", "trust", "-U", "postgres",
                  "-E", "UTF8", "--locale=C", "--no-sync", timeout=180)

    @classmethod
    def start_new(cls, *, fast: bool = True) -> PgServer:
        """Init and start a server, or skip the calling test when PostgreSQL is missing."""
        bindir = find_bindir()
        if bindir is None:
            pytest.skip("PostgreSQL server binaries (initdb, pg_ctl) not found: install "
                        "Debian's postgresql package (make test does) to run these tests")
        server = cls(bindir, fast=fast)
        try:
            server.start()
        except BaseException:
            server.destroy()
            raise
        return server

    # -- processes -------------------------------------------------------------------------
    def _run(self, tool: str, *args: str, timeout: float = 120) -> str:
        cmd = [str(self.bindir / tool), *args]
        if self.as_root:
            cmd = ["runuser", "-u", PG_USER, "--", *cmd]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                              cwd=self.root)
        if done.returncode != 0:
            log = self.log.read_text(errors="replace")[-2000:] if self.log.exists() else ""
            raise RuntimeError(f"{tool} failed ({done.returncode}): {done.stderr.strip()}"
                               f"\n{done.stdout.strip()}\n{log}")
        return done.stdout

    def start(self) -> None:
        """Start (or start again) the server and wait until it accepts connections.

        A port another process took meanwhile makes the first start pick another one."""
        options = ["-p", str(self.port), "-k", str(self.root),
                   "-c", "listen_addresses=127.0.0.1", "-c", "max_connections=200",
                   "-c", "shared_buffers=16MB", *(FAST_OPTIONS if self.fast else ())]
        for attempt in range(3):
            try:
                self._run("pg_ctl", "-D", str(self.data), "-l", str(self.log), "-w",
                          "-t", "120", "-o", " ".join(options), "start", timeout=180)
                self.running = self._started = True
                return
            except RuntimeError:
                if attempt == 2 or self._started:
                    raise
                self.port = free_port()
                options[1] = str(self.port)

    def stop(self, mode: str = "fast") -> None:
        """Stop the server (``fast``: disconnect clients; ``immediate``: as a crash)."""
        if self.running:
            self._run("pg_ctl", "-D", str(self.data), "-m", mode, "-w", "-t", "120", "stop",
                      timeout=180)
            self.running = False

    def destroy(self) -> None:
        """Stop the server and delete its directory."""
        try:
            self.stop("immediate")
        finally:
            shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> PgServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()

    # -- databases -------------------------------------------------------------------------
    def url(self, dbname: str = "postgres") -> str:
        """A libpq URL of ``dbname`` for the superuser (trust auth: no password)."""
        return f"postgresql://postgres@127.0.0.1:{self.port}/{dbname}"

    def admin(self, dbname: str = "postgres") -> Any:
        """An autocommit psycopg connection as the superuser (close it, or use ``with``)."""
        import psycopg

        return psycopg.connect(self.url(dbname), autocommit=True, connect_timeout=10)

    def create_database(self, name: str | None = None) -> str:
        """Create an empty database (a fresh name unless given) and return its URL."""
        name = name or f"t_{uuid.uuid4().hex[:12]}"
        with self.admin() as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def drop_database(self, name: str) -> None:
        """Drop a database, disconnecting whoever is still connected to it."""
        with self.admin() as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')

    def terminate(self, dbname: str) -> int:
        """Cut every client connection to ``dbname`` (as a network failure or a server
        restart would, without stopping the server); returns how many were cut."""
        with self.admin() as conn:
            rows = conn.execute(
                "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                "WHERE datname = %s AND pid <> pg_backend_pid()", (dbname,)).fetchall()
        return sum(1 for (ok,) in rows if ok)


# -- the session-wide server, shared by every conftest that imports the fixtures ----------
_shared: PgServer | None = None
_users = 0


@pytest.fixture(scope="session")
def pg_server() -> Iterator[PgServer]:
    """One PostgreSQL server for the pytest session (skips where PostgreSQL is missing)."""
    global _shared, _users
    if _shared is None:
        _shared = PgServer.start_new()
    _users += 1
    try:
        yield _shared
    finally:
        _users -= 1
        if _users == 0 and _shared is not None:
            _shared.destroy()
            _shared = None


@pytest.fixture
def pg_url(pg_server: PgServer) -> Iterator[str]:
    """A fresh, empty database on the session's server (dropped after the test)."""
    url = pg_server.create_database()
    yield url
    pg_server.drop_database(url.rsplit("/", 1)[1])
