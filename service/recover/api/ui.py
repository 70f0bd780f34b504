"""``GET /ui/`` and ``GET /ui/sessions/{id}``: the human-readable session timeline (DESIGN.md §5).

A page for the person who watches the robot, not for the robot: every step with its action,
sound and verdict; failures with class, categories, explanation and evidence; recoveries
with strategy, plan and source; the nesting depth; the cost; and the scene graph of one
chosen step drawn as a picture.

Decisions, written down here because DESIGN.md is silent on them:

* **Server-rendered, no external assets.** The HTML, its CSS and the scene-graph SVG are
  built here with the standard library (``html.escape`` on every value that came from a
  client: object ids are opaque strings and may hold ``<script>``). There is no JavaScript
  at all, so the page works offline, behind any proxy, and in a text browser; choosing the
  step whose scene is drawn is a plain link (``?step=N``).
* **The data is the public contract's.** The page reads ``SessionService.get`` and
  ``SessionService.events`` — the same dicts ``GET /v1/sessions/{id}`` and ``…/events``
  return — so it can never show something the API would not.
* **API key.** ``/ui`` is outside ``/v1``; when ``RECOVER_API_KEY`` is set it still requires
  the key (a session's timeline is the robot's data), accepted as ``Authorization: Bearer``,
  ``X-API-Key``, or — because a browser address bar cannot send headers — ``?key=KEY``.
  The links of the page carry the key on, so one entered URL is enough.
* **Scene-graph layout.** Containment (``inside``, ``on_top_of``) makes a forest: each
  object hangs under what it is in or on; every tree is laid out with its leaves side by
  side and parents centred above them, and the trees are wrapped into rows. The other
  relations (``blocking``, ``left_of``, ``right_of``, ``above``, ``under``) are drawn as
  dashed arrows; ``near`` is drawn only for the objects of the step's action (a kitchen has
  dozens of ``near`` edges, which would hide everything else). The action's objects are
  outlined in blue and the objects named in the failure evidence in red.
"""

from __future__ import annotations

import hmac
import html
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Annotated, Any
from urllib.parse import urlencode

from fastapi import APIRouter, Depends, Query, Request
from fastapi.responses import HTMLResponse

from recover.api.deps import ServiceDep, SessionId
from recover.api.errors import RecoverAPIError, Unauthorized

router = APIRouter(prefix="/ui", include_in_schema=False)

CONTAINMENT = ("inside", "on_top_of")
#: Relations drawn as dashed arrows between any two objects.
SIDE_RELATIONS = ("blocking", "left_of", "right_of", "above", "under")

CSS = """
body{font:14px/1.4 system-ui,-apple-system,'Segoe UI',sans-serif;margin:0;color:#1d2430;
     background:#f6f7f9}
header{background:#1d2430;color:#fff;padding:10px 20px}
header a{color:#9cc3ff}
main{padding:12px 20px;max-width:1400px}
h1{font-size:20px;margin:4px 0}h2{font-size:16px;margin:18px 0 6px}
table{border-collapse:collapse;background:#fff;width:100%}
th,td{border-bottom:1px solid #e1e4e8;padding:4px 8px;text-align:left;vertical-align:top}
th{background:#eef1f5;font-weight:600}
tr.failure>td{background:#fff1f0}tr.chosen[data-seq]>td{font-weight:600}
tr.chosen>td:first-child{box-shadow:inset 4px 0 #3b7ddd}
.ok{color:#1a7f37;font-weight:600}.bad{color:#cf222e;font-weight:600}
.muted{color:#6a737d}.tag{display:inline-block;border-radius:3px;padding:0 5px;
  margin-right:4px;background:#eef1f5;font-size:12px}
.cat{background:#ffe4e1}.src{background:#e0efff}
code{font:12px ui-monospace,Menlo,Consolas,monospace;background:#eef1f5;padding:0 3px;
     border-radius:3px}
ul{margin:2px 0;padding-left:18px}.facts{display:flex;gap:24px;flex-wrap:wrap}
.facts div{background:#fff;padding:6px 12px;border:1px solid #e1e4e8;border-radius:4px}
.detail{padding-left:calc(16px * var(--depth, 0))}
svg text{font:11px system-ui,sans-serif}
"""


# ------------------------------------------------------------------------------ access
async def require_ui_key(request: Request,
                         key: Annotated[str | None, Query(max_length=500)] = None) -> None:
    """401 unless the key is given (only when RECOVER_API_KEY is set); see the docstring."""
    expected = request.app.state.settings.api_key_value()
    if expected is None:
        return
    auth = request.headers.get("authorization", "")
    offered = [v for v in (auth[7:] if auth.lower().startswith("bearer ") else None,
                           request.headers.get("x-api-key"), key) if v]
    if not any(hmac.compare_digest(v.encode(), expected.encode()) for v in offered):
        raise Unauthorized("missing API key" if not offered else "invalid API key",
                           details={"accepted": ["Authorization: Bearer KEY", "X-API-Key: KEY",
                                                 "?key=KEY"]})


# ------------------------------------------------------------------------------ helpers
def esc(value: Any) -> str:
    """HTML-escape anything (client strings included), quotes too."""
    return html.escape("" if value is None else str(value), quote=True)


def iso(epoch: float | None) -> str:
    """An epoch time as ISO 8601 UTC, to the second."""
    if epoch is None:
        return ""
    return datetime.fromtimestamp(float(epoch), tz=UTC).isoformat(timespec="seconds")


def action_text(action: Mapping[str, Any] | None) -> str:
    """``name(arg, …)`` of an action view (or ``observe`` for an observation event)."""
    if not action:
        return "observe"
    return str(action.get("text") or f"{action['name']}({', '.join(action['args'])})")


def evidence_text(item: Any) -> str:
    """One evidence fact in words: ``e5: mug_1 inside robot_gripper``."""
    if not isinstance(item, Mapping):
        return str(item)
    where = f"{item['event']}: " if item.get("event") else ""
    parts = []
    for k, v in item.items():
        if k == "event":
            continue
        if k in ("triple", "state") and isinstance(v, Sequence) and not isinstance(v, str):
            parts.append(" ".join(str(x) for x in v))
        elif isinstance(v, Sequence) and not isinstance(v, str):
            parts.append(f"{k} " + " ".join(str(x) for x in v))
        else:
            parts.append(f"{k} {v}")
    return where + ", ".join(parts)


def evidence_objects(failures: Iterable[Mapping[str, Any]]) -> set[str]:
    """Object ids named by the triples and states of the failures' evidence."""
    ids: set[str] = set()
    for f in failures:
        for item in f.get("evidence") or []:
            if not isinstance(item, Mapping):
                continue
            if isinstance(item.get("triple"), list) and len(item["triple"]) == 3:
                ids.update(str(x) for x in (item["triple"][0], item["triple"][2]))
            if isinstance(item.get("state"), list) and item["state"]:
                ids.add(str(item["state"][0]))
            if item.get("object"):
                ids.add(str(item["object"]))
    return ids


def _url(path: str, key: str | None, **params: Any) -> str:
    q = {k: v for k, v in params.items() if v is not None}
    if key:
        q["key"] = key
    return path + (f"?{urlencode(q)}" if q else "")


def _page(title: str, body: str, key: str | None) -> HTMLResponse:
    nav = (f'<a href="{esc(_url("/ui/", key))}">sessions</a> · '
           f'<a href="/docs">API playground (/docs)</a>')
    return HTMLResponse(
        "<!doctype html><html lang=en><head><meta charset=utf-8>"
        f"<meta name=viewport content='width=device-width'><title>{esc(title)}</title>"
        f"<style>{CSS}</style></head><body><header><strong>RECOVER</strong> · {nav}</header>"
        f"<main>{body}</main></body></html>")


# ------------------------------------------------------------------------------ scene graph
@dataclass
class _Node:
    id: str
    cls: str
    states: list[str]
    children: list[_Node] = field(default_factory=list)
    x: float = 0.0
    y: float = 0.0
    width: float = 0.0   # of the subtree, in slots


NODE_W, NODE_H, GAP_X, GAP_Y, MAX_ROW = 132, 46, 14, 34, 1300


def _node_label(node: _Node) -> tuple[str, str]:
    states = ", ".join(node.states)
    return node.id, f"{node.cls}" + (f" · {states}" if states else "")


def scene_svg(observation: Mapping[str, Any] | None, *, focus: Iterable[str] = (),
              alert: Iterable[str] = ()) -> str:
    """The observation's scene graph as an inline SVG (see the module docstring's layout).

    ``focus`` ids (the action's objects) get a blue outline, ``alert`` ids (named in the
    failure evidence) a red one.
    """
    observation = observation or {}
    focus, alert = set(focus), set(alert)
    nodes: dict[str, _Node] = {}
    for o in observation.get("objects") or []:
        if isinstance(o, Mapping) and o.get("id") is not None:
            oid = str(o["id"])
            nodes[oid] = _Node(oid, str(o.get("class") or "?"),
                               [str(s) for s in o.get("states") or []])
    triples = [tuple(str(x) for x in t) for t in observation.get("triples") or []
               if isinstance(t, Sequence) and len(t) == 3]
    for s, _, o in triples:  # the gripper and anything only named in a triple
        for oid in (s, o):
            if oid not in nodes and oid != "nothing":
                nodes[oid] = _Node(oid, "RobotGripper" if oid == "robot_gripper" else "?", [])
    parent: dict[str, str] = {}
    for s, p, o in triples:
        if p in CONTAINMENT and s in nodes and o in nodes and s not in parent and s != o:
            # never make a cycle (a noisy observation may say both a in b and b in a)
            anc, seen = o, set()
            while anc in parent and anc not in seen:
                seen.add(anc)
                anc = parent[anc]
            if anc != s:
                parent[s] = o
                nodes[o].children.append(nodes[s])
    held = [s for s, p, o in triples if p == "inside" and o == "robot_gripper" and s != "nothing"]
    roots = [n for k, n in nodes.items() if k not in parent]
    roots.sort(key=lambda n: (n.id != "robot_gripper", -len(n.children), n.id))

    def measure(n: _Node) -> float:
        n.children.sort(key=lambda c: c.id)
        n.width = max(1.0, sum(measure(c) for c in n.children))
        return n.width

    def depth(n: _Node) -> int:
        return 1 + max((depth(c) for c in n.children), default=0)

    slot = NODE_W + GAP_X
    row_y, x0, row_h, width = 10.0, 10.0, 0, 0.0

    def place(n: _Node, left: float, top: float) -> None:
        n.y = top
        if not n.children:
            n.x = left
            return
        cx = left
        for c in n.children:
            place(c, cx, top + NODE_H + GAP_Y)
            cx += c.width * slot
        n.x = (n.children[0].x + n.children[-1].x) / 2

    for r in roots:
        w = measure(r) * slot
        if x0 > 10 and x0 + w > MAX_ROW:
            row_y += row_h * (NODE_H + GAP_Y)
            x0, row_h = 10.0, 0
        place(r, x0, row_y)
        x0 += w
        width = max(width, x0)
        row_h = max(row_h, depth(r))
    height = row_y + row_h * (NODE_H + GAP_Y) + 10

    parts: list[str] = [
        (f'<svg xmlns="http://www.w3.org/2000/svg" id="scene-graph" role="img" '
         f'width="{math.ceil(width) + 10}" height="{math.ceil(height)}" '
         f'viewBox="0 0 {math.ceil(width) + 10} {math.ceil(height)}">'),
        "<title>scene graph</title>",
        ('<defs><marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" '
         'markerHeight="7" orient="auto-start-reverse"><path d="M0,0L10,5L0,10z" '
         'fill="#8250df"/></marker></defs>')]

    def mid_top(n: _Node) -> tuple[float, float]:
        return n.x + NODE_W / 2, n.y

    def mid_bottom(n: _Node) -> tuple[float, float]:
        return n.x + NODE_W / 2, n.y + NODE_H

    for child, par in parent.items():  # containment edges, labelled
        (x1, y1), (x2, y2) = mid_bottom(nodes[par]), mid_top(nodes[child])
        rel = next(p for s, p, o in triples if s == child and o == par and p in CONTAINMENT)
        parts.append(f'<line x1="{x1:.0f}" y1="{y1:.0f}" x2="{x2:.0f}" y2="{y2:.0f}" '
                     f'stroke="#9aa4b2" stroke-width="1.3"/>')
        parts.append(f'<text x="{(x1 + x2) / 2 + 3:.0f}" y="{(y1 + y2) / 2 + 3:.0f}" '
                     f'fill="#6a737d">{esc(rel)}</text>')
    for s, p, o in triples:
        if s not in nodes or o not in nodes or s == o:
            continue
        if p in SIDE_RELATIONS or (p == "near" and (s in focus or o in focus)):
            a, b = nodes[s], nodes[o]
            colour = "#cf222e" if p == "blocking" else "#8250df"
            if abs(a.y - b.y) < 1:  # same row: an arc under the boxes
                x1, x2 = a.x + NODE_W / 2, b.x + NODE_W / 2
                y = a.y + NODE_H
                cx, cy = (x1 + x2) / 2, y + GAP_Y * 0.9
                d = f"M{x1:.0f},{y:.0f} Q{cx:.0f},{cy:.0f} {x2:.0f},{y:.0f}"
                lx, ly = cx, (y + cy) / 2 + 8
            else:  # another row: a straight arrow between the facing sides
                up = a.y > b.y
                x1, y1 = a.x + NODE_W / 2, a.y + (0 if up else NODE_H)
                x2, y2 = b.x + NODE_W / 2, b.y + (NODE_H if up else 0)
                d = f"M{x1:.0f},{y1:.0f} L{x2:.0f},{y2:.0f}"
                lx, ly = (x1 + x2) / 2 - 12, (y1 + y2) / 2
            parts.append(f'<path class="rel rel-{esc(p)}" d="{d}" fill="none" '
                         f'stroke="{colour}" stroke-dasharray="4 3" marker-end="url(#arrow)"/>')
            parts.append(f'<text x="{lx:.0f}" y="{ly:.0f}" fill="{colour}" '
                         f'text-anchor="middle">{esc(p)}</text>')
    for n in nodes.values():
        if n.id in alert:
            stroke, sw = "#cf222e", 2.5
        elif n.id in focus:
            stroke, sw = "#3b7ddd", 2.5
        else:
            stroke, sw = "#9aa4b2", 1
        fill = "#fff7e6" if n.id == "robot_gripper" else (
            "#fff1f0" if "broken" in n.states else "#ffffff")
        title, sub = _node_label(n)
        if n.id == "robot_gripper":
            sub = "holds " + (", ".join(held) if held else "nothing")
        parts.append(f'<g class="node" data-id="{esc(n.id)}"><title>{esc(n.id)} '
                     f'({esc(n.cls)}) {esc(", ".join(n.states))}</title>'
                     f'<rect x="{n.x:.0f}" y="{n.y:.0f}" width="{NODE_W}" height="{NODE_H}" '
                     f'rx="6" fill="{fill}" stroke="{stroke}" stroke-width="{sw}"/>'
                     f'<text x="{n.x + 7:.0f}" y="{n.y + 18:.0f}" font-weight="600">'
                     f'{esc(_clip(title, 20))}</text>'
                     f'<text x="{n.x + 7:.0f}" y="{n.y + 35:.0f}" fill="#57606a">'
                     f'{esc(_clip(sub, 22))}</text></g>')
    parts.append("</svg>")
    return "".join(parts)


def _clip(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 1] + "…"


# ------------------------------------------------------------------------------ pages
def _failures_html(failures: Sequence[Mapping[str, Any]]) -> str:
    out = []
    for f in failures:
        cats = "".join(f'<span class="tag cat">{esc(c)}</span>' for c in f.get("categories") or [])
        ev = "".join(f"<li><code>{esc(evidence_text(e))}</code></li>"
                     for e in f.get("evidence") or [])
        out.append(f'<div class="failure"><span class="bad">{esc(f.get("class"))}</span> {cats}'
                   f'<div>{esc(f.get("explanation"))}</div>'
                   + (f"<details><summary>evidence ({len(f.get('evidence') or [])} facts)"
                      f"</summary><ul>{ev}</ul></details>" if ev else "") + "</div>")
    return "".join(out)


def _recovery_html(rec: Mapping[str, Any] | None) -> str:
    if not rec:
        return ""
    llm = rec.get("llm") or {}
    tags = [f'<span class="tag src">{esc(rec.get("source"))}</span>',
            '<span class="tag">validated</span>' if rec.get("validated")
            else '<span class="tag cat">not validated</span>']
    if rec.get("adopted"):
        tags.append('<span class="tag">adopted</span>')
    if llm.get("calls"):
        tags.append(f'<span class="tag">{llm["calls"]} LLM call(s), {llm.get("tokens", 0)} '
                    f'tokens, US$ {float(llm.get("cost_usd", 0.0)):.4f}</span>')
    plan = " → ".join(f"<code>{esc(action_text(a))}</code>" for a in rec.get("plan") or [])
    return (f'<div class="recovery">recovery <strong>{esc(rec.get("strategy") or "—")}</strong> '
            f'{"".join(tags)}<div>{plan or "<span class=muted>no plan</span>"}</div>'
            + (f'<div class="muted">{esc(rec["reason"])}</div>' if rec.get("reason") else "")
            + "</div>")


def session_page(detail: Mapping[str, Any], events: Sequence[Mapping[str, Any]],
                 chosen: int | None, key: str | None) -> str:
    """The body of ``/ui/sessions/{id}`` from the API's session detail and event log."""
    sid = str(detail["id"])
    task = detail.get("task") or {}
    cost = detail.get("cost") or {}
    lat = cost.get("latency") or {}
    failures_total = sum(len(e["verdict"].get("failures") or []) for e in events)
    by_seq = {int(e["seq"]): e for e in events}
    if chosen is None or (chosen not in by_seq and chosen != 0):
        chosen = max(by_seq) if by_seq else 0
    done = detail.get("done")
    pc_failures = (detail.get("plan_check") or {}).get("failures") or []
    predicted = f" (+{len(pc_failures)} predicted by the plan check)" if pc_failures else ""
    body = [
        f'<h1 id="task">{esc(task.get("name"))}</h1>',
        (f'<div class="muted">session <code id="session-id">{esc(sid)}</code> · mode '
         f'{esc(detail.get("mode"))} · created {esc(iso(detail.get("created_at")))}</div>'),
        f'<p>{esc(task.get("goal") or "")}</p>' if task.get("goal") else "",
        '<div class="facts" id="summary">',
        (f'<div>status <strong class="{"ok" if done else "muted"}">'
         f'{"done" if done else "in progress"}</strong></div>'),
        f'<div>steps <strong>{esc(detail.get("steps"))}</strong></div>',
        (f'<div>failures <strong class="{"bad" if failures_total else "ok"}">{failures_total}'
         f"</strong>{predicted}</div>"),
        f'<div>recoveries <strong>{len(detail.get("recoveries") or [])}</strong></div>',
        (f'<div id="cost">cost <strong>{int(cost.get("llm_calls", 0))} LLM calls · '
         f'{int(cost.get("tokens", 0))} tokens · US$ {float(cost.get("cost_usd", 0.0)):.4f}'
         f"</strong></div>"),
        (f'<div>latency mean <strong>{float(lat.get("mean_ms", 0.0)):.1f} ms</strong> · max '
         f'{float(lat.get("max_ms", 0.0)):.1f} ms</div>'),
        "</div>",
    ]
    pc = detail.get("plan_check") or {}
    if pc.get("checked"):
        if pc.get("failures"):
            body.append(f'<h2>Plan check: {len(pc["failures"])} failure(s) predicted'
                        f'{" — repaired plan adopted" if pc.get("adopted") else ""}</h2>'
                        + _failures_html(pc["failures"]) + _recovery_html(pc.get("recovery")))
        else:
            body.append('<h2>Plan check</h2><p class="ok">the plan is sound in the initial '
                        "scene</p>")
    body.append('<h2>Timeline</h2><table id="timeline"><thead><tr><th>#</th><th>step</th>'
                "<th>action</th><th>sound</th><th>verdict</th><th>depth</th><th>scene</th>"
                "</tr></thead><tbody>")
    base = f"/ui/sessions/{sid}"
    initial = {"observation": (detail.get("_initial_observation"))}
    if initial["observation"] is not None:
        cls = ' class="chosen"' if chosen == 0 else ""
        body.append(f'<tr data-seq="0"{cls}><td>0</td><td></td><td class="muted">initial '
                    f'observation</td><td></td><td></td><td></td><td>'
                    f'<a href="{esc(_url(base, key, step=0))}#scene">show</a></td></tr>')
    for e in events:
        v = e["verdict"]
        seq = int(e["seq"])
        ok = v.get("status") == "success"
        depth = int(v.get("recovery_depth") or 0)
        rowcls = ("" if ok else "failure") + (" chosen" if seq == chosen else "")
        executor = "" if e.get("action_success") in (None, True) else \
            ' <span class="tag cat">executor: failed</span>'
        dev = ' <span class="tag">deviation</span>' if v.get("deviated") else ""
        verdict = ('<span class="ok">✓ success</span>' if ok else
                   '<span class="bad">✗ failure</span>')
        body.append(
            f'<tr data-seq="{seq}" class="{rowcls.strip()}"><td>{seq}</td>'
            f'<td>{esc(v.get("step")) if e.get("kind") == "step" else ""}</td>'
            f'<td><code>{esc(action_text(e.get("action")))}</code>{executor}{dev}</td>'
            f'<td>{esc(e.get("sound") or "")}</td><td class="verdict">{verdict}</td>'
            f'<td>{depth if depth else ""}</td>'
            f'<td><a href="{esc(_url(base, key, step=seq))}#scene">show</a></td></tr>')
        if not ok or v.get("recovery"):
            body.append(f'<tr class="{rowcls.strip()}"><td></td><td colspan="6">'
                        f'<div class="detail" style="--depth:{max(0, depth - 1)}">'
                        + _failures_html(v.get("failures") or [])
                        + _recovery_html(v.get("recovery"))
                        + (f'<div class="muted">{esc(v.get("explanation"))}</div>'
                           if v.get("explanation") and not ok else "")
                        + "</div></td></tr>")
    body.append("</tbody></table>")
    focus: set[str]
    if chosen == 0:
        obs, focus, label = initial["observation"], set(), "initial observation"
        alert = evidence_objects(pc_failures)
        for f in pc_failures:  # a predicted failure names the planned step it is about
            for item in f.get("evidence") or []:
                m = re.fullmatch(r"\w+\((.*)\)", str(item.get("action", ""))) \
                    if isinstance(item, Mapping) else None
                if m:
                    focus.update(a.strip() for a in m.group(1).split(","))
    elif chosen in by_seq:
        ev = by_seq[chosen]
        obs = ev.get("observation")
        focus = set((ev.get("action") or {}).get("args") or [])
        alert = evidence_objects(ev["verdict"].get("failures") or [])
        label = f"after #{chosen} {action_text(ev.get('action'))}"
    else:
        obs, focus, alert, label = None, set(), set(), ""
    body.append(f'<h2 id="scene">Scene graph {esc(label)}</h2>')
    if obs is None:
        body.append('<p class="muted">no observation yet</p>')
    else:
        body.append('<p class="muted">Objects hang under what they are <em>inside</em> or '
                    "<em>on_top_of</em>; dashed arrows are the other relations (<em>near</em> "
                    "only for the action's objects). Blue: the action's objects; red: named "
                    "in the failure evidence.</p>")
        body.append(f'<div style="overflow-x:auto;background:#fff;border:1px solid #e1e4e8">'
                    f"{scene_svg(obs, focus=focus, alert=alert)}</div>")
    return "".join(body)


def sessions_page(listing: Mapping[str, Any], key: str | None) -> str:
    """The body of ``/ui/``: the sessions, newest first."""
    rows = []
    for s in listing.get("sessions") or []:
        link = _url(f"/ui/sessions/{s['id']}", key)
        rows.append(
            f'<tr><td><a href="{esc(link)}">{esc(s["id"])}</a></td><td>{esc(s["task"])}</td>'
            f'<td>{esc(s["mode"])}</td><td>{esc(s["steps"])}</td>'
            f'<td class="{"bad" if s["failures"] else "ok"}">{esc(s["failures"])}</td>'
            f'<td>{"✓" if s["done"] else ""}</td><td>{esc(iso(s["updated_at"]))}</td></tr>')
    total = int(listing.get("total") or 0)
    return (f"<h1>Sessions</h1><p class=muted>{total} session(s), newest first"
            + (f", showing {len(rows)}" if total > len(rows) else "") + "</p>"
            '<table id="sessions"><thead><tr><th>session</th><th>task</th><th>mode</th>'
            "<th>steps</th><th>failures</th><th>done</th><th>updated (UTC)</th></tr></thead>"
            f"<tbody>{''.join(rows) or '<tr><td colspan=7 class=muted>no session yet: '}"
            f"{'' if rows else 'run <code>recover run T2 --url …</code></td></tr>'}"
            "</tbody></table>")


def _error_page(exc: RecoverAPIError, key: str | None) -> HTMLResponse:
    resp = _page("RECOVER — error", f'<h1>{esc(exc.status_code)}</h1><p>{esc(exc.message)}</p>',
                 key)
    resp.status_code = exc.status_code
    return resp


@router.get("/", response_class=HTMLResponse, dependencies=[Depends(require_ui_key)])
def ui_sessions(service: ServiceDep,
                limit: Annotated[int, Query(ge=1, le=1000)] = 100,
                key: Annotated[str | None, Query(max_length=500)] = None) -> HTMLResponse:
    """The sessions of this server, newest first, each linking to its timeline."""
    return _page("RECOVER — sessions", sessions_page(service.list(limit=limit, offset=0), key),
                 key)


@router.get("/sessions/{session_id}", response_class=HTMLResponse,
            dependencies=[Depends(require_ui_key)])
def ui_session(session_id: SessionId, service: ServiceDep,
               step: Annotated[int | None, Query(ge=0, le=10**9)] = None,
               key: Annotated[str | None, Query(max_length=500)] = None) -> HTMLResponse:
    """One session's timeline; ``step`` chooses whose scene graph is drawn (0: initial)."""
    try:
        detail = dict(service.get(session_id))
    except RecoverAPIError as exc:
        return _error_page(exc, key)
    events = service.events(session_id)["events"]
    record = service.store.get_session(session_id)
    detail["_initial_observation"] = record.doc.get("observation") if record else None
    title = f"RECOVER — {detail['task']['name']}"
    return _page(title, session_page(detail, events, step, key), key)
