"""Symbolic recovery latency: how long detection + recovery take, per step and per plan check.

Runs every task–failure pair (or the tasks given) through the real service in-process and
times each knowledge-base call as the service makes it: the plan check at session creation
(projection + repair search) and every step (event rules, projection of the remaining plan,
and — on a failure — the recovery). Prints p50/p99/max in ms for steps without a failure,
steps with a failure (where the recovery is built) and plan checks, with the `ping` round
trip as the baseline. Goal from the recovery issue: p99 <= 100 ms per KB call on the 102
paper episodes (90 pairs + 12 clean).

    python bench/recovery_bench.py [--tasks T12|all] [--json F]

``--json F`` writes ``{"calls": {"step": {...}, "recovery": {...}, "plan_check": {...}}}``
with ``n``, ``p50_ms``, ``p99_ms`` and ``max_ms`` for every step call, the step calls that
built a recovery (a failure was found), and the plan checks.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from typing import Any

from recover.kb import KnowledgeBase


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(q * (len(xs) - 1)))] if xs else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="T12", help="comma-separated task ids, or 'all'")
    ap.add_argument("--json", metavar="F", help="write the per-call latency summary to F")
    ap.add_argument("--seed", type=int, default=0, help="injection seed (as `recover bench --seed`)")
    ap.add_argument("--slowest", type=int, default=0, metavar="N",
                    help="also print the N slowest calls with their episode")
    args = ap.parse_args()

    from recover.api.app import create_app
    from recover.settings import Settings
    from recover_client import cli
    from recover_client.client import RecoverClient
    from recover_client.controller import Controller
    from recover_client.injection import FAILURE_ORDER, POSSIBLE_PAIRS

    timings: dict[str, list[float]] = {"step_ok": [], "step_failure": [], "plan_check": []}
    slow: list[tuple[float, str, str]] = []       # (ms, kind, episode) of every call
    episode = ["-"]
    original: dict[str, Callable[..., Any]] = {}

    def timed(name: str) -> Callable[..., Any]:
        fn = original[name]

        def wrapper(*a: Any, **kw: Any) -> Any:
            t = time.perf_counter()
            out = fn(*a, **kw)
            dt = (time.perf_counter() - t) * 1000
            if name == "plan_check":
                timings["plan_check"].append(dt)
                slow.append((dt, "plan_check", episode[0]))
            elif kw.get("recover", True):
                kind = "step_failure" if out.failures else "step_ok"
                timings[kind].append(dt)
                slow.append((dt, kind, episode[0]))
            return out

        return wrapper

    for name in ("step", "plan_check"):
        original[name] = getattr(KnowledgeBase, name)
        setattr(KnowledgeBase, name, timed(name))

    tasks = None if args.tasks == "all" else set(args.tasks.split(","))
    pairs = [(t, None) for t in sorted({p[0] for p in POSSIBLE_PAIRS}, key=lambda x: int(x[1:]))]
    pairs += sorted(POSSIBLE_PAIRS, key=lambda p: (int(p[0][1:]), FAILURE_ORDER.index(p[1])))
    pairs = [p for p in pairs if tasks is None or p[0] in tasks]
    app = create_app(Settings(db=":memory:"))
    client = RecoverClient(app=app)
    with client:
        kb_ping: list[float] = []
        for tid, failure in pairs:
            episode[0] = f"{tid} {failure or 'clean'}"
            task, faults, _ = cli._load_episode(tid, failure, args.seed)
            Controller(client, cli._make_env(faults, args.seed), max_steps=120).run(task)
        bridge = getattr(getattr(app.state, "kb", None), "bridge", None)
        if bridge is not None:
            for _ in range(200):
                t = time.perf_counter()
                bridge.call("ping")
                kb_ping.append((time.perf_counter() - t) * 1000)
    print(f"pairs run: {len(pairs)} ({args.tasks})")
    if kb_ping:
        print(f"baseline: KB ping round trip p50 {statistics.median(kb_ping):.3f} ms")
    print(f"{'kind':<14}{'n':>6}{'p50 ms':>10}{'p99 ms':>10}{'max ms':>10}")
    for kind, xs in timings.items():
        print(f"{kind:<14}{len(xs):>6}{pct(xs, .5):>10.2f}{pct(xs, .99):>10.2f}{max(xs, default=float('nan')):>10.2f}")
    for dt, kind, ep in sorted(slow, reverse=True)[:args.slowest]:
        print(f"  {dt:9.2f} ms  {kind:<13} {ep}")
    if args.json:
        calls = {
            "step": summary(timings["step_ok"] + timings["step_failure"]),
            "recovery": summary(timings["step_failure"]),
            "plan_check": summary(timings["plan_check"]),
        }
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"pairs": len(pairs), "tasks": args.tasks, "calls": calls}, fh, indent=2)
        print(f"wrote {args.json}")


def summary(xs: list[float]) -> dict[str, Any]:
    """n, p50, p99 and max of one kind of call, in ms (None when there was no call)."""
    if not xs:
        return {"n": 0, "p50_ms": None, "p99_ms": None, "max_ms": None}
    return {"n": len(xs), "p50_ms": round(pct(xs, .5), 3), "p99_ms": round(pct(xs, .99), 3),
            "max_ms": round(max(xs), 3)}


if __name__ == "__main__":
    main()
