"""Detection performance: RECOVER's Prolog rules against the paper's SPARQL-over-OwlReady2 engine.

Why: issue 6 asks whether replacing the paper's engine (SPARQL rules over an OwlReady2
ontology, applied after every observation) by SWI-Prolog pays off, and whether the two say the
same thing. This script answers both on the same recorded episodes, in one process:

1. **Agreement.** Short episodes with each of the five failures injected (a drop while
   navigating, an egg in a closed fridge, an occupied coffee machine, a dirty mug under the
   coffee machine, a dirty apple served on a plate, a pick-up without navigation) and a clean
   one are replayed into Prolog (``recover.kb.KnowledgeBase``, one ``step`` per action with the
   plan's next action as the remaining plan, recovery off) and into both SPARQL forms
   (``bench/sparql_baseline.py``). Per step, the classes each reports among the five
   (Prolog's more specific classes mapped up through the ontology: a DroppingAndBreaking is a
   DroppingObjFailure) are compared and every disagreement is printed.
2. **Cost per step** (store the action event and its observation, then detect) as the
   history grows: one long clean history made by repeating an 11-step pick-and-place cycle
   that returns the kitchen to its start, in a ~20-object scene. Per-step time is the median
   over a window of steps taken when the history holds 10, 100, 1,000 and 10,000 action
   events. Between windows the SPARQL store is filled by storing only (detection does not
   change the store) and its SQLite statistics are refreshed (``ANALYZE``, untimed: the
   planner's best case); Prolog runs every step fully (it has no store-only call). The
   whole-ontology SPARQL form is stopped once one window's median passes
   ``--whole-cap-s`` (default 1 s per step) or its time budget runs out; where it stopped is
   printed.
3. **Ratios and growth**: Prolog vs each SPARQL form at each length, and each engine's
   per-step time relative to its own 10-event figure (flat = 1.0×).
4. ``POST /v1/sessions/{id}/steps`` end-to-end latency over HTTP: the service under uvicorn
   on 127.0.0.1 in a thread, 200 steps of the cycle (``--no-http`` skips it).

The scenes are synthesised here (a small deterministic kitchen simulator with INTERNALS §3's
conventions: ``near`` within a station, ``[nothing, inside, robot_gripper]`` for an empty
gripper), so the benchmark needs neither the embedded kitchen nor the service. Figures are
printed, never asserted: ``python bench/detection_bench.py [--max-events N] [--json FILE]``.
Bounded to about three minutes on two cores by default.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from sparql_baseline import (  # noqa: E402  (the script runs from any working directory)
    FIVE_CLASSES,
    RecordedEpisode,
    RecordedStep,
    SparqlDetector,
)

__all__ = [
    "MiniKitchen",
    "PrologEngine",
    "agreement",
    "clean_cycle",
    "injected_episodes",
    "long_history",
    "main",
]

Action = dict[str, Any]


def act(name: str, *args: str) -> Action:
    """An action in the KB's dict form."""
    return {"name": name, "args": list(args)}


# --------------------------------------------------------------------------------------------
# A tiny deterministic kitchen, only to synthesise observations


@dataclass
class _Obj:
    id: str
    cls: str
    station: str | None
    support: str | None = None
    rel: str = "on_top_of"
    states: set[str] = field(default_factory=set)


# Receptacles that hold one object (OntoThor's SingleSlot): a second put there is refused.
_SINGLE_SLOT = {"CoffeeMachine", "Microwave", "Toaster", "StoveBurner"}


class MiniKitchen:
    """The kitchen as observations: objects by station, one gripper, faults on request.

    Not the embedded kitchen (``recover_client.kitchen``): a few dozen lines that produce
    observations with the same conventions, so the engines can be compared without the
    service. Actions that cannot run leave the world unchanged (as AI2-THOR does).
    """

    def __init__(self, objects: Iterable[_Obj]) -> None:
        self.objects = {o.id: o for o in objects}
        self.held: str | None = None
        self.at: str | None = None

    # ------------------------------------------------------------ perception
    def observation(self) -> dict[str, Any]:
        objs = [
            {"id": o.id, "class": o.cls, "states": sorted(o.states)}
            for o in sorted(self.objects.values(), key=lambda o: o.id)
        ]
        triples: list[list[str]] = []
        for o in sorted(self.objects.values(), key=lambda o: o.id):
            if o.id == self.held:
                triples.append([o.id, "inside", "robot_gripper"])
            elif o.support:
                triples.append([o.id, o.rel, o.support])
        by_station: dict[str, list[str]] = {}
        for o in self.objects.values():
            if o.station and o.id != self.held:
                by_station.setdefault(o.station, []).append(o.id)
        for ids in by_station.values():
            ids.sort()
            for i, a in enumerate(ids):
                for b in ids[i + 1 :]:
                    triples.append([a, "near", b])
        if self.held is None:
            triples.append(["nothing", "inside", "robot_gripper"])
        return {"objects": objs, "triples": triples}

    # ------------------------------------------------------------ physics
    def _station_of(self, oid: str) -> str | None:
        return self.objects[oid].station if oid in self.objects else None

    def _reachable(self, oid: str) -> bool:
        if oid == self.held:
            return True
        return self.at is not None and self._station_of(oid) == self._station_of(self.at)

    def _enclosed(self, oid: str) -> bool:
        cur = self.objects[oid]
        for _ in range(6):
            if cur.support is None:
                return False
            sup = self.objects[cur.support]
            if cur.rel == "inside" and "closed" in sup.states:
                return True
            cur = sup
        return False

    def _occupied(self, rid: str, by_other_than: str) -> bool:
        r = self.objects[rid]
        return r.cls in _SINGLE_SLOT and any(
            o.support == rid and o.id != by_other_than for o in self.objects.values()
        )

    def apply(self, action: Mapping[str, Any], fault: str | None = None) -> tuple[dict[str, Any], bool]:
        """Execute one action (``fault``: ``"drop"`` or ``"no_effect"``); observation, success."""
        name, args = action["name"], list(action["args"])
        ok = self._apply(name, args) if fault != "no_effect" else False
        if fault == "drop" and self.held is not None:
            dropped = self.objects[self.held]
            dropped.support, dropped.rel, dropped.station = "floor_1", "on_top_of", None
            self.held = None
        return self.observation(), ok

    def _apply(self, name: str, args: list[str]) -> bool:
        o = args[0] if args else None
        if name == "navigate_to_obj":
            if o == self.held:
                return False
            self.at = o
            return True
        target = args[1] if name in ("put_in", "put_on", "pour") else o
        if target is None or not self._reachable(target):
            return False
        obj = self.objects[o] if o in self.objects else None
        if obj is None:
            return False
        if name == "pick_up":
            if self.held is not None or self._enclosed(o):
                return False
            self.held, obj.support, obj.station = o, None, None
            return True
        if name in ("put_in", "put_on"):
            r = args[1]
            if self.held != o or self._occupied(r, o) or (name == "put_in" and "closed" in self.objects[r].states):
                return False
            obj.support, obj.rel, obj.station = r, "inside" if name == "put_in" else "on_top_of", self._station_of(r)
            self.held = None
            return True
        if name in ("open_obj", "close_obj"):
            want, other = ("open", "closed") if name == "open_obj" else ("closed", "open")
            if want in obj.states:
                return False
            obj.states.discard(other)
            obj.states.add(want)
            return True
        if name in ("toggle_on", "toggle_off"):
            want, other = ("toggled_on", "toggled_off") if name == "toggle_on" else ("toggled_off", "toggled_on")
            if want in obj.states:
                return False
            obj.states.discard(other)
            obj.states.add(want)
            if name == "toggle_on" and obj.cls == "CoffeeMachine":
                for c in self.objects.values():
                    if c.support == o and "empty" in c.states:
                        c.states.discard("empty")
                        c.states.add("filled_with_coffee")
            return True
        return False


def kitchen_scene(**overrides: set[str]) -> list[_Obj]:
    """A ~20-object kitchen in five stations; ``overrides`` replace states by object id."""
    objs = [
        _Obj("countertop_1", "CounterTop", "counter"),
        _Obj("mug_1", "Mug", "counter", "countertop_1", states={"clean", "empty"}),
        _Obj("coffeemachine_1", "CoffeeMachine", "counter", "countertop_1", states={"toggled_off"}),
        _Obj("bread_1", "Bread", "counter", "countertop_1", states={"clean"}),
        _Obj("knife_1", "Knife", "counter", "countertop_1"),
        _Obj("toaster_1", "Toaster", "counter", "countertop_1", states={"toggled_off"}),
        _Obj("diningtable_1", "DiningTable", "table"),
        _Obj("plate_1", "Plate", "table", "diningtable_1", states={"clean"}),
        _Obj("cup_1", "Cup", "table", "diningtable_1", states={"clean", "empty"}),
        _Obj("apple_1", "Apple", "table", "diningtable_1", states={"clean"}),
        _Obj("fridge_1", "Fridge", "fridge", states={"closed"}),
        _Obj("egg_1", "Egg", "fridge", "fridge_1", "inside", states={"clean"}),
        _Obj("tomato_1", "Tomato", "fridge", "fridge_1", "inside", states={"clean"}),
        _Obj("sinkbasin_1", "SinkBasin", "sink"),
        _Obj("faucet_1", "Faucet", "sink", states={"toggled_off"}),
        _Obj("stoveburner_1", "StoveBurner", "stove", states={"toggled_off"}),
        _Obj("pan_1", "Pan", "stove", "stoveburner_1", states={"clean"}),
        _Obj("cabinet_1", "Cabinet", "stove", states={"closed"}),
        _Obj("bowl_1", "Bowl", "stove", "cabinet_1", "inside", states={"clean", "empty"}),
        _Obj("floor_1", "Floor", None),
    ]
    for o in objs:
        if o.id in overrides:
            o.states = set(overrides[o.id])
    return objs


def record(
    name: str,
    plan: Sequence[Action],
    *,
    faults: Mapping[int, str] | None = None,
    scene: list[_Obj] | None = None,
    moves: Callable[[MiniKitchen], None] | None = None,
    labels: Mapping[int, Iterable[str]] | None = None,
) -> RecordedEpisode:
    """Run ``plan`` in the mini kitchen and record every step with the plan's next action."""
    k = MiniKitchen(scene or kitchen_scene())
    if moves:
        moves(k)
    initial = k.observation()
    steps = []
    for i, a in enumerate(plan, start=1):
        obs, ok = k.apply(a, (faults or {}).get(i))
        steps.append(RecordedStep(
            action=a, observation=obs, action_success=ok,
            next_action=plan[i] if i < len(plan) else None,
        ))
    return RecordedEpisode(name, initial, tuple(steps), {k_: frozenset(v) for k_, v in (labels or {}).items()})


CYCLE: tuple[Action, ...] = (
    act("navigate_to_obj", "mug_1"), act("pick_up", "mug_1"),
    act("navigate_to_obj", "diningtable_1"), act("put_on", "mug_1", "diningtable_1"),
    act("navigate_to_obj", "fridge_1"), act("open_obj", "fridge_1"), act("close_obj", "fridge_1"),
    act("navigate_to_obj", "mug_1"), act("pick_up", "mug_1"),
    act("navigate_to_obj", "countertop_1"), act("put_on", "mug_1", "countertop_1"),
)


def clean_cycle(n_steps: int) -> RecordedEpisode:
    """``n_steps`` of the pick-and-place cycle, which returns the kitchen to where it began."""
    plan = [CYCLE[i % len(CYCLE)] for i in range(n_steps + 1)]
    ep = record("clean cycle", plan)
    return RecordedEpisode(ep.name, ep.initial, ep.steps[:n_steps], {})


def _move(oid: str, support: str, rel: str, station: str | None) -> Callable[[MiniKitchen], None]:
    def f(k: MiniKitchen) -> None:
        o = k.objects[oid]
        o.support, o.rel, o.station = support, rel, station
    return f


def injected_episodes(clean_steps: int = 22) -> list[RecordedEpisode]:
    """One short episode per failure mechanism, labelled with the step(s) where it is knowable,
    and a clean one of ``clean_steps`` steps (no failure may be reported there)."""
    coffee = [act("navigate_to_obj", "mug_1"), act("pick_up", "mug_1"), act("navigate_to_obj", "coffeemachine_1"),
              act("put_in", "mug_1", "coffeemachine_1"), act("toggle_on", "coffeemachine_1")]
    return [
        record("drop while navigating", [act("navigate_to_obj", "mug_1"), act("pick_up", "mug_1"),
               act("navigate_to_obj", "diningtable_1"), act("put_on", "mug_1", "diningtable_1")],
               faults={3: "drop"}, labels={3: ["DroppingObjFailure"]}),
        record("egg in a closed fridge", [act("navigate_to_obj", "egg_1"), act("pick_up", "egg_1"),
               act("navigate_to_obj", "pan_1")],
               labels={1: ["EnclosedObjectFailure"], 2: ["EnclosedObjectFailure"]}),
        record("occupied coffee machine", coffee,
               moves=_move("cup_1", "coffeemachine_1", "inside", "counter"),
               labels={3: ["OccupiedPutFailure"], 4: ["OccupiedPutFailure"]}),
        record("dirty mug under the coffee machine", coffee,
               scene=kitchen_scene(mug_1={"dirty", "empty"}), labels={4: ["DirtyObjFailure"]}),
        record("dirty apple served", [act("navigate_to_obj", "apple_1"), act("pick_up", "apple_1"),
               act("navigate_to_obj", "plate_1"), act("put_on", "apple_1", "plate_1")],
               scene=kitchen_scene(apple_1={"dirty"}), labels={3: ["DirtyObjFailure"]}),
        record("pick-up without navigation", [act("navigate_to_obj", "diningtable_1"), act("pick_up", "mug_1"),
               act("navigate_to_obj", "diningtable_1")],
               labels={1: ["MissingNavigationFailure"], 2: ["MissingNavigationFailure"]}),
        clean_cycle(clean_steps),
    ]


# --------------------------------------------------------------------------------------------
# Engines


class PrologEngine:
    """RECOVER's detector through ``recover.kb.KnowledgeBase``: one ``step`` per action.

    The remaining plan given to the KB is the plan's next action only (``lookahead=1``), so
    its projection rules answer the same question as the SPARQL look-ahead rules; pass
    ``lookahead=None`` to give it the episode's whole remaining plan, as the service does.
    Recovery is switched off: only storing and detection are timed.
    """

    def __init__(self, kb: Any) -> None:
        self.kb = kb
        self.sid = ""
        self._ancestors: dict[str, set[str]] = {}

    @classmethod
    def start(cls) -> PrologEngine:
        try:
            from recover.kb import KnowledgeBase
        except ImportError:
            sys.path.insert(0, str(ROOT / "service"))
            from recover.kb import KnowledgeBase
        return cls(KnowledgeBase.start())

    def close(self) -> None:
        """Forget the benchmark's session (the Prolog engine is shared by the process)."""
        if self.sid:
            self.kb.delete_session(self.sid)
            self.sid = ""
        self.kb.close()

    def begin(self, initial: Mapping[str, Any]) -> None:
        if self.sid:
            self.kb.delete_session(self.sid)
        self.sid = "bench-" + uuid.uuid4().hex[:8]
        self.kb.create_session(self.sid, observation=dict(initial))

    def step(self, s: RecordedStep, plan: Sequence[Mapping[str, Any]] | None = None) -> list[str]:
        remaining = list(plan) if plan is not None else ([s.next_action] if s.next_action else [])
        v = self.kb.step(
            self.sid, action=s.action, observation=s.observation, plan=remaining,
            action_success=s.action_success, sound=s.sound, recover=False,
        )
        return [f.cls for f in v.failures]

    def five(self, classes: Iterable[str]) -> set[str]:
        """The five benchmark classes among ``classes``, more specific ones mapped up."""
        out: set[str] = set()
        for c in classes:
            if c not in self._ancestors:
                try:
                    info = self.kb.class_info(c)
                    self._ancestors[c] = set(info.get("ancestors", ())) | {c}
                except Exception:  # noqa: BLE001 - not an ontology class (e.g. an internal label)
                    self._ancestors[c] = {c}
            out |= self._ancestors[c] & set(FIVE_CLASSES)
        return out

    def replay(self, ep: RecordedEpisode) -> list[set[str]]:
        self.begin(ep.initial)
        return [self.five(self.step(s)) for s in ep.steps]


def agreement(prolog: PrologEngine | None, episodes: Sequence[RecordedEpisode]) -> list[dict[str, Any]]:
    """Per episode and step: what each engine reports among the five classes, and the label."""
    rows: list[dict[str, Any]] = []
    newest = SparqlDetector()
    for ep in episodes:
        results: dict[str, list[set[str]]] = {}
        # A fresh store per episode for the whole-ontology form, whose cost grows with it.
        results["sparql_whole"] = SparqlDetector().replay(ep, form="whole")
        results["sparql_newest"] = newest.replay(ep, form="newest")
        if prolog is not None:
            results["prolog"] = prolog.replay(ep)
        for i in range(len(ep.steps)):
            row: dict[str, Any] = {"episode": ep.name, "step": i + 1, "action": _fmt(ep.steps[i].action),
                                   "label": sorted(ep.labels.get(i + 1, ()))}
            for k, v in results.items():
                row[k] = sorted(v[i])
            engines = [tuple(row[k]) for k in results]
            row["agree"] = len(set(engines)) == 1
            row["as_labelled"] = all(e == tuple(row["label"]) for e in engines)
            rows.append(row)
    return rows


def _fmt(a: Mapping[str, Any]) -> str:
    return f"{a['name']}({', '.join(a['args'])})"


# --------------------------------------------------------------------------------------------
# Timing


def long_history(n_steps: int) -> RecordedEpisode:
    """The long clean history: the cycle repeated; observations are shared, not copied."""
    base = clean_cycle(len(CYCLE) * 2)
    period = base.steps[len(CYCLE) : 2 * len(CYCLE)]  # one full cycle from the start state
    steps = tuple(period[i % len(CYCLE)] for i in range(n_steps))
    return RecordedEpisode("long clean history", base.initial, steps, {})


@dataclass
class Series:
    """Per-step times (s) of one engine at each history length; where it was stopped."""

    name: str
    at: dict[int, float] = field(default_factory=dict)
    stopped: str | None = None


def _median_window(fn: Callable[[RecordedStep], Any], steps: Sequence[RecordedStep],
                   budget_s: float) -> tuple[float, int]:
    times: list[float] = []
    t_end = time.perf_counter() + budget_s
    for s in steps:
        t0 = time.perf_counter()
        fn(s)
        times.append(time.perf_counter() - t0)
        if time.perf_counter() > t_end:
            break
    return statistics.median(times), len(times)


def time_sparql(
    lengths: Sequence[int], window: int, *, whole_cap_s: float, whole_budget_s: float, log: Callable[[str], None]
) -> list[Series]:
    """SPARQL per-step cost at each length: newest-bound, whole-ontology, the paper's drop rule
    alone over the whole ontology, and storing alone (all on one store)."""
    hist = long_history(max(lengths) + 4 * window)
    det = SparqlDetector()
    det.observe(hist.initial)
    store = Series("SPARQL store only")
    newest = Series("SPARQL newest-bound")
    whole = Series("SPARQL whole-ontology")
    drop = Series("SPARQL whole, paper's drop rule")
    pos = 0
    whole_spent = 0.0
    half = max(1, window // 2)

    def store_step(s: RecordedStep) -> None:
        det.store(s.action, s.observation, sound=s.sound, action_success=s.action_success, next_action=s.next_action)

    def timed(series: Series, length: int, fn: Callable[[RecordedStep], Any], budget: float) -> float:
        nonlocal pos
        med, n = _median_window(fn, hist.steps[pos : pos + half], budget)
        pos += n
        series.at[length] = med
        return med

    for length in lengths:
        t0 = time.perf_counter()
        while det.events < length:
            store_step(hist.steps[pos])
            pos += 1
        det.refresh_statistics()  # fresh SQLite statistics before timing: SPARQL's best case
        log(f"  SPARQL store filled to {det.events:,} events ({time.perf_counter() - t0:.1f} s)")
        timed(store, length, store_step, 30.0)
        timed(newest, length, lambda s: det.step(s, form="newest"), 30.0)
        if drop.stopped is None:
            med = timed(drop, length, lambda s: det.step(s, form="whole", only=["DroppingObjFailure"]), 30.0)
            if med > whole_cap_s:
                drop.stopped = f"after {length:,} events: {med:.2f} s per step exceeds the {whole_cap_s:g} s cap"
        if whole.stopped is None:
            t1 = time.perf_counter()
            med = timed(whole, length, lambda s: det.step(s, form="whole"), min(whole_budget_s - whole_spent, 15.0))
            whole_spent += time.perf_counter() - t1
            if med > whole_cap_s:
                whole.stopped = f"after {length:,} events: {med:.2f} s per step exceeds the {whole_cap_s:g} s cap"
            elif whole_spent >= whole_budget_s:
                whole.stopped = f"after {length:,} events: its {whole_budget_s:g} s time budget was spent"
        log(f"  {length:>6,} events: store {store.at[length] * 1e3:8.2f} ms, newest {newest.at[length] * 1e3:8.2f} ms"
            + (f", drop rule whole {drop.at[length] * 1e3:8.2f} ms" if length in drop.at else "")
            + (f", whole {whole.at[length] * 1e3:9.2f} ms" if length in whole.at else ""))
    return [newest, whole, drop, store]


def time_prolog(
    prolog: PrologEngine, lengths: Sequence[int], window: int, *, budget_s: float, log: Callable[[str], None],
    lookahead: int | None = 1,
) -> Series:
    """Prolog per-step cost (store + detect) at each history length (every step is run)."""
    hist = long_history(max(lengths) + 2 * window)
    label = "Prolog (KB step)" if lookahead == 1 else f"Prolog, {lookahead}-step plan projected"
    series = Series(label)
    prolog.begin(hist.initial)
    n = len(CYCLE)

    def plan_at(i: int) -> list[Mapping[str, Any]] | None:
        if lookahead == 1:
            return None
        return [CYCLE[(i + 1 + j) % n] for j in range(lookahead or n)]

    t_start = time.perf_counter()
    pos = 0
    for length in lengths:
        while pos < length:
            prolog.step(hist.steps[pos], plan_at(pos))
            pos += 1
            if time.perf_counter() - t_start > budget_s:
                series.stopped = f"at {pos:,} events: its {budget_s:g} s time budget was spent"
                return series
        times = []
        for _ in range(window):
            t0 = time.perf_counter()
            prolog.step(hist.steps[pos], plan_at(pos))
            times.append(time.perf_counter() - t0)
            pos += 1
        series.at[length] = statistics.median(times)
        log(f"  {length:>6,} events: {label} {series.at[length] * 1e3:8.2f} ms")
    return series


def time_http(n_steps: int, log: Callable[[str], None]) -> dict[str, Any] | None:
    """``POST /v1/sessions/{id}/steps`` latency over a real socket: the service under uvicorn on
    127.0.0.1 (an in-memory store) in a thread of this process, driven by httpx.

    The session is created with the cycle as its plan (``n_steps`` + 1 actions), so each step
    also projects the remaining plan, as the service always does.
    """
    try:
        import threading

        import httpx
        import uvicorn

        from recover.api.app import create_app
        from recover.settings import Settings
    except ImportError as exc:
        log(f"  HTTP latency skipped: {exc}")
        return None

    hist = long_history(n_steps)
    plan = [_fmt(CYCLE[i % len(CYCLE)]) for i in range(n_steps + 1)]
    server = uvicorn.Server(uvicorn.Config(create_app(Settings(db=":memory:")), host="127.0.0.1", port=0,
                                           log_level="warning", access_log=False))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        deadline = time.perf_counter() + 30
        while not server.started and time.perf_counter() < deadline and thread.is_alive():
            time.sleep(0.05)
        if not server.started:
            log("  HTTP latency skipped: the server did not start")
            return None
        port = server.servers[0].sockets[0].getsockname()[1]
        times: list[float] = []
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=60) as c:
            r = c.post("/v1/sessions", json={"task": {"name": "bench", "plan": plan}, "observation": hist.initial})
            r.raise_for_status()
            sid = r.json()["id"]
            for s in hist.steps:
                body = {"action": s.action, "observation": s.observation, "action_success": s.action_success}
                t0 = time.perf_counter()
                r = c.post(f"/v1/sessions/{sid}/steps", json=body)
                times.append(time.perf_counter() - t0)
                r.raise_for_status()
    except Exception as exc:  # noqa: BLE001 - report, do not crash the benchmark
        log(f"  HTTP latency skipped: {type(exc).__name__}: {exc}")
        return None
    finally:
        server.should_exit = True
        thread.join(timeout=10)
    ordered = sorted(times)
    return {"steps": len(times), "median_ms": statistics.median(times) * 1e3,
            "p95_ms": ordered[int(0.95 * (len(ordered) - 1))] * 1e3,
            "first_10_ms": statistics.median(times[:10]) * 1e3, "last_10_ms": statistics.median(times[-10:]) * 1e3}


# --------------------------------------------------------------------------------------------
# Report


def _ms(x: float | None) -> str:
    return f"{x * 1e3:10.2f}" if x is not None else f"{'—':>10}"


def report(series: Sequence[Series], lengths: Sequence[int], prolog_name: str | None) -> str:
    lines = ["", "Per-step time (store the observation + detect), median ms:", ""]
    lines.append(f"  {'engine':<32}" + "".join(f"{n:>10,}" for n in lengths))
    for s in series:
        lines.append(f"  {s.name:<32}" + "".join(_ms(s.at.get(n)) for n in lengths))
    stops = [f"  {s.name} stopped {s.stopped}" for s in series if s.stopped]
    lines += [""] + stops if stops else []
    pro = next((s for s in series if s.name == prolog_name), None)
    if pro is not None:
        lines += ["", "Speed-up of Prolog (SPARQL time / Prolog time):", ""]
        lines.append(f"  {'vs':<32}" + "".join(f"{n:>10,}" for n in lengths))
        for s in series:
            if s is pro or s.name.startswith("Prolog"):
                continue
            cells = "".join(
                f"{s.at[n] / pro.at[n]:>9.1f}×" if n in s.at and n in pro.at and pro.at[n] > 0 else f"{'—':>10}"
                for n in lengths
            )
            lines.append(f"  {s.name:<32}{cells}")
    lines += ["", "Growth with history (per-step time / its own figure at the first length):", ""]
    lines.append(f"  {'engine':<32}" + "".join(f"{n:>10,}" for n in lengths))
    for s in series:
        base = s.at.get(lengths[0])
        cells = "".join(
            f"{s.at[n] / base:>9.1f}×" if base and n in s.at else f"{'—':>10}" for n in lengths
        )
        lines.append(f"  {s.name:<32}{cells}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--max-events", type=int, default=10_000, help="longest history (default 10,000)")
    ap.add_argument("--window", type=int, default=20, help="steps timed at each length (default 20)")
    ap.add_argument("--whole-cap-s", type=float, default=1.0, help="stop whole-ontology SPARQL above this per step")
    ap.add_argument("--whole-budget-s", type=float, default=45.0, help="time budget of whole-ontology SPARQL")
    ap.add_argument("--prolog-budget-s", type=float, default=70.0)
    ap.add_argument("--no-prolog", action="store_true", help="SPARQL only (no SWI-Prolog needed)")
    ap.add_argument("--full-plan", action="store_true", help="also time Prolog projecting an 11-step plan")
    ap.add_argument("--no-http", action="store_true", help="skip the POST /steps latency over HTTP")
    ap.add_argument("--json", dest="json_file", help="write the figures as JSON")
    args = ap.parse_args(list(argv) if argv is not None else None)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    lengths = [n for n in (10, 100, 1_000, 10_000) if n <= args.max_events] or [args.max_events]
    t0 = time.perf_counter()
    prolog: PrologEngine | None = None
    if not args.no_prolog:
        try:
            prolog = PrologEngine.start()
        except Exception as exc:  # noqa: BLE001 - no SWI-Prolog, or the KB is not there yet
            log(f"Prolog knowledge base unavailable ({type(exc).__name__}: {exc}); SPARQL only")

    print("RECOVER detection benchmark — Prolog (recover.kb) vs the paper's SPARQL over OwlReady2")
    print(f"rules compared: {', '.join(FIVE_CLASSES)}")

    log("agreement on recorded episodes …")
    rows = agreement(prolog, injected_episodes())
    engines = ["prolog", "sparql_whole", "sparql_newest"] if prolog else ["sparql_whole", "sparql_newest"]
    disagree = [r for r in rows if not r["agree"]]
    mislabelled = [r for r in rows if r["agree"] and not r["as_labelled"]]
    print(f"\nAgreement: {len(rows) - len(disagree)}/{len(rows)} steps of {len({r['episode'] for r in rows})} "
          f"episodes give the same classes in {', '.join(engines)}")
    for r in disagree + mislabelled:
        tag = "DISAGREE" if not r["agree"] else "agree, but not as labelled"
        print(f"  {tag}: {r['episode']} step {r['step']} {r['action']}: label {r['label']}; "
              + "; ".join(f"{e} {r[e]}" for e in engines))
    detected = sum(1 for r in rows if r["label"] and r["agree"] and r["as_labelled"])
    print(f"  labelled failure steps found by every engine: {detected}/{sum(1 for r in rows if r['label'])}")

    series: list[Series] = []
    if prolog is not None:
        log("timing Prolog …")
        series.append(time_prolog(prolog, lengths, args.window, budget_s=args.prolog_budget_s, log=log))
        if args.full_plan:
            series.append(time_prolog(prolog, lengths, args.window, budget_s=args.prolog_budget_s, log=log,
                                      lookahead=len(CYCLE)))
    log("timing SPARQL …")
    series += time_sparql(lengths, args.window, whole_cap_s=args.whole_cap_s,
                          whole_budget_s=args.whole_budget_s, log=log)
    print(report(series, lengths, series[0].name if prolog else None))
    http = None if args.no_http else time_http(200, log)
    if http:
        print(f"\nPOST /v1/sessions/{{id}}/steps over HTTP (uvicorn on 127.0.0.1, {http['steps']} steps of the cycle, "
              f"remaining plan projected each step): median {http['median_ms']:.2f} ms, p95 {http['p95_ms']:.2f} ms "
              f"(first 10: {http['first_10_ms']:.2f} ms, last 10: {http['last_10_ms']:.2f} ms)")
    print(f"\n(total {time.perf_counter() - t0:.0f} s; scene of {len(kitchen_scene())} objects, "
          f"{len(long_history(1).steps[0].observation['triples'])} scene-graph triples per observation"
          f"{', Prolog backend ' + prolog.kb.backend if prolog else ''})")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps({
            "lengths": lengths,
            "series": [{"name": s.name, "per_step_s": {str(k): v for k, v in s.at.items()}, "stopped": s.stopped}
                       for s in series],
            "agreement": rows,
            "http": http,
        }, indent=2) + "\n")
    if prolog is not None:
        prolog.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
