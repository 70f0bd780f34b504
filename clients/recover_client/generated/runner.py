"""Run generated episodes through the service and judge them by the kitchen.

Each episode runs exactly like a pair of ``recover bench``: the :class:`Controller` drives an
:class:`EmbeddedKitchen` (with the episode's runtime faults armed) against a
``RecoverClient(app=...)`` in-process, or ``--url``. The judge (decisions written down here
because they define the numbers):

* the failure **occurred** when the kitchen says so: a runtime fault (drop, no effect) is in
  the kitchen's ``applied_faults`` (a drop must also have emptied the gripper at that step);
  a plan-level failure (wrong/missing/extra step, enclosed, dirty, occupied, pre-filled, diet)
  was checked at generation to derail the plan in the kitchen, and occurs at step 0;
* **detected** — the service reported a failure (any class) at a step no earlier than the
  occurrence and no later than one step after it (the plan check is step 0). The reported
  classes and whether one of them is (a subclass of) the injected family's classes are
  recorded (``class_match``); the subclass relation comes from the service's taxonomy;
* **completed** — the kitchen's oracle at the end: the success condition
  (kitchen/success.py, same-class substitution) plus ``exclusive``/``forbidden``/``safe``
  (generated.failures.judge_world); a product the plan named by a client-chosen name
  (``eggcracked_1``) is bound to the kitchen's own object of that class, never through the
  service's ``bindings`` (the judge must not take the detector's word);
* **recovered** — a failing episode that occurred and was completed within the controller's
  step budget (3 x plan length + 20);
* **recoverable** — not marked *unrecoverable by construction* (the world lost the last
  object of a type the goal needs, e.g. the only egg broke);
* a **false positive** — a clean episode in which any failure was reported.

Every miss carries its reason: the service's own "no recovery: <reason>", the explanation of
a late or early report, "no failure reported", or the exception.
"""

from __future__ import annotations

import json
import re
import sys
import time
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from recover_client.generated import CLEAN, FAMILIES, GenEpisode, generate, skipped_variants
from recover_client.generated.failures import FAMILY_CLASSES, judge_world

__all__ = ["judge_episode", "main_generated", "render_summary", "run_episode", "summarize"]

SUMMARY_KEYS = ("episodes", "failing", "detected", "recoverable", "recovered", "completed", "clean",
                "false_positives")


def _classes(verdict: Any) -> list[str]:
    from recover_client.bench import _failure_classes

    return _failure_classes(verdict)


def _first_expl(verdict: Mapping[str, Any]) -> str:
    for f in verdict.get("failures") or ():
        if f.get("explanation"):
            return str(f["explanation"])
    return str(verdict.get("explanation") or "")


def _mask(text: str) -> str:
    """A reason with ids and numbers masked, so that equal reasons group together."""
    text = re.sub(r"[A-Za-z]+\|[^\s,;:)]+", "<id>", text)
    text = re.sub(r"\b[a-z]+(?:_[a-z]+)*_\d+(?:_slice_\d+|_cracked)?\b", "<id>", text)
    text = re.sub(r"\b\d+(\.\d+)?\b", "<n>", text)
    return text[:140]


def judge_episode(ep: GenEpisode, result: Any, kitchen: Any, trace: Sequence[Mapping[str, Any]], *,
                  taxonomy: Any, seconds: float) -> dict[str, Any]:
    """One row: what the kitchen says happened, what the service said, and why a miss is one."""
    from recover_client.bench import _recovery_ok, _verdicts

    row: dict[str, Any] = ep.summary()
    verdicts = _verdicts(result)
    reports = [(s, v, r, _classes(v)) for s, v, r in verdicts if _classes(v)]
    done, unmet = judge_world(kitchen, ep.task, ep.oracle)
    row.update(completed=done, unmet=unmet[:4], steps=len(result.steps), stopped=result.stopped,
               seconds=round(seconds, 3), reported=[{"step": s, "classes": c} for s, _, _, c in reports][:6])
    refused = next((f"step {i} {s.action['name']}({', '.join(s.action['args'])}) refused: {s.error_message}"
                    for i, s in enumerate(result.steps, 1) if not s.executed_ok), None)
    if not ep.failing:
        row.update(occurred=False, occurred_step=None, detected=False, detected_step=None, detected_classes=[],
                   class_match=None, recovered=False, false_positive=bool(reports), false_reports=len(reports))
        if reports:
            s, v, _, c = reports[0]
            row["reason"] = f"false positive at step {s}: {', '.join(c)}: {_first_expl(v)}"
        elif not done:
            row["reason"] = f"clean run not completed: {'; '.join(unmet[:2]) or result.stopped}" + \
                (f" ({refused})" if refused else "")
        return row

    # did it happen? (the kitchen's own record)
    runtime = bool(ep.faults)
    occurred_step: int | None
    if runtime:
        applied = list(getattr(kitchen, "applied_faults", []))
        occurred_step = int(applied[0]["step"]) if applied else None
        if applied and applied[0].get("kind") == "drop":
            k = occurred_step
            held_after = trace[k - 1]["held"] if k is not None and 0 < k <= len(trace) else "?"
            row["drop_emptied_gripper"] = held_after is None
            if held_after is not None:
                occurred_step = None
    else:
        occurred_step = 0
    occurred = occurred_step is not None
    wanted = FAMILY_CLASSES.get(ep.family, (ep.record.get("failure") or "",))
    det = None
    if occurred_step is not None:
        det = next(((s, v, r, c) for s, v, r, c in reports if occurred_step <= s <= occurred_step + 1), None)
    row.update(occurred=occurred, occurred_step=occurred_step, detected=det is not None,
               detected_step=det[0] if det else None, detected_classes=det[3] if det else [],
               class_match=(any(taxonomy.is_a(c, w) for c in det[3] for w in wanted) if det else None),
               recovery_strategy=((det[2] or {}).get("strategy") if det and isinstance(det[2], Mapping) else None),
               recovered=bool(occurred and done), false_positive=False,
               early_reports=sum(1 for s, *_ in reports if occurred and s < (occurred_step or 0)))
    if occurred_step is None:
        row["reason"] = "the injected fault never fired in the kitchen (the plan changed before its step)"
        return row
    if det is None:
        late = next(((s, v, c) for s, v, _, c in reports if s > occurred_step + 1), None)
        early = next(((s, v, c) for s, v, _, c in reports if s < occurred_step), None)
        if late:
            row["reason"] = (f"not detected in time: {', '.join(late[2])} at step {late[0]} "
                             f"(failure at step {occurred_step}): {_first_expl(late[1])}")
        elif early:
            row["reason"] = f"not detected: only an earlier report, {', '.join(early[2])} at step {early[0]}"
        else:
            row["reason"] = "no failure reported" + (f"; kitchen: {refused}" if refused else "")
        return row
    if done:
        if not ep.recoverable:  # the world let the task finish with what should have been lost
            row["note"] = f"completed although unrecoverable by construction ({ep.unrecoverable_reason})"
        return row
    s, v, rec, c = det
    if not ep.recoverable:
        row["reason"] = f"unrecoverable by construction: {ep.unrecoverable_reason}"
    elif not _recovery_ok(rec, require_validated=True):
        why = (rec or {}).get("reason") if isinstance(rec, Mapping) else None
        row["reason"] = f"no recovery: {why or _first_expl(v) or 'none proposed'}"
    else:
        nested = next(((s2, v2, r2, c2) for s2, v2, r2, c2 in reports if s2 > s
                       and not _recovery_ok(r2, require_validated=True)), None)
        if nested:
            why = (nested[2] or {}).get("reason") if isinstance(nested[2], Mapping) else None
            row["reason"] = (f"no recovery: {why or _first_expl(nested[1])} "
                             f"(nested {', '.join(nested[3])} at step {nested[0]})")
        elif result.stopped == "step_bound":
            row["reason"] = "step budget exhausted (3 x plan + 20) before the goal"
        else:
            row["reason"] = (f"recovery did not reach the goal: {'; '.join(unmet[:2])}"
                             + (f" ({refused})" if refused else ""))
    return row


def run_episode(client: Any, ep: GenEpisode, *, mode: str, taxonomy: Any) -> dict[str, Any]:
    """Run one episode through the service and judge it (exceptions become a row)."""
    from recover_client.controller import Controller
    from recover_client.kitchen import EmbeddedKitchen

    env = EmbeddedKitchen(faults=ep.faults, seed=ep.index)
    trace: list[dict[str, Any]] = []

    def on_step(step: Any, index: int) -> None:
        trace.append({"held": env.world.held, "ok": step.executed_ok})

    t0 = time.perf_counter()
    try:
        result = Controller(client, env, mode=mode, on_step=on_step).run(ep.task, delete=True)
    except Exception as exc:  # noqa: BLE001 - a crash is a result of the benchmark, with its reason
        row = ep.summary()
        row.update(occurred=None, detected=False, recovered=False, completed=False, false_positive=False,
                   error=True, reason=f"exception: {type(exc).__name__}: {str(exc)[:300]}",
                   seconds=round(time.perf_counter() - t0, 3))
        return row
    return judge_episode(ep, result, env, trace, taxonomy=taxonomy, seconds=time.perf_counter() - t0)


def _counts(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    failing = [r for r in rows if r["family"] != CLEAN and r.get("occurred")]
    clean = [r for r in rows if r["family"] == CLEAN]
    return {
        "episodes": len(rows),
        "failing": len(failing),
        "detected": sum(1 for r in failing if r.get("detected")),
        "class_match": sum(1 for r in failing if r.get("class_match")),
        "recoverable": sum(1 for r in failing if r.get("recoverable")),
        "recovered": sum(1 for r in failing if r.get("recovered")),
        "completed": sum(1 for r in rows if r.get("completed")),
        "clean": len(clean),
        "false_positives": sum(1 for r in clean if r.get("false_positive")),
    }


def summarize(rows: Sequence[Mapping[str, Any]], *, seed: int, mode: str, seconds: float) -> dict[str, Any]:
    """The JSON document: ``summary`` (the issue's keys), rows, per-family/template tables, misses."""
    c = _counts(rows)
    summary = {k: c[k] for k in SUMMARY_KEYS}
    by_family = {f: _counts([r for r in rows if r["family"] == f]) for f in (*FAMILIES, CLEAN)
                 if any(r["family"] == f for r in rows)}
    by_template = {t: _counts([r for r in rows if r["template"] == t]) for t in sorted({r["template"] for r in rows})}
    # does anything depend on our naming? the same figures for mug_1-style and AI2-THOR-style ids
    by_id_style = {k: _counts([r for r in rows if r.get("id_style") == k]) for k in ("simple", "ai2thor")}
    misses: dict[str, list[str]] = defaultdict(list)
    for r in rows:
        if r.get("reason"):
            misses[_mask(str(r["reason"]))].append(r["episode"])
    return {
        "seed": seed, "mode": mode,
        "summary": summary,
        "extra": {"class_match": c["class_match"],
                  "not_occurred": sum(1 for r in rows if r["family"] != CLEAN and r.get("occurred") is False),
                  "errors": sum(1 for r in rows if r.get("error")),
                  "unrecoverable": sum(1 for r in rows if r["family"] != CLEAN and not r.get("recoverable")),
                  "completed_unrecoverable": sum(1 for r in rows if r.get("note", "").startswith("completed although")),
                  "ai2thor_ids": sum(1 for r in rows if r.get("id_style") == "ai2thor"),
                  "seconds": round(seconds, 1),
                  "skipped_variants": skipped_variants()},
        "by_family": by_family,
        "by_template": by_template,
        "by_id_style": by_id_style,
        "misses": dict(sorted(misses.items(), key=lambda kv: -len(kv[1]))),
        "rows": list(rows),
    }


def _pct(n: int, d: int) -> str:
    return f"{100 * n / d:5.1f}%" if d else "   n/a"


def render_summary(doc: Mapping[str, Any], *, misses: int = 25) -> str:
    """The terminal report: headline, per-family table, the most frequent miss reasons."""
    s = doc["summary"]
    e = doc["extra"]
    lines = [f"recover bench --generated {s['episodes']} --seed {doc['seed']} ({doc['mode']}, {e['seconds']} s)",
             (f"  failing {s['failing']} (+{e['not_occurred']} whose fault never fired), clean {s['clean']}, "
              f"AI2-THOR ids in {e['ai2thor_ids']}, errors {e['errors']}"),
             (f"  detected   {s['detected']:4d}/{s['failing']:<4d} {_pct(s['detected'], s['failing'])}"
              f"   (right family {e['class_match']}, {_pct(e['class_match'], s['failing'])})"),
             (f"  recovered  {s['recovered']:4d}/{s['failing']:<4d} {_pct(s['recovered'], s['failing'])}"
              f"   (of {s['recoverable']} recoverable: {_pct(s['recovered'], s['recoverable'])})"),
             f"  completed  {s['completed']:4d}/{s['episodes']:<4d} {_pct(s['completed'], s['episodes'])}",
             f"  false positives {s['false_positives']} in {s['clean']} clean episodes", "",
             (f"  {'family':34s} {'n':>4s} {'fail':>4s} {'det':>4s} {'cls':>4s} {'rcv?':>4s} {'rec':>4s} "
              f"{'done':>4s}  det%   rec%")]
    for f, c in doc["by_family"].items():
        lines.append(f"  {f:34s} {c['episodes']:4d} {c['failing']:4d} {c['detected']:4d} {c['class_match']:4d} "
                     f"{c['recoverable']:4d} {c['recovered']:4d} {c['completed']:4d} "
                     f"{_pct(c['detected'], c['failing'])} {_pct(c['recovered'], c['failing'])}"
                     + (f"  FP {c['false_positives']}/{c['clean']}" if f == CLEAN else ""))
    lines += ["", f"  {'template':34s} {'n':>4s} {'fail':>4s} {'det':>4s} {'rec':>4s} {'done':>4s}"]
    for t, c in doc["by_template"].items():
        lines.append(f"  {t:34s} {c['episodes']:4d} {c['failing']:4d} {c['detected']:4d} {c['recovered']:4d} "
                     f"{c['completed']:4d}")
    lines += ["", f"  {'ids':34s} {'n':>4s} {'fail':>4s} {'det':>4s} {'rec':>4s} {'done':>4s}  det%   rec%  FP"]
    for t, c in doc["by_id_style"].items():
        lines.append(f"  {t:34s} {c['episodes']:4d} {c['failing']:4d} {c['detected']:4d} {c['recovered']:4d} "
                     f"{c['completed']:4d} {_pct(c['detected'], c['failing'])} {_pct(c['recovered'], c['failing'])}"
                     f"  {c['false_positives']}/{c['clean']}")
    lines += ["", "  misses by reason (count, reason with ids masked, first episodes):"]
    for reason, ids in list(doc["misses"].items())[:misses]:
        lines.append(f"  {len(ids):4d}  {reason}  [{', '.join(ids[:3])}{', …' if len(ids) > 3 else ''}]")
    if e["skipped_variants"]:
        lines += ["", "  skipped template variants (kitchen types missing):"]
        lines += [f"    {x}" for x in e["skipped_variants"]]
    return "\n".join(lines)


_WORKER: dict[str, Any] = {}


def _init_worker(mode: str, url: str | None, api_key: str | None) -> None:
    """A worker process: its own in-process service (one Prolog per process), kept open."""
    import atexit

    from recover_client.bench import _fetch_taxonomy, open_client

    client = open_client(url=url, api_key=api_key)
    client.__enter__()
    atexit.register(client.__exit__, None, None, None)
    _WORKER.update(client=client, taxonomy=_fetch_taxonomy(client), mode=mode)


def _run_one(seed: int, index: int) -> dict[str, Any]:
    """Generate episode ``index`` of ``seed`` in the worker (generation is per index) and run it."""
    from recover_client.generated import _episode

    return run_episode(_WORKER["client"], _episode(seed, index), mode=_WORKER["mode"], taxonomy=_WORKER["taxonomy"])


def default_jobs(n: int) -> int:
    """Worker processes for ``n`` episodes: one per core up to 2 (the suite's target machine);
    one for small runs, where starting a second service costs more than it saves."""
    import os

    return 1 if n < 40 else max(1, min(2, os.cpu_count() or 1))


def main_generated(n: int, *, seed: int, mode: str = "symbolic", json_file: str | None = None,
                   url: str | None = None, api_key: str | None = None, jobs: int | None = None,
                   out: Any = None) -> int:
    """``recover bench --generated N --seed S [--json F] [--jobs J]`` (J: see :func:`default_jobs`)."""
    from recover_client.bench import Progress, _fetch_taxonomy, open_client

    out = out or sys.stdout
    jobs = default_jobs(n) if jobs is None else jobs
    t0 = time.perf_counter()
    progress = Progress(n)
    rows: list[dict[str, Any]] = []
    if jobs <= 1:
        episodes = generate(n, seed)
        with open_client(url=url, api_key=api_key) as client:
            tax = _fetch_taxonomy(client)
            for ep in episodes:
                rows.append(run_episode(client, ep, mode=mode, taxonomy=tax))
                progress.advance(f"{ep.eid} {ep.template} {ep.family}")
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        by_index: dict[str, dict[str, Any]] = {}
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"),
                                 initializer=_init_worker, initargs=(mode, url, api_key)) as pool:
            futs = [pool.submit(_run_one, seed, i) for i in range(n)]
            for fut in as_completed(futs):
                r = fut.result()
                by_index[r["episode"]] = r
                progress.advance(f"{r['episode']} {r['template']} {r['family']}")
        rows = [by_index[k] for k in sorted(by_index)]
    doc = summarize(rows, seed=seed, mode=mode, seconds=time.perf_counter() - t0)
    print(render_summary(doc), file=out)
    if json_file:
        Path(json_file).write_text(json.dumps(doc, indent=1, default=str) + "\n")
        print(f"\nwrote {json_file}", file=out)
    return 0
