"""Store benchmark: SQLite appends from concurrent request threads, one implementation
against another in the same run.

Why: the fsync of every commit is the dearest part of a step, and under load the request
threads queue behind each other's fsync. Group commit (recover.store.sqlite) lets the
appends that queued meanwhile share one commit. This measures exactly that — N threads,
each appending step-sized events to its own session as fast as it can — for the store of
this checkout and, with ``--baseline DIR``, the store of another checkout (e.g. the
``main`` worktree), alternating between them round by round so that the machine's load
hits both alike::

    python bench/store_bench.py [--threads 1,4,16] [--appends 300] [--rounds 2]
        [--synchronous FULL,NORMAL] [--baseline /work/main] [--json FILE]

Prints per implementation, mode and thread count: appends/s, the p50/p99 latency of one
append, and commits per append where the store counts them.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def load_store_module(repo: Path, name: str) -> Any:
    """Import ``recover.store`` of ``repo`` under a private name (two checkouts, one process)."""
    saved = {k: v for k, v in sys.modules.items() if k == "recover" or k.startswith("recover.")}
    for k in saved:
        del sys.modules[k]
    sys.path.insert(0, str(repo / "service"))
    try:
        import recover.store as store_mod

        return store_mod
    finally:
        sys.path.remove(str(repo / "service"))
        mine = {k: v for k, v in sys.modules.items() if k == "recover" or k.startswith("recover.")}
        for k, module in mine.items():
            del sys.modules[k]
            sys.modules[f"{name}:{k}"] = module
        sys.modules.update(saved)


def run_one(mod: Any, path: Path, synchronous: str, threads: int, appends: int) -> dict[str, Any]:
    store = mod.SQLiteStore(path, synchronous=synchronous)
    state = {"remaining": [{"name": "put_in", "args": ["cup_1", "sinkbasin_1"]}] * 3,
             "held": "cup_1", "text": "x" * 600}
    data = {"action": {"name": "pick_up", "args": ["cup_1"]}, "verdict": "ok",
            "observation": {"objects": [{"id": f"o{i}", "class": "Cup", "states": []}
                                        for i in range(8)]}}
    for t in range(threads):
        store.create_session(mod.SessionRecord(f"s{t}", 1.0, 1.0, 0, {"task": {}}, {}))
    lat: list[float] = []
    lock = threading.Lock()
    start = threading.Barrier(threads + 1)
    commits0 = getattr(store, "commits", None)

    def work(t: int) -> None:
        mine: list[float] = []
        start.wait()
        for i in range(appends):
            t0 = time.perf_counter()
            store.append_event(mod.EventRecord(f"s{t}", i + 1, "step", time.time(), data),
                               state=state, expected_seq=i)
            mine.append((time.perf_counter() - t0) * 1000)
        with lock:
            lat.extend(mine)

    ths = [threading.Thread(target=work, args=(t,)) for t in range(threads)]
    for th in ths:
        th.start()
    start.wait()
    t0 = time.perf_counter()
    for th in ths:
        th.join()
    wall = time.perf_counter() - t0
    commits = getattr(store, "commits", None)
    store.close()
    lat.sort()
    n = len(lat)
    return {"appends_per_s": round(n / wall, 1), "p50_ms": round(lat[n // 2], 3),
            "p99_ms": round(lat[min(n - 1, int(n * 0.99))], 3),
            "mean_ms": round(statistics.fmean(lat), 3),
            "commits_per_append": (None if commits is None or commits0 is None
                                   else round((commits - commits0) / n, 3))}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--threads", default="1,4,16")
    p.add_argument("--appends", type=int, default=300, help="appends per thread")
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--synchronous", default="FULL,NORMAL")
    p.add_argument("--baseline", type=Path, help="another checkout whose store to compare")
    p.add_argument("--json", dest="json_file")
    args = p.parse_args(argv)
    impls = {"this": load_store_module(REPO, "this")}
    if args.baseline:
        impls["baseline"] = load_store_module(args.baseline.resolve(), "baseline")
    threads = [int(x) for x in args.threads.split(",")]
    modes = args.synchronous.split(",")
    print(f"store_bench: load average {os.getloadavg()} (cores {os.cpu_count()})", flush=True)
    results: dict[tuple[str, str, int], list[dict[str, Any]]] = {}
    with tempfile.TemporaryDirectory(prefix="recover-store-bench-") as tmp:
        k = 0
        for r in range(args.rounds):
            for mode in modes:
                for n in threads:
                    for name, mod in impls.items():
                        k += 1
                        res = run_one(mod, Path(tmp) / f"b{k}.db", mode, n, args.appends)
                        results.setdefault((name, mode, n), []).append(res)
                        print(f"  round {r + 1} {name:8} {mode:6} {n:3} threads: {res}", flush=True)
    print(f"\nload average at the end {os.getloadavg()}")
    print("| store | synchronous | threads | appends/s | p50 ms | p99 ms | commits/append |")
    print("|---|---|---:|---:|---:|---:|---:|")
    rows = []
    for (name, mode, n), rs in sorted(results.items(), key=lambda kv: (kv[0][1], kv[0][2], kv[0][0])):
        med = {key: statistics.median(x[key] for x in rs) for key in ("appends_per_s", "p50_ms", "p99_ms")}
        cpa = rs[-1]["commits_per_append"]
        print(f"| {name} | {mode} | {n} | {med['appends_per_s']:.0f} | {med['p50_ms']:.3f} | "
              f"{med['p99_ms']:.3f} | {'' if cpa is None else cpa} |")
        rows.append({"store": name, "synchronous": mode, "threads": n, **med,
                     "commits_per_append": cpa, "rounds": rs})
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
