"""One suite for every Store backend: SQLite and PostgreSQL must behave the same.

Each test taking ``backend`` runs on a SQLite file and on a real PostgreSQL database
(conftest.py). Covered: every Store method, the errors, atomicity, two writers on one session
(exactly one wins each seq; the loser retries from the new state; nothing lost or
duplicated), persistence across reopen, and — PostgreSQL only — URLs, unreachable servers,
bounded waits and reconnecting after the connection or the server went away.
"""

from __future__ import annotations

import threading
import time
from collections import Counter
from typing import Any

import pytest

from pg_support import PgServer
from recover.store import (
    DatabaseUnusable,
    EventRecord,
    PostgresStore,
    SessionExistsError,
    SessionGoneError,
    SessionRecord,
    SQLiteStore,
    StaleSessionError,
    Store,
    StoreWriteError,
    open_store,
)
from store_support import Backend

#: Strings that must come back byte for byte (and never be read as SQL or Prolog).
NASTY = "ünï ☃ \ud800 \x00 '); DROP TABLE sessions; -- '),halt,(' \\ \"q\""


def _rec(sid: str = "s1", at: float = 1.0, **doc: Any) -> SessionRecord:
    return SessionRecord(sid, at, at, 0, {"task": {"name": "t"}, **doc}, {"remaining": []})


def _ev(sid: str, seq: int, **data: Any) -> EventRecord:
    return EventRecord(sid, seq, "step", 100.0 + seq, data)


def _append(store: Store, sid: str, seq: int, **data: Any) -> None:
    store.append_event(_ev(sid, seq, **data), state={"after": seq}, expected_seq=seq - 1)


# ------------------------------------------------------------------ the protocol, the dispatch
def test_open_store_gives_the_backend_and_it_implements_the_protocol(backend: Backend) -> None:
    store = backend.open()
    assert isinstance(store, Store)
    assert isinstance(store, SQLiteStore if backend.name == "sqlite" else PostgresStore)
    assert store.ping()


# ------------------------------------------------------------------ sessions
def test_create_and_get_round_trip_every_character(backend: Backend) -> None:
    store = backend.open()
    rec = SessionRecord("s1", 1.25, 1.5, 0, {"task": {"name": NASTY}, "n": [1, 2.5, None]},
                        {"remaining": [NASTY], "cost": {"usd": 0.125}})
    store.create_session(rec)
    got = store.get_session("s1")
    assert got == rec
    assert store.get_session("s2") is None
    assert store.get_session(NASTY) is None  # a NUL in an id names no session (not an error)


def test_a_taken_id_is_refused_and_the_first_session_kept(backend: Backend) -> None:
    store = backend.open()
    store.create_session(_rec("s1", first=True))
    with pytest.raises(SessionExistsError):
        store.create_session(_rec("s1", first=False))
    got = store.get_session("s1")
    assert got is not None and got.doc["first"] is True


def test_list_is_newest_first_with_the_total_and_pages(backend: Backend) -> None:
    store = backend.open()
    assert store.list_sessions(limit=10, offset=0) == ([], 0)
    for i in range(5):
        store.create_session(_rec(f"s{i}", at=float(i)))
    store.create_session(_rec("s3b", at=3.0))  # a tie on created_at: ordered by id
    page, total = store.list_sessions(limit=3, offset=0)
    assert total == 6 and [r.id for r in page] == ["s4", "s3", "s3b"]
    page, total = store.list_sessions(limit=3, offset=3)
    assert total == 6 and [r.id for r in page] == ["s2", "s1", "s0"]
    assert store.list_sessions(limit=3, offset=6) == ([], 6)


def test_a_corrupt_row_is_skipped_not_fatal(backend: Backend) -> None:
    store = backend.open()
    store.create_session(_rec("good", at=1.0))
    _append(store, "good", 1, ok=1)
    backend.sql("INSERT INTO {sessions}(id, created_at, updated_at, seq, doc, state) "
                "VALUES ('bad', 2, 2, 0, '{not json', '{}')")
    backend.sql("INSERT INTO {events}(session_id, seq, kind, at, data) "
                "VALUES ('good', 2, 'step', 3, '{not json')")
    page, total = store.list_sessions(limit=10, offset=0)
    assert [r.id for r in page] == ["good"] and total == 2
    assert store.get_session("bad") is None
    assert [e.seq for e in store.events("good")] == [1]
    assert store.event_at("good", 2) is None


# ------------------------------------------------------------------ appends
def test_append_replaces_the_state_and_logs_the_event(backend: Backend) -> None:
    store = backend.open()
    store.create_session(_rec())
    store.append_event(EventRecord("s1", 1, "observation", 7.5, {"text": NASTY}),
                       state={"remaining": ["x"], "text": NASTY}, expected_seq=0)
    _append(store, "s1", 2, i=2)
    got = store.get_session("s1")
    assert got is not None
    assert got.seq == 2 and got.state == {"after": 2} and got.updated_at == 102.0
    assert got.created_at == 1.0 and got.doc == _rec().doc  # the doc is written once
    events = store.events("s1")
    assert [(e.seq, e.kind) for e in events] == [(1, "observation"), (2, "step")]
    assert events[0] == EventRecord("s1", 1, "observation", 7.5, {"text": NASTY})


def test_append_errors_leave_nothing_behind(backend: Backend) -> None:
    store = backend.open()
    store.create_session(_rec())
    _append(store, "s1", 1)
    with pytest.raises(StaleSessionError):  # a second writer that also read seq 0
        store.append_event(_ev("s1", 1, late=True), state={"late": True}, expected_seq=0)
    with pytest.raises(StaleSessionError):  # one that thinks the session is further on
        store.append_event(_ev("s1", 6), state={"late": True}, expected_seq=5)
    with pytest.raises(SessionGoneError):
        store.append_event(_ev("nope", 1), state={}, expected_seq=0)
    with pytest.raises(SessionGoneError):
        store.append_event(_ev(NASTY, 1), state={}, expected_seq=0)
    with pytest.raises(ValueError):
        store.append_event(_ev("s1", 3), state={}, expected_seq=1)  # seq != expected + 1
    got = store.get_session("s1")
    assert got is not None and got.seq == 1 and got.state == {"after": 1}
    assert [e.data for e in store.events("s1")] == [{}]


def test_an_append_that_fails_midway_changes_neither_event_nor_state(backend: Backend) -> None:
    """Atomicity: the event insert fails *after* the state update ran; both are undone."""
    store = backend.open()
    store.create_session(_rec())
    _append(store, "s1", 1)
    if backend.name == "sqlite":
        backend.sql("CREATE TRIGGER boom BEFORE INSERT ON events WHEN NEW.data LIKE '%boom%' "
                    "BEGIN SELECT RAISE(ABORT, 'boom'); END")
    else:
        backend.sql("CREATE FUNCTION boom() RETURNS trigger LANGUAGE plpgsql AS $$ BEGIN "
                    "IF NEW.data LIKE '%%boom%%' THEN RAISE EXCEPTION 'boom'; END IF; "
                    "RETURN NEW; END $$")
        backend.sql("CREATE TRIGGER boom BEFORE INSERT ON {events} "
                    "FOR EACH ROW EXECUTE FUNCTION boom()")
    with pytest.raises(StoreWriteError, match="boom"):
        store.append_event(_ev("s1", 2, x="boom"), state={"after": 2}, expected_seq=1)
    got = store.get_session("s1")
    assert got is not None and got.seq == 1 and got.state == {"after": 1}
    assert [e.seq for e in store.events("s1")] == [1]
    _append(store, "s1", 2, x="fine")  # the store is still usable
    assert [e.seq for e in store.events("s1")] == [1, 2]


# ------------------------------------------------------------------ reading the log
def test_events_event_at_and_events_since(backend: Backend) -> None:
    store = backend.open()
    for sid in ("a", "b"):
        store.create_session(_rec(sid))
    for seq in range(1, 6):
        _append(store, "a", seq, i=seq)
    _append(store, "b", 1, i=-1)
    assert [e.data["i"] for e in store.events("a")] == [1, 2, 3, 4, 5]
    assert store.events("zzz") == [] and store.events(NASTY) == []

    hit = store.event_at("a", 3)
    assert hit == EventRecord("a", 3, "step", 103.0, {"i": 3})
    assert store.event_at("b", 1) == EventRecord("b", 1, "step", 101.0, {"i": -1})
    for sid, seq in (("a", 0), ("a", 6), ("a", -1), ("b", 2), ("zzz", 1), (NASTY, 1)):
        assert store.event_at(sid, seq) is None, (sid, seq)

    assert [e.seq for e in store.events_since("a", 0)] == [1, 2, 3, 4, 5]
    assert [e.seq for e in store.events_since("a", 3)] == [4, 5]
    assert store.events_since("a", 5) == [] and store.events_since("a", 99) == []
    assert store.events_since("zzz", 0) == [] and store.events_since(NASTY, 0) == []
    assert store.events_since("a", 3) == store.events("a")[3:]


def test_event_at_is_one_index_lookup(backend: Backend) -> None:
    """``event_at`` must stay cheap on a long log: the (session_id, seq) key is used."""
    store = backend.open()
    store.create_session(_rec("a"))
    for seq in range(1, 4):
        _append(store, "a", seq)
    query = "SELECT * FROM {events} WHERE session_id = %s AND seq = %s"
    if backend.name == "sqlite":
        plan = " ".join(str(r) for r in backend.sql("EXPLAIN QUERY PLAN " + query, ("a", 2)))
        assert "PRIMARY KEY" in plan and "SCAN" not in plan, plan
    else:
        import psycopg

        with psycopg.connect(backend.target, autocommit=True) as conn:
            conn.execute("SET enable_seqscan = off")  # a 3-row table would be scanned anyway
            plan = " ".join(r[0] for r in conn.execute(
                "EXPLAIN " + query.format(events="recover_events"), ("a", 2)).fetchall())
        assert "Index" in plan and "recover_events_pkey" in plan, plan


# ------------------------------------------------------------------ delete
def test_delete_cascades_and_the_id_can_be_reused(backend: Backend) -> None:
    store = backend.open()
    store.create_session(_rec("s1"))
    store.create_session(_rec("s2"))
    for seq in (1, 2):
        _append(store, "s1", seq)
    _append(store, "s2", 1)
    assert store.delete_session("s1") is True
    assert store.delete_session("s1") is False and store.delete_session(NASTY) is False
    assert store.get_session("s1") is None
    assert store.events("s1") == [] and store.event_at("s1", 1) is None
    assert backend.sql("SELECT count(*) FROM {events} WHERE session_id = 's1'") == [(0,)]
    with pytest.raises(SessionGoneError):
        _append(store, "s1", 3)
    assert [e.seq for e in store.events("s2")] == [1]  # the other session is untouched
    assert store.list_sessions(limit=10, offset=0)[1] == 1
    store.create_session(_rec("s1"))  # a new session under the old id starts empty
    assert store.events("s1") == []
    _append(store, "s1", 1, fresh=True)
    assert [e.data for e in store.events("s1")] == [{"fresh": True}]


# ------------------------------------------------------------------ persistence
def test_everything_survives_close_and_reopen(backend: Backend) -> None:
    store = backend.open()
    store.create_session(_rec("s1", text=NASTY))
    for seq in (1, 2, 3):
        _append(store, "s1", seq, text=NASTY)
    before = (store.get_session("s1"), store.events("s1"), store.list_sessions(limit=5, offset=0))
    store.close()
    again = backend.open()
    assert (again.get_session("s1"), again.events("s1"),
            again.list_sessions(limit=5, offset=0)) == before
    _append(again, "s1", 4)  # and the log goes on where it stopped
    assert [e.seq for e in again.events_since("s1", 2)] == [3, 4]


def test_a_second_store_sees_the_first_ones_writes_at_once(backend: Backend) -> None:
    one, two = backend.open(), backend.open()
    one.create_session(_rec("s1"))
    _append(one, "s1", 1)
    got = two.get_session("s1")
    assert got is not None and got.seq == 1
    _append(two, "s1", 2)
    assert [e.seq for e in one.events_since("s1", 1)] == [2]
    assert two.delete_session("s1") and one.get_session("s1") is None


def test_a_closed_store_is_reported_down(backend: Backend) -> None:
    store = backend.open()
    assert store.ping() is True
    store.close()
    assert store.ping() is False
    assert backend.open().ping() is True  # the database itself is fine


def test_a_newer_schema_is_refused_with_one_line(backend: Backend) -> None:
    backend.open().close()
    backend.sql("UPDATE {meta} SET value = '99' WHERE key = 'schema_version'")
    with pytest.raises(DatabaseUnusable) as err:
        backend.open()
    assert isinstance(err.value, SystemExit) and "schema 99 > 1" in str(err.value)
    assert "\n" not in str(err.value.code)


# ------------------------------------------------------------------ concurrency
def test_two_stores_racing_for_one_seq_exactly_one_wins(backend: Backend) -> None:
    """Both writers read seq k and append k+1 at the same moment, 30 rounds: every round
    has one winner and one StaleSessionError, and the log holds the winners only."""
    one, two = backend.open(), backend.open()
    one.create_session(_rec("s1"))
    winners: list[str] = []
    for k in range(30):
        barrier = threading.Barrier(2)
        outcome: dict[str, str] = {}

        def race(name: str, store: Store, k: int = k, barrier: threading.Barrier = barrier,
                 outcome: dict[str, str] = outcome) -> None:
            barrier.wait()
            try:
                store.append_event(_ev("s1", k + 1, by=name), state={"by": name},
                                   expected_seq=k)
                outcome[name] = "won"
            except StaleSessionError:
                outcome[name] = "stale"

        threads = [threading.Thread(target=race, args=(n, s)) for n, s in
                   (("one", one), ("two", two))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=60)
        assert sorted(outcome.values()) == ["stale", "won"], (k, outcome)
        winners.append(next(n for n, o in outcome.items() if o == "won"))
    events = one.events("s1")
    assert [e.seq for e in events] == list(range(1, 31))
    assert [e.data["by"] for e in events] == winners
    got = two.get_session("s1")
    assert got is not None and got.seq == 30 and got.state == {"by": winners[-1]}


def test_writers_that_retry_after_a_stale_append_lose_and_duplicate_nothing(
        backend: Backend) -> None:
    """Four threads on two stores append 15 events each to one session, re-reading the
    session after every StaleSessionError: 60 events, each exactly once, seq 1..60."""
    stores = [backend.open(), backend.open()]
    stores[0].create_session(_rec("s1"))
    per_writer, writers = 15, 4
    stale = Counter[int]()
    errors: list[BaseException] = []
    start = threading.Barrier(writers)

    def writer(w: int) -> None:
        store = stores[w % 2]
        try:
            start.wait()
            for i in range(per_writer):
                while True:
                    rec = store.get_session("s1")
                    assert rec is not None
                    try:
                        store.append_event(_ev("s1", rec.seq + 1, w=w, i=i),
                                           state={"last": [w, i]}, expected_seq=rec.seq)
                        break
                    except StaleSessionError:
                        stale[w] += 1
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(w,)) for w in range(writers)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not errors, errors
    events = stores[1].events("s1")
    assert [e.seq for e in events] == list(range(1, writers * per_writer + 1))
    pairs = [(e.data["w"], e.data["i"]) for e in events]
    assert sorted(pairs) == sorted((w, i) for w in range(writers) for i in range(per_writer))
    for w in range(writers):  # each writer's own events are in its order
        assert [i for (ww, i) in pairs if ww == w] == list(range(per_writer))
    got = stores[0].get_session("s1")
    assert got is not None and got.seq == len(events)
    assert got.state == {"last": [events[-1].data["w"], events[-1].data["i"]]}


def test_one_store_is_safe_from_many_threads(backend: Backend) -> None:
    store = backend.open()
    for t in range(6):
        store.create_session(_rec(f"s{t}"))
    errors: list[BaseException] = []

    def work(t: int) -> None:
        try:
            for i in range(20):
                store.append_event(_ev(f"s{t}", i + 1, i=i), state={"i": i}, expected_seq=i)
                assert store.event_at(f"s{t}", i + 1) is not None
                store.list_sessions(limit=2, offset=0)
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(t,)) for t in range(6)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=120)
    assert not errors, errors
    for t in range(6):
        assert [e.data["i"] for e in store.events(f"s{t}")] == list(range(20))


# ------------------------------------------------------------------ opening: URLs and files
def test_open_store_refuses_other_urls_with_one_line() -> None:
    with pytest.raises(DatabaseUnusable) as err:
        open_store("mysql://root:secret@db/recover")
    text = str(err.value.code)
    assert "not supported" in text and "secret" not in text and "\n" not in text


def test_a_bad_postgres_url_is_one_line_without_the_password() -> None:
    with pytest.raises(DatabaseUnusable) as err:
        open_store("postgresql://u:hunter2@127.0.0.1/db?nonsense=1")
    text = str(err.value.code)
    assert "not a valid PostgreSQL URL" in text and "hunter2" not in text and "\n" not in text


def test_an_unreachable_server_is_one_line_at_once() -> None:
    from pg_support import free_port

    url = f"postgresql://postgres:hunter2@127.0.0.1:{free_port()}/recover"
    t0 = time.monotonic()
    with pytest.raises(DatabaseUnusable) as err:
        open_store(url)
    assert time.monotonic() - t0 < 30  # connect_timeout bounds it (refused: immediate)
    text = str(err.value.code)
    assert text.startswith("recover: cannot use the session database postgresql://postgres:***@")
    assert "hunter2" not in text and "\n" not in text and "PostgreSQL server runs" in text


def test_a_missing_database_is_one_line(pg_server: PgServer) -> None:
    with pytest.raises(DatabaseUnusable, match='database "nope_nope" does not exist'):
        open_store(pg_server.url("nope_nope"))


# ------------------------------------------------------------------ PostgreSQL: connection loss
def test_a_cut_connection_is_a_write_error_then_a_reconnect(pg_server: PgServer,
                                                            pg_url: str) -> None:
    store = open_store(pg_url)
    try:
        store.create_session(_rec("s1"))
        _append(store, "s1", 1)
        dbname = pg_url.rsplit("/", 1)[1]
        assert pg_server.terminate(dbname) >= 1
        with pytest.raises(StoreWriteError):
            _append(store, "s1", 2)  # nothing acknowledged ...
        _append(store, "s1", 2)  # ... so the retry on the new connection appends it
        assert [e.seq for e in store.events("s1")] == [1, 2]
        pg_server.terminate(dbname)
        with pytest.raises(StoreWriteError):  # a read too: 503, not a 500
            store.get_session("s1")
        got = store.get_session("s1")
        assert got is not None and got.seq == 2
        pg_server.terminate(dbname)
        assert store.ping() is False  # the probe sees the cut connection ...
        assert store.ping() is True  # ... and the next one a new connection that writes
    finally:
        store.close()


def test_a_server_that_goes_away_and_comes_back(tmp_path: Any) -> None:
    """Stopped server: every call is a StoreWriteError and ping is False, quickly; started
    again: the same store object works on, with every session (fsync on: a real restart)."""
    with PgServer.start_new(fast=False) as server:
        url = server.create_database("recover")
        store = open_store(url)
        try:
            store.create_session(_rec("s1"))
            _append(store, "s1", 1)
            server.stop()
            t0 = time.monotonic()
            with pytest.raises(StoreWriteError):
                _append(store, "s1", 2)
            with pytest.raises(StoreWriteError):
                store.list_sessions(limit=1, offset=0)
            assert store.ping() is False
            assert time.monotonic() - t0 < 30
            server.start()
            assert store.ping() is True
            _append(store, "s1", 2)
            got = store.get_session("s1")
            assert got is not None and got.seq == 2
            assert [e.seq for e in store.events("s1")] == [1, 2]
        finally:
            store.close()


def test_a_row_held_by_another_writer_is_waited_for_boundedly(pg_url: str) -> None:
    """A transaction elsewhere that holds the session row past the statement timeout makes
    the append fail with StoreWriteError (503) instead of hanging; then it goes through."""
    import psycopg

    store = PostgresStore(pg_url, statement_timeout_s=0.5)
    try:
        store.create_session(_rec("s1"))
        with psycopg.connect(pg_url) as other:  # not autocommit: the lock is held
            other.execute("SELECT 1 FROM recover_sessions WHERE id = 's1' FOR UPDATE")
            t0 = time.monotonic()
            with pytest.raises(StoreWriteError):
                _append(store, "s1", 1)
            assert time.monotonic() - t0 < 10
            other.rollback()
        _append(store, "s1", 1)
        assert [e.seq for e in store.events("s1")] == [1]
    finally:
        store.close()


def test_a_user_without_create_rights_runs_on_an_existing_schema(pg_url: str) -> None:
    """Created once (by an administrator or a first start), the schema is not touched
    again: a role that may only read and write the tables opens the store and works."""
    import psycopg

    open_store(pg_url).close()
    with psycopg.connect(pg_url, autocommit=True) as admin:
        admin.execute("DROP ROLE IF EXISTS recover_app")
        admin.execute("CREATE ROLE recover_app LOGIN")
        admin.execute("REVOKE CREATE ON SCHEMA public FROM PUBLIC")
        admin.execute("GRANT SELECT, INSERT, UPDATE, DELETE ON recover_meta, recover_sessions, "
                      "recover_events TO recover_app")
    app_url = pg_url.replace("postgresql://postgres@", "postgresql://recover_app@")
    try:
        store = open_store(app_url)
        try:
            store.create_session(_rec("s1"))
            _append(store, "s1", 1)
            assert store.ping() and store.delete_session("s1")
        finally:
            store.close()
        with psycopg.connect(pg_url, autocommit=True) as admin:  # an empty database: refused
            admin.execute("DROP TABLE recover_events, recover_sessions, recover_meta")
        with pytest.raises(DatabaseUnusable, match="permission denied"):
            open_store(app_url)
    finally:
        with psycopg.connect(pg_url, autocommit=True) as admin:
            admin.execute("DROP OWNED BY recover_app")
            admin.execute("DROP ROLE recover_app")


def test_two_stores_create_the_schema_together(pg_url: str) -> None:
    """Replicas starting at the same moment on an empty database all open it."""
    opened: list[Store] = []
    errors: list[BaseException] = []
    barrier = threading.Barrier(4)

    def start() -> None:
        try:
            barrier.wait()
            opened.append(open_store(pg_url))
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=start) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    try:
        assert not errors and len(opened) == 4, errors
    finally:
        for s in opened:
            s.close()
