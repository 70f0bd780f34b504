"""Detection time per step as the history grows (issue: the KB's cost stays flat).

Drives one session through many identical pick-and-place cycles (observation
events alternating with action events, as in the paper), then times a further
batch of steps at history lengths 10, 100, 1,000 and 10,000 events. Each timed
step is one `KnowledgeBase.step` call: storing the action event and its
observation, running every failure rule and projecting the remaining plan.
Prints ms/step and the ratio to the 10-event case; nothing is asserted.

    python bench/kb_bench.py [--max-events 10000] [--batch 50]
"""
from __future__ import annotations

import argparse
import statistics
import time

from recover.kb import KnowledgeBase


def scene(where: str | None, held: str | None) -> dict:
    objects = [
        {"id": "Mug|+01.20|+00.90|-00.30", "class": "Mug", "states": ["clean", "empty"]},
        {"id": "CounterTop|+00.50|+00.95|+01.00", "class": "CounterTop", "states": []},
        {"id": "DiningTable|-01.00|+00.00|+02.00", "class": "DiningTable", "states": []},
        {"id": "SinkBasin|+02.00|+00.90|+00.00", "class": "SinkBasin", "states": []},
        {"id": "Faucet|+02.10|+01.10|+00.00", "class": "Faucet", "states": ["toggled_off"]},
        {"id": "Fridge|-02.00|+00.00|+00.00", "class": "Fridge", "states": ["closed"]},
        {"id": "Floor|+00.00|+00.00|+00.00", "class": "Floor", "states": []},
    ]
    triples = [["Faucet|+02.10|+01.10|+00.00", "near", "SinkBasin|+02.00|+00.90|+00.00"]]
    if where:
        triples.append(["Mug|+01.20|+00.90|-00.30", "on_top_of", where])
    triples.append([held or "nothing", "inside", "robot_gripper"])
    return {"objects": objects, "triples": triples}


MUG, COUNTER, TABLE = "Mug|+01.20|+00.90|-00.30", "CounterTop|+00.50|+00.95|+01.00", "DiningTable|-01.00|+00.00|+02.00"


def cycle() -> list[tuple[dict, dict]]:
    """Four steps moving the mug from the counter to the table and back... as (action, observation)."""
    a = lambda n, *args: {"name": n, "args": list(args)}  # noqa: E731
    return [
        (a("navigate_to_obj", MUG), scene(COUNTER, None)),
        (a("pick_up", MUG), scene(None, MUG)),
        (a("navigate_to_obj", TABLE), scene(None, MUG)),
        (a("put_on", MUG, TABLE), scene(TABLE, None)),
        (a("navigate_to_obj", MUG), scene(TABLE, None)),
        (a("pick_up", MUG), scene(None, MUG)),
        (a("navigate_to_obj", COUNTER), scene(None, MUG)),
        (a("put_on", MUG, COUNTER), scene(COUNTER, None)),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-events", type=int, default=10_000)
    ap.add_argument("--batch", type=int, default=40, help="steps timed at each history length")
    args = ap.parse_args()
    kb = KnowledgeBase.start()
    sid = "bench"
    kb.create_session(sid, observation=scene(COUNTER, None))
    steps = cycle()
    plan_tail = [s[0] for s in steps] * 2
    i = 0

    def one_step() -> float:
        nonlocal i
        action, obs = steps[i % len(steps)]
        remaining = plan_tail[(i % len(steps)) + 1 : (i % len(steps)) + 9]
        t = time.perf_counter()
        verdict = kb.step(sid, action=action, observation=obs, plan=remaining, action_success=True)
        dt = time.perf_counter() - t
        if verdict.failures:
            raise SystemExit(f"unexpected failure in the benchmark episode: {verdict.failures[0].explanation}")
        i += 1
        return dt

    t0 = time.perf_counter()
    pings = []
    for _ in range(200):
        t = time.perf_counter()
        kb.bridge.call("ping")
        pings.append(time.perf_counter() - t)
    ping = statistics.median(pings)
    rows = []
    for target in (10, 100, 1_000, 10_000):
        if target > args.max_events:
            break
        while kb.event_count(sid) < target:
            one_step()
        times = [one_step() for _ in range(args.batch)]
        rows.append((target, statistics.median(times) * 1000, sorted(times)[int(0.99 * (len(times) - 1))] * 1000))
        print(f"  history {target:>6} events: {rows[-1][1]:.3f} ms/step (p99 {rows[-1][2]:.3f})", flush=True)
    base = rows[0][1]
    print(f"\nbridge: {kb.backend}; baseline: empty round trip (ping, median of 200) {ping * 1000:.3f} ms")
    print(f"{'events':>8} {'ms/step':>9} {'p99':>8} {'ratio vs 10':>12} {'ratio vs ping':>14}")
    for n, med, p99 in rows:
        print(f"{n:>8} {med:>9.3f} {p99:>8.3f} {med / base:>12.2f} {med / (ping * 1000):>14.1f}")
    print(f"total {time.perf_counter() - t0:.1f} s")
    kb.close()


if __name__ == "__main__":
    main()
