"""The ``recover`` command (DESIGN.md §6): ``serve``, ``run``, ``show``, ``list``,
``validate``, ``bench``, ``compile``.

It lives in the client package because ``run`` and ``bench`` drive the embedded kitchen,
which the server must never import; ``serve`` and ``compile`` only call into ``recover``.
Every heavy import (the app, the kitchen, the bench) happens inside its sub-command, so
``recover --help`` is instant and ``recover run --url`` works without the server side.

argparse rather than click: the standard library is enough, and ``bench``/``compile``
already parse their own arguments (they are handed ``argv`` as is).

Conventions for people at a terminal: every error is **one line** on stderr
(``recover run: …``) and exit status 2 — argparse's usage errors included, and no
traceback for a missing task, an unreachable server or a refused request; output piped into
``head`` ends quietly (no ``BrokenPipeError``); ``run`` exits 1 when the task was not
completed.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import sys
from collections.abc import Callable, Sequence
from typing import Any, TextIO

from recover.sessions.modes import Mode

__all__ = ["main", "serve_app"]

TICK, CROSS = "✓", "✗"

#: Where ``show`` and ``list`` look for a server without ``--url`` (``recover serve``'s default).
DEFAULT_URL = "http://127.0.0.1:8000"

#: The recovery modes with a line each, from the one list (``recover.sessions.modes``).
MODES = {m.value: m.description for m in Mode}

FAULT_HELP = {
    "drop": "during the STEP-th action, a navigation with something held, the object falls",
    "no_effect": "the STEP-th action does nothing yet reports success",
    "wrong_object": "the STEP-th action is carried out on OBJECT instead (STEP:wrong_object:OBJECT)",
}


class CLIError(Exception):
    """A one-line error for the user (printed as ``recover CMD: message``, exit 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``recover run: error: … (see recover run --help)``."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _nonneg(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more, not {value}")
    return value


def _positive(text: str) -> int:
    value = _nonneg(text)
    if value == 0:
        raise argparse.ArgumentTypeError("must be 1 or more")
    return value


# ---------------------------------------------------------------------------- serve
#: Set by ``recover serve`` for its worker processes: the supervisor's pid (a worker whose
#: supervisor is gone stops, see :func:`_die_with_supervisor`).
_SUPERVISOR_ENV = "RECOVER_SERVE_SUPERVISOR_PID"


def _serve_workers(args: argparse.Namespace, settings: Any) -> int:
    """How many worker processes: ``--workers``, else ``RECOVER_WORKERS``, else one per core.

    ``RECOVER_DB=:memory:`` is one database per process: two workers would be two services
    that do not know each other's sessions, so asking for more than one is refused (a
    CLIError: one line, exit 2) and the per-core default becomes 1."""
    from recover.settings import default_workers

    asked = args.workers if args.workers is not None else settings.workers
    if settings.db == ":memory:":
        if asked is not None and asked > 1:
            raise CLIError(f"--workers {asked} needs a database the workers share, and "
                           "RECOVER_DB=:memory: is private to each process: set RECOVER_DB to "
                           "a file or a postgresql:// URL, or run one worker")
        return 1
    return asked if asked is not None else default_workers()


def _die_with_supervisor() -> None:
    """In a worker process: stop when the ``recover serve`` supervisor dies.

    uvicorn's workers outlive a supervisor killed with SIGKILL and would keep the port and
    serve on; a killed server must be gone as a whole, like a one-process one. On Linux the
    kernel kills the worker with its parent (``PR_SET_PDEATHSIG``); elsewhere a thread
    watches the parent pid."""
    import signal
    import threading

    expected = int(os.environ.get(_SUPERVISOR_ENV, "0") or 0)
    if not expected:
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(1, signal.SIGKILL, 0, 0, 0) == 0:  # PR_SET_PDEATHSIG
            if os.getppid() != expected:  # it died before the call
                os._exit(1)
            return
    except (OSError, AttributeError):
        pass

    def watch() -> None:
        import time

        while os.getppid() == expected:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="supervisor-watch", daemon=True).start()


def serve_app() -> Any:
    """The app of one ``recover serve --workers N`` worker (uvicorn's ``factory=True``
    import string ``recover_client.cli:serve_app``): settings from the environment, which
    the supervisor's workers inherit; each worker starts its own knowledge base (Prolog)."""
    from recover.api.app import create_app
    from recover.settings import get_settings

    _die_with_supervisor()
    return create_app(get_settings())


def _serve(args: argparse.Namespace) -> int:
    import uvicorn

    from recover.api.app import check_database, create_app
    from recover.settings import get_settings

    settings = get_settings()
    workers = _serve_workers(args, settings)
    shown = "localhost" if args.host in ("0.0.0.0", "::") else args.host
    base = f"http://{shown}:{args.port}"
    print(f"RECOVER {base}  ·  playground {base}/docs  ·  session timelines {base}/ui/\n"
          f"database: {_db_shown(settings.db)}  ·  workers: {workers}"
          f"{'  ·  API key required' if settings.api_key_value() else ''}", flush=True)
    options: dict[str, Any] = {"host": args.host, "port": args.port,
                               "log_level": args.log_level, "access_log": args.access_log,
                               "timeout_keep_alive": args.timeout_keep_alive}
    if workers == 1:
        uvicorn.run(create_app(settings), **options)
        return 0
    # Several processes: uvicorn imports the app in each worker. The database is checked
    # here once, so that a bad one is one line, not a traceback from every worker.
    check_database(settings)
    os.environ[_SUPERVISOR_ENV] = str(os.getpid())
    from recover_client import workers as supervisor

    if supervisor.reuse_port_supported():
        # Each worker listens on a socket of its own (SO_REUSEPORT): the kernel spreads the
        # connections evenly, where one shared socket lets a busy worker take most of them.
        try:
            reserved, port = supervisor.reserve(args.host, args.port)
        except OSError as exc:
            raise CLIError(f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}"
                           ) from None
        with reserved:
            return supervisor.Supervisor(workers, args.host, port, options).run()
    # No SO_REUSEPORT (Windows): uvicorn's supervisor and its one shared socket, with
    # TCP_NODELAY on it, which accepted connections inherit: asyncio switches Nagle off
    # only on sockets whose protocol is IPPROTO_TCP, and uvicorn binds with protocol 0,
    # so every small answer would wait for the client's delayed ACK (~40 ms a request).
    from uvicorn.supervisors import Multiprocess

    config = uvicorn.Config("recover_client.cli:serve_app", factory=True, workers=workers,
                            **options)
    sock = config.bind_socket()
    if sock.family in (socket.AF_INET, socket.AF_INET6):
        try:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        except OSError:  # pragma: no cover - a platform without it: correct, only slower
            pass
    Multiprocess(config, sockets=[sock]).run()
    return 0


def _db_shown(db: str) -> str:
    """The database for the startup line: a file's absolute path, a URL without password."""
    if db == ":memory:":
        return "in memory (not kept)"
    if "://" in db:
        from urllib.parse import urlsplit

        u = urlsplit(db)
        host = u.hostname or ""
        return f"{u.scheme}://{host}{f':{u.port}' if u.port else ''}{u.path}"
    from pathlib import Path

    return str(Path(db).expanduser().resolve())


# ---------------------------------------------------------------------------- run
def _load_task(ref: str) -> dict[str, Any]:
    """A built-in task or a task file; what is wrong with a file is a one-line CLIError."""
    from recover_client.tasks import load_task

    try:
        return load_task(ref)
    except json.JSONDecodeError as exc:
        raise CLIError(f"{ref}: not valid JSON (line {exc.lineno}, column {exc.colno}: "
                       f"{exc.msg})") from None
    except UnicodeDecodeError:
        raise CLIError(f"{ref}: not a UTF-8 text file") from None


def _load_episode(task_ref: str, failure: str | None, seed: int) -> tuple[Any, Any, Any]:
    """(task, faults, record) for TASK [--inject FAILURE] (task files / injection module)."""
    task = _load_task(task_ref)
    if failure is None:
        return task, [], None
    from recover_client.injection import inject

    try:
        episode = inject(task, int(failure) if failure.isdigit() else failure, seed=seed,
                         strict=False)
    except ValueError as exc:  # an unknown class, or no realistic way to inject it here
        raise CLIError(str(exc)) from None
    record = getattr(episode, "record", None)
    if isinstance(record, dict) and record.get("outside_paper_grid"):
        print(f"note: {failure} in {record.get('task')} is not one of the paper's 90 pairs "
              f"(a grey cell of Table 4); injected anyway: {record.get('mechanism')}",
              file=sys.stderr)
    faults = list(getattr(episode, "faults", []) or [])
    return episode.task, faults, getattr(episode, "record", None)


def _make_env(faults: list[Any], seed: int) -> Any:
    """The embedded kitchen, with the injection's runtime faults."""
    from recover_client import kitchen

    factory: Callable[..., Any] | None = getattr(kitchen, "Kitchen", None)
    if factory is None:
        raise CLIError("recover_client.kitchen offers no Kitchen")
    try:
        return factory(faults=faults, seed=seed)
    except TypeError:
        return factory(faults=faults)


def _text(action: Any) -> str:
    if isinstance(action, dict):
        return str(action.get("text") or f"{action['name']}({', '.join(action['args'])})")
    return str(action)


def _plan_text(plan: Sequence[Any], limit: int = 8) -> str:
    shown = " → ".join(_text(a) for a in plan[:limit])
    return shown + (f" → … (+{len(plan) - limit})" if len(plan) > limit else "")


def _print_failures(failures: Sequence[dict[str, Any]], out: TextIO, indent: str) -> None:
    for f in failures:
        cats = ", ".join(f.get("categories") or [])
        print(f"{indent}{f['class']}" + (f" [{cats}]" if cats else "") +
              f": {f.get('explanation', '')}", file=out)


def _print_recovery(rec: dict[str, Any] | None, out: TextIO, indent: str) -> None:
    if rec is None:
        return
    flags = [rec.get("source", "?"), "validated" if rec.get("validated") else "not validated"]
    if rec.get("strategy"):
        flags.append(f"strategy {rec['strategy']}")
    llm = rec.get("llm") or {}
    if llm.get("calls"):
        flags.append(f"{llm['calls']} LLM call(s), {llm.get('tokens', 0)} tokens, "
                     f"US$ {llm.get('cost_usd', 0.0):.4f}")
    if rec.get("plan"):
        print(f"{indent}recovery ({', '.join(flags)}): {_plan_text(rec['plan'])}", file=out)
    else:
        print(f"{indent}no recovery ({', '.join(flags)})", file=out)
    if rec.get("reason"):
        print(f"{indent}  reason: {rec['reason']}", file=out)
    for i, rnd in enumerate(rec.get("rounds") or [], 1):
        grounded = rnd.get("grounded") or []
        if grounded:
            g = ", ".join(
                f"{x.get('text', '?')!r}→{_text(x['action']) if x.get('action') else '∅'}"
                for x in grounded[:6])
            print(f"{indent}  LLM round {i}: {g}", file=out)
        if rnd.get("validation") is not None:
            print(f"{indent}  LLM round {i} validation: {_validation_text(rnd['validation'])}", file=out)


def _validation_text(v: Any) -> str:
    """A validation verdict in words (it is a dict: valid, failed_step, reason, failure)."""
    if not isinstance(v, dict):
        return str(v)
    if v.get("valid"):
        return "valid"
    where = f" at step {v['failed_step']}" if v.get("failed_step") is not None else ""
    cls = f" ({v['failure']})" if v.get("failure") else ""
    return f"invalid{where}{cls}: {v.get('reason') or 'rejected by the validator'}"


class Timeline:
    """The live, human-readable output of ``recover run`` (and of ``recover show``)."""

    def __init__(self, out: TextIO, *, show_id: bool = False) -> None:
        self.out = out
        self.show_id = show_id

    def session(self, session: dict[str, Any]) -> None:
        if self.show_id and session.get("id"):
            print(f"session {session['id']}", file=self.out)
        pc = session.get("plan_check") or {}
        n = len(session.get("plan") or [])
        if pc.get("failures"):
            print(f"plan check: {len(pc['failures'])} failure(s) predicted", file=self.out)
            _print_failures(pc["failures"], self.out, "    ")
            if pc.get("adopted"):
                print(f"    repaired plan adopted ({n} steps): {_plan_text(session['plan'])}",
                      file=self.out)
            else:
                _print_recovery(pc.get("recovery"), self.out, "    ")
        else:
            print(f"plan check: ok ({n} steps)" if pc.get("checked") else
                  f"plan: {n} steps (not checked)", file=self.out)

    def event(self, action: Any, v: dict[str, Any], *, index: int, sound: str | None = None,
              executed_ok: bool = True, error_message: str | None = None) -> None:
        """One line for one verdict, then its failures and recovery, indented by depth."""
        ok = v.get("status") == "success"
        mark = f"{TICK} success" if ok else f"{CROSS} failure"
        extra = "" if executed_ok else f"  (executor: {error_message or 'failed'})"
        shown_sound = f"  ♪ {sound}" if sound else ""
        dev = "  [deviation]" if v.get("deviated") else ""
        depth = int(v.get("recovery_depth") or 0)
        nest = f"  [nested failure, depth {depth}]" if depth > 1 and not ok else ""
        text = _text(action) if action else "(observation)"
        print(f"{index:3d} {text:<44} {mark}{shown_sound}{extra}{dev}{nest}", file=self.out)
        pad = "      " + "  " * max(0, depth - 1)
        _print_failures(v.get("failures") or [], self.out, pad)
        _print_recovery(v.get("recovery"), self.out, pad)
        self.out.flush()

    def step(self, step: Any, index: int) -> None:
        self.event(step.action, step.response, index=index, sound=step.sound,
                   executed_ok=step.executed_ok, error_message=step.error_message)


def _parse_faults(specs: Sequence[str]) -> list[dict[str, Any]]:
    """``--fault STEP:KIND[:OBJECT]`` → kitchen faults; a bad one is a CLIError."""
    from recover_client.kitchen import FAULT_KINDS

    faults = []
    for spec in specs:
        step, _, rest = spec.partition(":")
        kind, _, obj = rest.partition(":")
        if not step.isdigit() or int(step) < 1 or kind not in FAULT_KINDS:
            raise CLIError(f"--fault wants STEP:KIND with STEP ≥ 1 and KIND one of "
                           f"{', '.join(FAULT_KINDS)} (wrong_object as STEP:wrong_object:OBJECT), "
                           f"not {spec!r}")
        if kind == "wrong_object" and not obj:
            raise CLIError(f"--fault {spec!r}: wrong_object needs the object used instead "
                           "(STEP:wrong_object:OBJECT)")
        if kind != "wrong_object" and obj:
            raise CLIError(f"--fault {spec!r}: only wrong_object takes an object")
        fault: dict[str, Any] = {"step": int(step), "kind": kind, "cli": spec}
        if obj:
            fault["object"] = obj
        faults.append(fault)
    return faults


def _unfired(faults: Sequence[dict[str, Any]], env: Any, steps: Sequence[Any]) -> list[str]:
    """One note per --fault that never fired (a drop needs a navigation with something held;
    a step past the end of the run never comes)."""
    fired = {(f.get("step"), f.get("kind")) for f in getattr(env, "applied_faults", [])}
    notes = []
    for f in faults:
        if "cli" not in f or (f["step"], f["kind"]) in fired:
            continue
        if f["step"] > len(steps):
            why = f"the run executed only {len(steps)} action(s)"
        else:
            act = _text(steps[f["step"] - 1].action)
            why = (f"action {f['step']} was {act}: a drop happens only while navigating with "
                   "something held" if f["kind"] == "drop" else f"action {f['step']} was {act}")
        notes.append(f"note: --fault {f['cli']} did not fire ({why})")
    return notes


def _run(args: argparse.Namespace) -> int:
    from recover_client.client import RecoverClient
    from recover_client.controller import Controller

    extra = _parse_faults(args.fault)
    task, faults, record = _load_episode(args.task, args.inject, args.seed)
    faults = [*faults, *extra]
    env = _make_env([{k: v for k, v in f.items() if k != "cli"} for f in faults], args.seed)
    mode_shown = args.mode
    if args.url:
        client = RecoverClient(args.url, api_key=args.api_key)
        mode_shown = args.mode or "the server's default"
    else:
        from recover.api.app import create_app
        from recover.settings import Settings

        overrides: dict[str, Any] = {}
        if not os.environ.get("RECOVER_DB"):
            overrides["db"] = ":memory:"  # a demo run leaves no file behind
        settings = Settings(**overrides)
        mode_shown = args.mode or settings.recovery_mode
        if Mode(mode_shown).uses_llm and not settings.llm_configured:
            print(f"note: --mode {mode_shown} but no LLM is configured (set RECOVER_LLM_MODEL, "
                  "and RECOVER_LLM_API_BASE for a local server): every recovery falls back to "
                  "the symbolic planner", file=sys.stderr)
        client = RecoverClient(app=create_app(settings), api_key=args.api_key)
    out = sys.stdout
    timeline = None if args.json else Timeline(out, show_id=bool(args.url))
    name = getattr(task, "name", None) or (task.get("name") if isinstance(task, dict) else "")
    tid = getattr(task, "id", None) or (task.get("id") if isinstance(task, dict) else args.task)
    if timeline is not None:
        head = f"RECOVER · {tid} {name}"
        if args.inject:
            head += f" · injected {args.inject} (seed {args.seed})"
        print(head + f" · mode {mode_shown}" + (f" · {args.url}" if args.url else ""), file=out)
    with client:
        controller = Controller(client, env, mode=args.mode, max_steps=args.max_steps,
                                on_step=timeline.step if timeline else None,
                                on_session=timeline.session if timeline else None)
        result = controller.run(task)
    for note in _unfired(faults, env, result.steps):
        print(note, file=sys.stderr)
    if args.json:
        payload = {"task": tid, "failure": args.inject, **{
            k: v for k, v in result.to_dict().items() if k != "task"}}
        if record is not None:
            payload["injection"] = record if isinstance(record, dict) else str(record)
        print(json.dumps(payload, indent=2, default=str))
    else:
        cost = result.cost or {}
        verdicts = (f"detected {TICK if result.detected else CROSS}  "
                    f"recovered {TICK if result.recovered else CROSS}  ")
        if args.inject is None:  # a clean run: any reported failure is a false positive
            verdicts = ("no failure reported  " if not result.detected
                        else f"{CROSS} failure reported on a clean run  ")
        print(f"result: {verdicts}"
              f"completed {TICK if result.completed else CROSS}   "
              f"({len(result.steps)} steps, {cost.get('llm_calls', 0)} LLM calls, "
              f"US$ {float(cost.get('cost_usd', 0.0)):.4f}, {result.seconds:.2f} s"
              + (f", stopped: {result.stopped}" if result.stopped != "done" else "") + ")",
              file=out)
        if args.url:
            print(f"session {result.session_id}: recover show {result.session_id} --url "
                  f"{args.url}  ·  {args.url.rstrip('/')}/ui/sessions/{result.session_id}",
                  file=out)
    return 0 if result.completed else 1


# ---------------------------------------------------------------------------- show
def _client_for(args: argparse.Namespace) -> Any:
    from recover_client.client import RecoverClient

    return RecoverClient(args.url or os.environ.get("RECOVER_URL") or DEFAULT_URL,
                         api_key=args.api_key)


def _show(args: argparse.Namespace) -> int:
    """``recover show SESSION``: the timeline of a server session, as ``run`` prints it."""
    with _client_for(args) as client:
        detail = client.get_session(args.session)
        events = client.events(args.session)
    if args.json:
        print(json.dumps({"session": detail, "events": events}, indent=2, default=str))
        return 0
    out = sys.stdout
    cost = detail.get("cost") or {}
    task = detail.get("task") or {}
    print(f"RECOVER · session {detail['id']} · {task.get('name', '')} · mode "
          f"{detail.get('mode')} · {'done' if detail.get('done') else 'in progress'}", file=out)
    Timeline(out).session(detail)
    timeline = Timeline(out)
    for e in events:
        v = e["verdict"]
        timeline.event(e.get("action"), v, index=int(e["seq"]), sound=e.get("sound"),
                       executed_ok=e.get("action_success") is not False)
    lat = cost.get("latency") or {}
    print(f"cost: {cost.get('llm_calls', 0)} LLM calls, {cost.get('tokens', 0)} tokens, "
          f"US$ {float(cost.get('cost_usd', 0.0)):.4f}; latency mean "
          f"{float(lat.get('mean_ms', 0.0)):.1f} ms, max {float(lat.get('max_ms', 0.0)):.1f} ms",
          file=out)
    return 0


# ---------------------------------------------------------------------------- list
def _list(args: argparse.Namespace) -> int:
    """``recover list tasks|failures|faults|actions``."""
    out = sys.stdout
    rows: list[dict[str, Any]]
    if args.what == "tasks":
        from recover_client.tasks import TASK_IDS, load_task

        rows = []
        for tid in TASK_IDS:
            t = load_task(tid)
            rows.append({"id": tid, "name": t["name"], "steps": len(t["plan"]),
                         "objects": len(t.get("objects") or [])})
        text = [f"{r['id']:<4} {r['name']:<34} {r['steps']:>3} steps  {r['objects']} objects"
                for r in rows]
        text.append("a task file works too: recover run path/to/task.json "
                    "(format: docs/README-ux.md, 'Task files')")
    elif args.what == "failures":
        from recover_client.injection import FAILURE_ORDER, POSSIBLE_PAIRS

        rows = []
        for i, f in enumerate(FAILURE_ORDER, 1):
            tasks = sorted((t for t, g in POSSIBLE_PAIRS if g == f), key=lambda t: int(t[1:]))
            rows.append({"number": i, "failure": f, "tasks": tasks})
        text = [f"({r['number']:>2}) {r['failure']:<36} {' '.join(r['tasks'])}" for r in rows]
        text.append("recover run TASK --inject FAILURE (name or number); the tasks listed are "
                    "the paper's Table 4 pairs")
    elif args.what == "faults":
        rows = [{"kind": k, "meaning": v} for k, v in FAULT_HELP.items()]
        text = [f"{r['kind']:<13} {r['meaning']}" for r in rows]
        text.append("recover run TASK --fault STEP:KIND (repeatable); a fault inside a recovery "
                    "plan makes a nested failure")
    else:  # actions: from the service itself (GET /v1/ontology/actions)
        if args.url:
            client_cm = _client_for(args)
        else:
            from recover.api.app import create_app
            from recover.settings import Settings
            from recover_client.client import RecoverClient

            client_cm = RecoverClient(app=create_app(Settings(db=":memory:")))
        with client_cm as client:
            rows = client.actions()
        text = []
        for a in rows:
            text.append(f"{a['signature']:<22} {a.get('kind') or ''}")
            text.append(f"    needs: {'; '.join(a['preconditions'])}")
            text.append(f"    does:  {'; '.join(a['effects'])}")
    if args.json:
        print(json.dumps(rows, indent=2), file=out)
    else:
        print("\n".join(text), file=out)
    return 0


# ---------------------------------------------------------------------------- validate
def _validate(args: argparse.Namespace) -> int:
    """``recover validate TASK_FILE``: the file's shape, then the service's plan check in
    the file's own scene (laid out by the embedded kitchen). Exit 0 when sound, 1 when the
    plan check predicts failures, 2 when the file cannot be used."""
    from recover_client.controller import task_payload, thor_observation
    from recover_client.kitchen import Kitchen

    task = _load_task(args.task_file)
    for key, kind in (("plan", list), ("success", dict), ("scene", dict)):
        if not isinstance(task.get(key), kind):
            raise CLIError(f"{args.task_file}: {key!r} must be a JSON {kind.__name__}")
    try:
        metadata = Kitchen().reset(task)
    except (ValueError, KeyError, TypeError) as exc:
        raise CLIError(f"{args.task_file}: the scene cannot be laid out: {exc}") from None
    if args.url:
        client_cm = _client_for(args)
    else:
        from recover.api.app import create_app
        from recover.settings import Settings
        from recover_client.client import RecoverClient

        client_cm = RecoverClient(app=create_app(Settings(db=":memory:")))
    with client_cm as client:
        session = client.create_session(task_payload(task), humans=task.get("humans") or [],
                                         observation=thor_observation(metadata))
        try:
            client.delete_session(session["id"])
        except Exception:  # noqa: BLE001 - the check is what counts, not the clean-up
            pass
    pc = session.get("plan_check") or {}
    out = sys.stdout
    n = len(task["plan"])
    if not pc.get("failures"):
        print(f"{args.task_file}: ok — {task.get('id', '')} {task['name']}: {n} steps, "
              f"{len(task['scene'].get('objects') or [])} objects; the plan check predicts no "
              "failure", file=out)
        return 0
    print(f"{args.task_file}: the plan check predicts {len(pc['failures'])} failure(s)", file=out)
    _print_failures(pc["failures"], out, "    ")
    if pc.get("adopted"):
        print(f"    the service would follow a repaired plan ({len(session['plan'])} steps): "
              f"{_plan_text(session['plan'])}", file=out)
    return 1


# ---------------------------------------------------------------------------- delegates
def _bench(argv: list[str]) -> int:
    from recover_client.bench import main as bench_main

    return int(bench_main(argv) or 0)


def _compile(argv: list[str]) -> int:
    from recover.compiler import main as compile_main

    return int(compile_main(argv) or 0)


# ---------------------------------------------------------------------------- main
def _run_epilog() -> str:
    from recover_client.injection import FAILURE_ORDER
    from recover_client.tasks import TASK_IDS

    fails = "\n".join(f"  ({i:>2}) {f}" for i, f in enumerate(FAILURE_ORDER, 1))
    faults = "\n".join(f"  {k:<13} {v}" for k, v in FAULT_HELP.items())
    modes = "\n".join(f"  {k:<16} {v}" for k, v in MODES.items())
    return (f"tasks: {' '.join(TASK_IDS)} (recover list tasks), or a task file\n"
            f"failures for --inject (name or number; recover list failures):\n{fails}\n"
            f"faults for --fault STEP:KIND:\n{faults}\nmodes:\n{modes}\n"
            "example: recover run T4 --inject EnclosedObjectFailure")


def _add_api_key(p: argparse.ArgumentParser) -> None:
    """The --api-key option of every subcommand that may talk to a server."""
    p.add_argument("--api-key", default=os.environ.get("RECOVER_API_KEY") or None,
                   help="the server's API key (default: $RECOVER_API_KEY)")


def _parser() -> argparse.ArgumentParser:
    fmt = argparse.RawDescriptionHelpFormatter
    p = _Parser(prog="recover", description="RECOVER: online robot failure "
                "detection and recovery (OntoThor + SWI-Prolog).")
    sub = p.add_subparsers(dest="command", parser_class=_Parser,
                           metavar="{serve,run,show,list,validate,bench,compile}")

    s = sub.add_parser("serve", help="run the HTTP service (settings: RECOVER_* variables)",
                       formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                       description="Run the HTTP service. Settings are RECOVER_* environment "
                       "variables (RECOVER_DB, RECOVER_API_KEY, RECOVER_LLM_MODEL, …). It "
                       "prints the playground (/docs) and timeline (/ui/) URLs at startup.")
    s.add_argument("--host", default="127.0.0.1", help="address to listen on")
    s.add_argument("--port", type=_positive, default=8000, help="port to listen on")
    s.add_argument("--workers", type=_positive, default=None, metavar="N",
                   help="worker processes, each with its own Prolog; any of them serves any "
                        "session (default: $RECOVER_WORKERS, else one per core; 1 with "
                        "RECOVER_DB=:memory:)")
    s.add_argument("--log-level", default="info",
                   choices=["critical", "error", "warning", "info", "debug"], help="log level")
    s.add_argument("--access-log", action=argparse.BooleanOptionalAction, default=True,
                   help="log every request")
    # A robot keeps its connection while it executes an action (seconds); uvicorn's 5 s
    # default would make it reconnect, and race, between most steps.
    s.add_argument("--timeout-keep-alive", type=_positive, default=75, metavar="SECONDS",
                   help="keep an idle connection open this long (a robot executes between "
                        "steps)")

    r = sub.add_parser("run", help="drive the embedded kitchen through the service",
                       formatter_class=fmt, epilog=_run_epilog(),
                       description="Run a task in the embedded kitchen, judged online by the "
                       "service (in-process unless --url), printing the live timeline.")
    r.add_argument("task", metavar="TASK", help="T1…T12 or a task file")
    r.add_argument("--inject", metavar="FAILURE",
                   help="failure class (or its number 1–12) to inject")
    r.add_argument("--mode", choices=list(MODES),
                   help="how failures are recovered (default: RECOVER_RECOVERY_MODE, "
                        "symbolic); see below")
    r.add_argument("--url", help="a running server (default: an in-process one)")
    _add_api_key(r)
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--seed", type=_nonneg, default=0,
                   help="which of the injection's candidate places (default 0)")
    r.add_argument("--max-steps", type=_positive, default=None,
                   help="step bound (default: 3 × plan length + 20)")
    r.add_argument("--fault", action="append", default=[], metavar="STEP:KIND",
                   help="an extra runtime fault, e.g. 13:no_effect or 8:drop (repeatable): "
                        "a fault inside a recovery plan makes a nested failure")

    sh = sub.add_parser("show", help="the timeline of a server session",
                        description="Print the timeline of a session of a running server "
                        "(as recover run prints it); the page is URL/ui/sessions/SESSION.")
    sh.add_argument("session", metavar="SESSION", help="session id")
    sh.add_argument("--url", help=f"the server (default: $RECOVER_URL or {DEFAULT_URL})")
    _add_api_key(sh)
    sh.add_argument("--json", action="store_true", help="print the session and its events")

    ls = sub.add_parser("list", help="tasks, failures, faults or actions",
                        description="List the tasks, the failures --inject takes, the faults "
                        "--fault takes, or the actions a plan may use (with what they need "
                        "and do, from the service).")
    ls.add_argument("what", choices=["tasks", "failures", "faults", "actions"])
    ls.add_argument("--url", help="for actions: ask this server (default: in-process)")
    _add_api_key(ls)
    ls.add_argument("--json", action="store_true", help="print JSON")

    v = sub.add_parser("validate", help="check a task file (shape, scene, plan check)",
                       description="Check a task file: its fields, its scene (laid out by "
                       "the embedded kitchen) and the service's plan check in that scene. "
                       "Exit 0: sound; 1: failures predicted; 2: unusable file.")
    v.add_argument("task_file", metavar="TASK_FILE")
    v.add_argument("--url", help="ask this server (default: in-process)")
    _add_api_key(v)

    sub.add_parser("bench", help="the paper's evaluation, or --generated N episodes (see recover bench --help)",
                   add_help=False)
    sub.add_parser("compile", help="compile ontology_ttl/*.ttl to Prolog", add_help=False)
    return p


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "serve": _serve, "run": _run, "show": _show, "list": _list, "validate": _validate}


def _dispatch(args_list: list[str]) -> int:
    if args_list and args_list[0] == "bench":
        return _bench(args_list[1:])
    if args_list and args_list[0] == "compile":
        return _compile(args_list[1:])
    parser = _parser()
    args = parser.parse_args(args_list)
    command = COMMANDS.get(args.command or "")
    if command is None:
        parser.print_help()
        return 2
    return command(args)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``recover`` console script (errors: one line, exit 2)."""
    from recover_client.client import RecoverError

    args_list = list(sys.argv[1:] if argv is None else argv)
    name = "recover" + (f" {args_list[0]}" if args_list and not args_list[0].startswith("-")
                        else "")
    try:
        return _dispatch(args_list)
    except BrokenPipeError:
        # `recover … | head`: the reader left. Point stdout at /dev/null so that the
        # interpreter's final flush cannot raise again, and exit like a killed writer.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    except (CLIError, RecoverError, FileNotFoundError, IsADirectoryError,
            PermissionError) as exc:
        print(f"{name}: {_one_line(exc)}", file=sys.stderr)
        return 2
    except json.JSONDecodeError as exc:
        print(f"{name}: not valid JSON: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # a task file that is JSON but not a task, and the like
        print(f"{name}: {_one_line(exc)}", file=sys.stderr)
        return 2


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text[:500] or type(exc).__name__


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
