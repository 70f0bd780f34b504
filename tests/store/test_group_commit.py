"""SQLiteStore's group commit and its ``synchronous`` setting (RECOVER_DB_SYNCHRONOUS).

Why these tests: appends that arrive while another one commits are written together in one
transaction (one fsync). That must not change what any caller sees: each returns only once
its own append is on disk, each keeps its own seq check (a stale, vanished or failing append
fails alone), and a batch really is one commit. The batches are made deterministic by holding
the store's connection lock while the appends queue up behind it.
"""

from __future__ import annotations

import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from recover.settings import Settings
from recover.store import (
    EventRecord,
    SessionGoneError,
    SessionRecord,
    SQLiteStore,
    StaleSessionError,
    StoreWriteError,
    open_store,
)


def _rec(sid: str) -> SessionRecord:
    return SessionRecord(sid, 1.0, 1.0, 0, {"task": {"name": "t"}}, {"remaining": []})


def _ev(sid: str, seq: int, **data: Any) -> EventRecord:
    return EventRecord(sid, seq, "step", 100.0 + seq, data)


def _on_disk(path: Path, sid: str) -> list[int]:
    """The seqs of ``sid`` as a *different* connection reads them from the file."""
    conn = sqlite3.connect(path)
    try:
        return [r[0] for r in conn.execute(
            "SELECT seq FROM events WHERE session_id = ? ORDER BY seq", (sid,))]
    finally:
        conn.close()


def _queued_behind_the_lock(store: SQLiteStore, jobs: dict[str, tuple[EventRecord, int]],
                            ) -> dict[str, BaseException | None]:
    """Start one thread per job while the connection lock is held, wait until every append
    is queued, release: the first thread to get the lock commits them all as one batch.
    Each thread checks, right after its append returned, that another connection sees it."""
    outcome: dict[str, BaseException | None] = {}
    seen: dict[str, list[int]] = {}

    def run(name: str, event: EventRecord, expected: int) -> None:
        try:
            store.append_event(event, state={"by": name}, expected_seq=expected)
            outcome[name] = None
            seen[name] = _on_disk(Path(store.path), event.session_id)
        except BaseException as exc:  # noqa: BLE001 - asserted by the caller
            outcome[name] = exc

    threads = [threading.Thread(target=run, args=(name, ev, exp))
               for name, (ev, exp) in jobs.items()]
    with store._lock:
        for t in threads:
            t.start()
        deadline = time.monotonic() + 30
        while len(store._queue) < len(jobs):
            assert time.monotonic() < deadline, "the appends did not queue up"
            time.sleep(0.001)
    for t in threads:
        t.join(timeout=60)
    for name, (ev, _) in jobs.items():
        if outcome[name] is None:  # durable when it returned: on disk for a new connection
            assert ev.seq in seen[name], (name, seen[name])
    return outcome


@pytest.mark.parametrize("synchronous", ["FULL", "NORMAL"])
def test_queued_appends_to_many_sessions_commit_once_and_all_are_durable(
        tmp_path: Path, synchronous: str) -> None:
    store = SQLiteStore(tmp_path / "g.db", synchronous=synchronous)  # type: ignore[arg-type]
    sids = [f"s{i}" for i in range(12)]
    for sid in sids:
        store.create_session(_rec(sid))
    commits = store.commits
    outcome = _queued_behind_the_lock(store, {sid: (_ev(sid, 1, who=sid), 0) for sid in sids})
    assert outcome == dict.fromkeys(sids)
    assert store.commits == commits + 1 and store.appends == len(sids)  # one batch, one commit
    store.close()
    again = SQLiteStore(tmp_path / "g.db")
    for sid in sids:
        got = again.get_session(sid)
        assert got is not None and got.seq == 1 and got.state == {"by": sid}
        assert [e.data for e in again.events(sid)] == [{"who": sid}]
    again.close()


def test_a_stale_or_gone_append_fails_alone_and_its_batch_mates_commit(tmp_path: Path) -> None:
    store = SQLiteStore(tmp_path / "g.db")
    for sid in ("a", "b", "c", "d"):
        store.create_session(_rec(sid))
    store.append_event(_ev("b", 1), state={"first": True}, expected_seq=0)
    outcome = _queued_behind_the_lock(store, {
        "a": (_ev("a", 1), 0),
        "b-stale": (_ev("b", 1, late=True), 0),  # b is at seq 1 already
        "c": (_ev("c", 1), 0),
        "gone": (_ev("nope", 1), 0),
        "d": (_ev("d", 1), 0),
    })
    assert isinstance(outcome["b-stale"], StaleSessionError)
    assert isinstance(outcome["gone"], SessionGoneError)
    assert {k: v for k, v in outcome.items() if v is None} == {"a": None, "c": None, "d": None}
    for sid in ("a", "c", "d"):
        assert _on_disk(tmp_path / "g.db", sid) == [1]
    got = store.get_session("b")  # the stale append changed nothing
    assert got is not None and got.seq == 1 and got.state == {"first": True}
    assert [e.data for e in store.events("b")] == [{}]
    store.close()


def test_two_appends_of_one_session_in_a_batch_are_checked_in_order(tmp_path: Path) -> None:
    """Two writers that both read seq 0 land in one batch: exactly one wins, as without
    batching; a third that read seq 1 may follow the winner in the same batch."""
    store = SQLiteStore(tmp_path / "g.db")
    store.create_session(_rec("s"))
    outcome = _queued_behind_the_lock(store, {
        "one": (_ev("s", 1, by="one"), 0),
        "two": (_ev("s", 1, by="two"), 0),
    })
    assert sorted(type(v).__name__ for v in outcome.values()) == ["NoneType",
                                                                   "StaleSessionError"]
    winner = next(k for k, v in outcome.items() if v is None)
    assert [e.data["by"] for e in store.events("s")] == [winner]
    store.close()


def test_a_failing_insert_fails_its_append_only(tmp_path: Path) -> None:
    """A statement that fails inside the batch (here a trigger) is undone to its savepoint:
    neither its event nor its state is written, and the others commit."""
    store = SQLiteStore(tmp_path / "g.db")
    for sid in ("a", "b", "c"):
        store.create_session(_rec(sid))
    conn = sqlite3.connect(tmp_path / "g.db")
    conn.execute("CREATE TRIGGER boom BEFORE INSERT ON events WHEN NEW.data LIKE '%boom%' "
                 "BEGIN SELECT RAISE(ABORT, 'boom'); END")
    conn.commit()
    conn.close()
    outcome = _queued_behind_the_lock(store, {
        "a": (_ev("a", 1), 0), "b": (_ev("b", 1, x="boom"), 0), "c": (_ev("c", 1), 0)})
    assert outcome["a"] is None and outcome["c"] is None
    assert isinstance(outcome["b"], StoreWriteError) and "boom" in str(outcome["b"])
    got = store.get_session("b")
    assert got is not None and got.seq == 0 and got.state == {"remaining": []}
    assert store.events("b") == [] and [e.seq for e in store.events("a")] == [1]
    store.append_event(_ev("b", 1, x="fine"), state={}, expected_seq=0)  # still usable
    store.close()


def test_a_batch_that_cannot_commit_fails_every_append_and_keeps_nothing(
        tmp_path: Path) -> None:
    """When the transaction itself fails (here: the store was closed under the queue),
    every queued append raises StoreWriteError; none returns as if written."""
    store = SQLiteStore(tmp_path / "g.db")
    for sid in ("a", "b"):
        store.create_session(_rec(sid))
    store._conn.close()
    outcome = _queued_behind_the_lock(store, {"a": (_ev("a", 1), 0), "b": (_ev("b", 1), 0)})
    assert all(isinstance(v, StoreWriteError) for v in outcome.values()), outcome
    assert _on_disk(tmp_path / "g.db", "a") == [] and _on_disk(tmp_path / "g.db", "b") == []


def test_many_threads_many_steps_lose_and_duplicate_nothing(tmp_path: Path) -> None:
    """Unforced batching under real contention: 16 threads × 25 appends on FULL."""
    store = SQLiteStore(tmp_path / "g.db")
    for t in range(16):
        store.create_session(_rec(f"s{t}"))
    errors: list[BaseException] = []

    def work(t: int) -> None:
        try:
            for i in range(25):
                store.append_event(_ev(f"s{t}", i + 1, i=i), state={"i": i}, expected_seq=i)
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(t,)) for t in range(16)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=120)
    assert not errors, errors
    assert store.appends == 16 * 25 and 1 <= store.commits <= store.appends
    for t in range(16):
        assert [e.data["i"] for e in store.events(f"s{t}")] == list(range(25))
    store.close()


# ------------------------------------------------------------------ RECOVER_DB_SYNCHRONOUS
def test_synchronous_is_full_by_default_and_normal_on_request(tmp_path: Path) -> None:
    for given, want in ((None, 2), ("FULL", 2), ("NORMAL", 1)):  # PRAGMA's numbers
        store = (open_store(tmp_path / "d.db") if given is None
                 else open_store(tmp_path / "d.db", synchronous=given))  # type: ignore[arg-type]
        assert isinstance(store, SQLiteStore)
        assert store._conn.execute("PRAGMA synchronous").fetchone()[0] == want
        store.close()
    with pytest.raises(ValueError):
        SQLiteStore(tmp_path / "d.db", synchronous="OFF; DROP TABLE x")  # type: ignore[arg-type]


def test_the_setting_reads_the_environment_and_refuses_other_values(
        monkeypatch: pytest.MonkeyPatch) -> None:
    assert Settings().db_synchronous == "FULL"
    monkeypatch.setenv("RECOVER_DB_SYNCHRONOUS", "NORMAL")
    assert Settings().db_synchronous == "NORMAL"
    monkeypatch.setenv("RECOVER_DB_SYNCHRONOUS", "OFF")
    with pytest.raises(ValueError):
        Settings()


def test_the_app_opens_its_store_with_the_setting(tmp_path: Path) -> None:
    from fastapi.testclient import TestClient

    from recover.api.app import create_app

    settings = Settings(db=str(tmp_path / "app.db"), db_synchronous="NORMAL")
    with TestClient(create_app(settings)) as client:
        store = client.app.state.store  # type: ignore[attr-defined]
        assert isinstance(store, SQLiteStore) and store.synchronous == "NORMAL"
        assert store._conn.execute("PRAGMA synchronous").fetchone()[0] == 1
