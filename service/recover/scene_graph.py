"""AI2-THOR metadata -> the service's observation (objects with states, and triples).

The paper builds its scene graphs the way REFLECT does: from ground-truth object boxes, labels
and states, a rule-based predicate classifier relates each pair of objects by proximity and
relative position. This module does that for ``{"thor": event.metadata}`` observations, and it
works on real AI2-THOR metadata as well as on the embedded kitchen's (which speaks the same
dialect). Pure Python, no Prolog, no client code.

Objects: every metadata object, its ``objectId`` unchanged as the id (``Mug|+01.20|+00.90|-00.30``
is a fine id), ``objectType`` as the class, and the state words of INTERNALS.md §3 — an
openable object always reports ``open``/``closed``, a toggleable one ``toggled_on``/
``toggled_off``, a dirtyable one ``dirty``/``clean``, a fillable one ``empty`` or
``filled_with_<liquid>``; plus ``broken``, ``sliced``, ``cooked``, ``hot``, ``cold`` when they hold.
A stove burner that AI2-THOR switches through a knob (``StoveKnob.controlledObjects``) reports
the knob's state.

Triples:

* ``inside`` / ``on_top_of`` from ``parentReceptacles``, for the innermost receptacle only
  (AI2-THOR lists every receptacle an object rests in: the bowl *and* the counter under it; a
  ``Sink`` *and* its ``SinkBasin``), whatever the list's order. An object touching two
  unrelated receptacles (a pot on a burner, its handle over the counter) rests on the one whose
  centre is horizontally nearest its own. The relation is the metadata's ``receptacleRelation`` when
  present (the embedded kitchen says whether the robot put the object in or on), otherwise the
  receptacle's kind: containers (fridge, microwave, sink basin, cabinet, drawer, pot, bowl,
  mug, cup, coffee machine, toaster, garbage can, ...) hold things ``inside``; surfaces
  (counter top, table, stove burner, plate, pan, floor, shelf, ...) carry them ``on_top_of``.
* the gripper: ``[held, inside, robot_gripper]`` from ``inventoryObjects``/``isPickedUp``, or
  ``[nothing, inside, robot_gripper]``.
* ``near``: centres within 0.5 m horizontally (INTERNALS.md §3), one triple per pair (ids in
  sorted order; the relation is symmetric), floors left out; a switch and what it switches
  (a ``StoveKnob`` and the burner its ``controlledObjects`` name) are always near. A held object counts where the
  gripper holds it, in front of the robot, so after picking X up the robot still reaches what
  lay next to X.
* ``above``/``under`` and ``left_of``/``right_of`` (REFLECT's thresholds): centres within
  0.4 m, the direction more than 0.9 vertical, or more than 0.8 along the camera's sideways
  axis; both directions are emitted. Bulky objects (furniture, sinks, fridge, stove burners,
  coffee machine, microwave, ...) take no such edges, and neither do hidden objects, what the
  robot carries (it moves with the gripper, its position says nothing about the kitchen), or
  an object and its own receptacle.
* ``blocking``: a visible object nearer the camera (by 0.1 m) that covers more than half of the
  image box of a visible, pick-up-able object at the same station.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from recover.vocabulary import GRIPPER, NOTHING

__all__ = [
    "BULKY_TYPES",
    "CONTAINER_TYPES",
    "GRIPPER",
    "NOTHING",
    "SURFACE_TYPES",
    "TooManyTriples",
    "observation_from_thor",
    "object_states",
]

#: Receptacles whose contents are ``inside`` them.
CONTAINER_TYPES = frozenset({
    "Fridge", "Microwave", "SinkBasin", "Sink", "BathtubBasin", "Bathtub", "Cabinet", "Drawer",
    "Pot", "Bowl", "Mug", "Cup", "CoffeeMachine", "Toaster", "GarbageCan", "Box", "Safe",
    "Kettle", "Dresser", "LaundryHamper", "ShelvingUnit", "TowelHolder", "Vase",
})
#: Receptacles whose contents are ``on_top_of`` them.
SURFACE_TYPES = frozenset({
    "CounterTop", "DiningTable", "SideTable", "CoffeeTable", "Desk", "StoveBurner", "Plate",
    "Pan", "Floor", "Shelf", "Chair", "Stool", "Bed", "Sofa", "ArmChair", "Ottoman", "Tray",
    "CuttingBoard", "TVStand",
})
#: Furniture-sized objects that take no above/under/left/right/blocking edges (REFLECT).
BULKY_TYPES = frozenset({
    "CounterTop", "StoveBurner", "StoveKnob", "Sink", "SinkBasin", "Faucet", "Fridge", "Cabinet",
    "CoffeeMachine", "Microwave", "DiningTable", "SideTable", "CoffeeTable", "Drawer", "Shelf",
    "ShelvingUnit", "Floor", "GarbageCan", "Window", "Wall", "Door", "Bed", "Sofa", "Dresser",
    "Desk", "Chair", "Stool", "ArmChair", "LightSwitch", "Blinds", "Curtains", "Painting",
    "Mirror", "Television", "Toilet", "Bathtub", "BathtubBasin",
})
_NO_NEAR = frozenset({"Floor", "Wall", "Ceiling", "Room"})

NEAR_DISTANCE = 0.5
SPATIAL_DISTANCE = 0.4
VERTICAL_COS = 0.9
SIDEWAYS_COS = 0.8
BLOCKING_OVERLAP = 0.5
BLOCKING_DEPTH_MARGIN = 0.1
CAMERA_ABOVE_AGENT = 0.675  # iTHOR: agent centre y 0.9, camera 1.575

class TooManyTriples(ValueError):
    """The scene graph would exceed ``max_triples``: conversion stopped there (a scene of
    thousands of objects piled together has up to n² ``near`` pairs)."""


def object_states(obj: Mapping[str, Any], *, toggled: bool | None = None) -> list[str]:
    """The state words of one metadata object, in a fixed order (openness, toggle,
    cleanliness, fill, then broken, sliced, cooked, temperature: the order they are read).

    ``toggled`` overrides the toggled state of an object that is not toggleable itself but
    is switched by another (a stove burner and its knob).
    """
    s: list[str] = []
    if obj.get("openable"):
        s.append("open" if obj.get("isOpen") else "closed")
    if obj.get("toggleable"):
        s.append("toggled_on" if obj.get("isToggled") else "toggled_off")
    elif toggled is not None:
        s.append("toggled_on" if toggled else "toggled_off")
    if obj.get("dirtyable"):
        s.append("dirty" if obj.get("isDirty") else "clean")
    if obj.get("canFillWithLiquid"):
        liquid = obj.get("fillLiquid")
        if obj.get("isFilledWithLiquid"):
            s.append(f"filled_with_{str(liquid).lower()}" if liquid else "filled_with_water")
        else:
            s.append("empty")
    if obj.get("isBroken"):
        s.append("broken")
    if obj.get("isSliced"):
        s.append("sliced")
    if obj.get("isCooked"):
        s.append("cooked")
    temp = obj.get("ObjectTemperature")
    if temp == "Hot":
        s.append("hot")
    elif temp == "Cold":
        s.append("cold")
    return s


def _vec(d: Any) -> tuple[float, float, float] | None:
    if not isinstance(d, Mapping):
        return None
    try:
        v = (float(d.get("x", 0.0)), float(d.get("y", 0.0)), float(d.get("z", 0.0)))
    except (TypeError, ValueError, OverflowError):
        return None
    return v if all(math.isfinite(c) and abs(c) < 1e9 for c in v) else None


def _centre(obj: Mapping[str, Any]) -> tuple[float, float, float] | None:
    box = obj.get("axisAlignedBoundingBox")
    if isinstance(box, Mapping):
        c = _vec(box.get("center"))
        if c is not None:
            return c
    return _vec(obj.get("position"))


def _size(obj: Mapping[str, Any]) -> tuple[float, float, float]:
    box = obj.get("axisAlignedBoundingBox")
    if isinstance(box, Mapping):
        s = _vec(box.get("size"))
        if s is not None:
            return s
    return (0.1, 0.1, 0.1)


def _kind(obj: Mapping[str, Any]) -> str:
    t = str(obj.get("objectType", ""))
    if t in CONTAINER_TYPES:
        return "inside"
    if t in SURFACE_TYPES:
        return "on_top_of"
    return "inside" if obj.get("openable") or obj.get("canFillWithLiquid") else "on_top_of"


def _parents(obj: Mapping[str, Any]) -> list[str]:
    raw = obj.get("parentReceptacles") or []
    return [str(p) for p in raw if p is not None] if isinstance(raw, Iterable) else []


def _innermost(oid: str, parents: list[str], by_id: Mapping[str, Mapping[str, Any]]) -> str | None:
    """The receptacle ``oid`` rests in directly, among all those AI2-THOR lists."""
    cands = [p for p in parents if p in by_id and p != oid]
    if not cands:
        return None

    def outer(p: str) -> bool:
        for q in cands:
            if q == p:
                continue
            if p in _parents(by_id[q]):  # q rests in p: p is further out
                return True
            if q.startswith(p + "|"):  # Sink|...|SinkBasin is the inner part of Sink|...
                return True
        return False

    inner = [p for p in cands if not outer(p)] or cands
    if len(inner) > 1:
        # Unrelated receptacles (a pot touching both its burner and the counter beside it,
        # listed in no fixed order): it rests in or on the one it stands over, the receptacle
        # whose centre is horizontally nearest its own; list order breaks ties.
        c = _centre(by_id[oid]) if oid in by_id else None
        if c is not None:
            def gap(p: str) -> float:
                q = _centre(by_id[p])
                return math.inf if q is None else math.hypot(q[0] - c[0], q[2] - c[2])
            return min(inner, key=gap)
    return inner[0]


class _View:
    """The camera of the metadata's agent (None when the metadata has no agent pose)."""

    def __init__(self, metadata: Mapping[str, Any]) -> None:
        agent = metadata.get("agent")
        self.ok = False
        if isinstance(agent, Mapping):
            pos = _vec(agent.get("position"))
            rot = agent.get("rotation")
            yaw = rot.get("y") if isinstance(rot, Mapping) else rot
            if pos is not None and isinstance(yaw, int | float):
                self.ok = True
                self.cx, self.cy, self.cz = pos[0], pos[1] + CAMERA_ABOVE_AGENT, pos[2]
                r = math.radians(float(yaw))
                self.fx, self.fz = math.sin(r), math.cos(r)
                self.rx, self.rz = self.fz, -self.fx

    def box(self, c: tuple[float, float, float], s: tuple[float, float, float]) -> tuple[float, ...]:
        dx, dz = c[0] - self.cx, c[2] - self.cz
        depth = dx * self.fx + dz * self.fz
        lateral = dx * self.rx + dz * self.rz
        d = max(depth, 1e-3)
        az, w = math.atan2(lateral, d), math.atan2(max(s[0], s[2]) / 2, d)
        lo, hi = c[1] - s[1] / 2 - self.cy, c[1] + s[1] / 2 - self.cy
        return az - w, az + w, math.atan2(lo, d), math.atan2(hi, d), depth


def observation_from_thor(metadata: Mapping[str, Any], *,
                          max_triples: int | None = None) -> dict[str, Any]:
    """Build ``{"objects": [{"id", "class", "states"}], "triples": [[s, p, o], ...]}``.

    Raises ``ValueError`` when ``metadata`` has no ``objects`` list (it is not AI2-THOR metadata),
    and :class:`TooManyTriples` as soon as more than ``max_triples`` triples are produced
    (the work and memory of one conversion stay bounded by the cap, not by n²).
    """
    cap = max_triples if max_triples is not None else -1

    def full() -> None:
        if cap >= 0 and len(triples) > cap:
            raise TooManyTriples(f"more than {cap} triples")

    raw = metadata.get("objects") if isinstance(metadata, Mapping) else None
    if not isinstance(raw, list):
        raise ValueError("AI2-THOR metadata must have an 'objects' list")
    objs = [o for o in raw if isinstance(o, Mapping) and o.get("objectId") is not None]
    by_id: dict[str, Mapping[str, Any]] = {str(o["objectId"]): o for o in objs}

    held: list[str] = []
    for inv in metadata.get("inventoryObjects") or []:
        if isinstance(inv, Mapping) and inv.get("objectId") is not None:
            held.append(str(inv["objectId"]))
    held += [oid for oid, o in by_id.items() if o.get("isPickedUp") and oid not in held]
    held_set = set(held)

    # AI2-THOR switches a stove burner through its knob: the burner reports the knob's state.
    switched: dict[str, bool] = {}
    controls: set[tuple[str, str]] = set()   # (switch, what it switches), both in the scene
    for o in objs:
        for c in o.get("controlledObjects") or []:
            if o.get("toggleable"):
                switched[str(c)] = switched.get(str(c), False) or bool(o.get("isToggled"))
                if str(c) in by_id and str(c) != str(o["objectId"]):
                    controls.add(tuple(sorted((str(o["objectId"]), str(c)))))  # type: ignore[arg-type]

    objects = [{"id": oid, "class": str(o.get("objectType", "Object")),
                "states": object_states(o, toggled=switched.get(oid))} for oid, o in by_id.items()]

    triples: list[list[str]] = []
    parent_of: dict[str, str] = {}
    for oid, o in by_id.items():
        if oid in held_set:
            continue
        p = _innermost(oid, _parents(o), by_id)
        if p is None:
            continue
        hint = o.get("receptacleRelation")
        rel = hint if hint in ("inside", "on_top_of") else _kind(by_id[p])
        parent_of[oid] = p
        triples.append([oid, str(rel), p])

    full()
    if held:
        triples.extend([h, "inside", GRIPPER] for h in held)
    else:
        triples.append([NOTHING, "inside", GRIPPER])

    # what the held object carries travels with the gripper too
    carried = set(held_set)
    for oid in by_id:
        cur, seen = oid, set()
        while cur in parent_of and cur not in seen:
            seen.add(cur)
            cur = parent_of[cur]
            if cur in held_set:
                carried.add(oid)
                break

    centres = {oid: _centre(o) for oid, o in by_id.items()}
    located = sorted(oid for oid in by_id if centres[oid] is not None
                     and str(by_id[oid].get("objectType")) not in _NO_NEAR)
    for i, a in enumerate(located):
        ca = centres[a]
        for b in located[i + 1:]:
            cb = centres[b]
            if math.hypot(ca[0] - cb[0], ca[2] - cb[2]) <= NEAR_DISTANCE:  # type: ignore[index]
                triples.append([a, "near", b])
                controls.discard((a, b))
                full()
    # a knob and the burner it switches are near whatever their distance: the robot at a rear
    # burner reaches the knob at the front of the stove that works it
    for a, b in sorted(controls):
        triples.append([a, "near", b])
        full()

    def chain(oid: str) -> set[str]:
        out, cur = set(), oid
        while cur in parent_of and cur not in out:
            cur = parent_of[cur]
            out.add(cur)
        return out

    ancestors = {oid: chain(oid) for oid in by_id}
    view = _View(metadata)
    placed = [oid for oid in located if oid not in carried]
    small = [oid for oid in placed
             if str(by_id[oid].get("objectType")) not in BULKY_TYPES and by_id[oid].get("visible", True)]
    for i, a in enumerate(small):
        ca = centres[a]
        for b in small[i + 1:]:
            if a in ancestors[b] or b in ancestors[a]:
                continue
            cb = centres[b]
            d = (ca[0] - cb[0], ca[1] - cb[1], ca[2] - cb[2])  # type: ignore[index]
            n = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
            if n > SPATIAL_DISTANCE or n < 1e-6:
                continue
            u = (d[0] / n, d[1] / n, d[2] / n)
            if u[1] > VERTICAL_COS:
                triples += [[a, "above", b], [b, "under", a]]
            elif u[1] < -VERTICAL_COS:
                triples += [[b, "above", a], [a, "under", b]]
            elif view.ok:
                side = u[0] * view.rx + u[2] * view.rz
                if side > SIDEWAYS_COS:
                    triples += [[a, "right_of", b], [b, "left_of", a]]
                elif side < -SIDEWAYS_COS:
                    triples += [[b, "right_of", a], [a, "left_of", b]]
            full()

    if view.ok:
        boxes = {oid: view.box(centres[oid], _size(by_id[oid])) for oid in small}  # type: ignore[arg-type]
        for a in small:
            a0, a1, ae0, ae1, ad = boxes[a]
            if ad <= 0:
                continue
            for b in small:
                if a == b or not by_id[b].get("pickupable") or a in ancestors[b] or b in ancestors[a]:
                    continue
                ca, cb = centres[a], centres[b]
                if math.hypot(ca[0] - cb[0], ca[2] - cb[2]) > NEAR_DISTANCE:  # type: ignore[index]
                    continue
                b0, b1, be0, be1, bd = boxes[b]
                if ad > bd - BLOCKING_DEPTH_MARGIN:
                    continue
                h = max(0.0, min(a1, b1) - max(a0, b0)) / max(b1 - b0, 1e-6)
                v = max(0.0, min(ae1, be1) - max(ae0, be0)) / max(be1 - be0, 1e-6)
                if h * v > BLOCKING_OVERLAP:
                    triples.append([a, "blocking", b])
                    full()

    return {"objects": objects, "triples": triples}
