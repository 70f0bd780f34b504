"""How fast is the embedded kitchen? A clean run of every task, timed.

Why: the evaluation runs 90 injected episodes plus 12 clean ones, each with recoveries, and a
user's laptop runs them through the service step by step: the world must cost next to nothing
beside the detector. Issue 3 asks that a full clean run of T12 (33 steps) take well under a
second.

For each task the script times ``reset`` plus every plan step with its metadata frame (what the
controller sends to the service), repeated ``--repeat`` times (median reported), and — with
``--scene-graph`` — the service-side scene graph built from each frame as well. It prints ms per
run and per step and checks that every run completes its task.

    .venv/bin/python bench/kitchen_bench.py [--repeat 20] [--scene-graph] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "clients"))

from recover_client.kitchen import EmbeddedKitchen
from recover_client.tasks import all_tasks


def time_task(task: dict, repeat: int, scene_graph: bool) -> dict:
    build = None
    if scene_graph:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "service"))
        from recover.scene_graph import observation_from_thor as build
    runs = []
    for _ in range(repeat):
        k = EmbeddedKitchen()
        t0 = time.perf_counter()
        md = k.reset(task)
        if build:
            build(md)
        for a in task["plan"]:
            r = k.step(a)
            if not r.success:
                raise SystemExit(f"{task['id']}: {a} refused: {r.error_message}")
            if build:
                build(r.metadata)
        runs.append(time.perf_counter() - t0)
        if not k.check_success(task["success"]):
            raise SystemExit(f"{task['id']}: the clean run does not complete the task")
    ms = statistics.median(runs) * 1000
    return {"task": task["id"], "steps": len(task["plan"]), "objects": len(task["scene"]["objects"]),
            "ms_per_run": round(ms, 2), "ms_per_step": round(ms / len(task["plan"]), 3)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=20)
    p.add_argument("--scene-graph", action="store_true", help="also build the scene graph of each frame")
    p.add_argument("--json", dest="json_file")
    args = p.parse_args(argv)
    rows = [time_task(t, args.repeat, args.scene_graph) for t in all_tasks()]
    what = "kitchen + scene graph" if args.scene_graph else "kitchen"
    print(f"clean runs, {what}, median of {args.repeat}")
    print(f"{'task':5} {'steps':>5} {'scene objs':>10} {'ms/run':>8} {'ms/step':>8}")
    for r in rows:
        print(f"{r['task']:5} {r['steps']:5d} {r['objects']:10d} {r['ms_per_run']:8.2f} {r['ms_per_step']:8.3f}")
    t12 = next(r for r in rows if r["task"] == "T12")
    verdict = "well under a second" if t12["ms_per_run"] < 100 else "TOO SLOW"
    print(f"T12 (33 steps): {t12['ms_per_run']:.1f} ms per clean run — {verdict}")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
