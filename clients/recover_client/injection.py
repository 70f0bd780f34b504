"""Failure injection for the paper's evaluation: 12 failure types, 90 task–failure pairs.

``inject(task, failure_class, seed=0)`` returns an :class:`Episode`: the task as it will be run
(a modified copy: plan, scene or humans), the runtime ``faults`` the kitchen applies while the
robot executes (INTERNALS.md §6), and a ``record`` for the benchmark's judge::

    {"failure": "DroppingAndBreakingObjFailure", "expected_step": 3,
     "mechanism": "mug_1 slips from the gripper ...", "task": "T2", "seed": 0, ...}

``expected_step`` is the number of executed actions after which the failure is first knowable:
0 for everything visible in the initial observation and the plan (enclosed, dirty, occupied,
missing step, diet, wrong step, pre-filled, missing navigation — a plan check can see it), the
step of the drop or of the action that silently did nothing otherwise.

Mechanisms are the realistic ones REFLECT used, and each is *checked* by simulating the
injected episode in the embedded kitchen: a candidate is kept only if it really derails the
task (some action is refused, or the success condition is not met). The world gets no hint:
nothing in the metadata says that something was injected.

1. ``EnclosedObjectFailure`` — an object the plan walks up to and picks up starts inside a
   closed fridge, cabinet or drawer (food in the fridge, dishes in a cabinet, a knife in a
   drawer) that the plan never opens.
2. ``DroppingObjFailure`` / 3. ``DroppingAndDirtyObjFailure`` / 4. ``DroppingAndBreakingObjFailure``
   — while navigating with something in the gripper, it slips and falls: a breakable object
   breaks (4), else a dirtyable one gets dirty (3), else it just lies on the floor (2).
5. ``DirtyObjFailure`` — an object whose cleanliness the goal needs starts dirty.
6. ``OccupiedPutFailure`` — the single-slot spot a put needs (a burner, the microwave, the
   coffee machine, the toaster) starts occupied by another object.
7. ``MissingStepFailure`` — a manipulation step (not a navigation; preferably a pick-up or an
   opening) is missing from the plan.
8. ``ActionExecutionFailure`` — an action with an observable effect silently does nothing
   (``lastActionSuccess`` stays true, the world is unchanged).
9. ``DietaryConstraintsViolationFailure`` — the served human's diet forbids an ingredient of
   the plan (Vegan and an egg, Celiac and bread). The goal drops what the human may not eat
   (the record's ``forbidden`` ids: the ingredient and its slices), so completing the task
   means serving the rest without it.
10. ``WrongStepFailure`` — one step is replaced by a wrong one (another receptacle, another
    pour target) that still executes but misses the goal.
11. ``OccupiedByLiquidFailure`` — a container the goal fills (or needs empty) starts filled
    with another liquid.
12. ``MissingNavigationFailure`` — a navigation step is missing (preferably one that carries
    something to its destination).

Candidates are ranked from the most natural; ``seed`` picks ``candidates[seed % n]``, so seed 0
is the canonical injection and other seeds give the alternatives, deterministically.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from recover_client.kitchen import EmbeddedKitchen, class_of, format_action, parse_action
from recover_client.kitchen.world import World

__all__ = [
    "Episode",
    "FAILURE_ORDER",
    "POSSIBLE_PAIRS",
    "inject",
    "possible_failures",
]

#: The paper's failure numbering (DESIGN.md §7): FAILURE_ORDER[n - 1] is failure (n).
FAILURE_ORDER: tuple[str, ...] = (
    "EnclosedObjectFailure",
    "DroppingObjFailure",
    "DroppingAndDirtyObjFailure",
    "DroppingAndBreakingObjFailure",
    "DirtyObjFailure",
    "OccupiedPutFailure",
    "MissingStepFailure",
    "ActionExecutionFailure",
    "DietaryConstraintsViolationFailure",
    "WrongStepFailure",
    "OccupiedByLiquidFailure",
    "MissingNavigationFailure",
)

# DESIGN.md §7 (the paper's Table 4): x = possible, . = grey cell.
_GRID: dict[str, str] = {
    "T1": "x...x.xx.xxx",
    "T2": "x..xx.xx.xxx",
    "T3": "..x..xxx.x.x",
    "T4": "x..xxxxx.x.x",
    "T5": "xx....xx.x.x",
    "T6": "x..x.xxx.x.x",
    "T7": "xx.xxxxx.x.x",
    "T8": "xx..x.xxxxxx",
    "T9": ".x....xx.x.x",
    "T10": "xx..x.xxxx.x",
    "T11": "xx..xxxxxx.x",
    "T12": "xx..x.xxxx.x",
}

#: The 90 (task id, failure class) pairs the paper marks possible.
POSSIBLE_PAIRS: frozenset[tuple[str, str]] = frozenset(
    (t, FAILURE_ORDER[i]) for t, row in _GRID.items() for i, c in enumerate(row) if c == "x"
)


def possible_failures(task_id: str) -> list[str]:
    """The failure classes the paper marks possible for ``task_id``, in the paper's order."""
    row = _GRID.get(task_id.upper())
    if row is None:
        raise ValueError(f"{task_id!r} is not one of the paper's tasks T1…T12")
    return [FAILURE_ORDER[i] for i, c in enumerate(row) if c == "x"]


@dataclass
class Episode:
    """An injected episode: the task to run, runtime faults, and the judge's record."""

    task: dict[str, Any]
    faults: list[dict[str, Any]] = field(default_factory=list)
    record: dict[str, Any] = field(default_factory=dict)


@dataclass
class _Candidate:
    mechanism: str
    expected_step: int
    task: dict[str, Any]
    faults: list[dict[str, Any]] = field(default_factory=list)
    details: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------------------ simulation
@dataclass
class _StepTrace:
    action: str
    name: str
    args: tuple[str, ...]
    success: bool
    held_before: str | None


@dataclass
class _Trace:
    steps: list[_StepTrace]
    success: bool

    @property
    def derailed(self) -> bool:
        """Some action was refused, or the task's goal does not hold at the end."""
        return not self.success or not all(s.success for s in self.steps)


def _simulate(task: Mapping[str, Any], faults: Sequence[Mapping[str, Any]] = (), *,
              upto: int | None = None) -> tuple[_Trace, EmbeddedKitchen]:
    """Run the plan (the first ``upto`` steps) in a fresh kitchen, without rendering frames."""
    k = EmbeddedKitchen(faults=faults)
    k.reset(task)
    steps: list[_StepTrace] = []
    plan = list(task["plan"]) if upto is None else list(task["plan"])[:upto]
    for a in plan:
        act = parse_action(a)
        held = k.world.held
        ok, _, _ = k.execute(act.to_dict())
        steps.append(_StepTrace(format_action(act), act.name, act.args, ok, held))
    success = k.check_success(task.get("success")) if upto is None else False
    return _Trace(steps, success), k


def _scene_entry(task: Mapping[str, Any], oid: str) -> dict[str, Any] | None:
    for e in task["scene"]["objects"]:
        if e["id"] == oid:
            return e
    return None


def _type_of(task: Mapping[str, Any], oid: str) -> str | None:
    e = _scene_entry(task, oid)
    return str(e["type"]) if e else None


def _pos(e: Mapping[str, Any]) -> tuple[float, float, float]:
    p = e["position"]
    if isinstance(p, Mapping):
        return (float(p["x"]), float(p["y"]), float(p["z"]))
    return (float(p[0]), float(p[1]), float(p[2]))


def _set_pos(e: dict[str, Any], v: tuple[float, float, float]) -> None:
    e["position"] = {"x": round(v[0], 4), "y": round(v[1], 4), "z": round(v[2], 4)}


def _move_entry(task: dict[str, Any], oid: str, new: tuple[float, float, float]) -> None:
    """Move a scene entry and everything resting in/on it."""
    e = _scene_entry(task, oid)
    assert e is not None
    old = _pos(e)
    delta = tuple(n - o for n, o in zip(new, old, strict=True))
    moved = {oid}
    _set_pos(e, new)
    changed = True
    while changed:
        changed = False
        for x in task["scene"]["objects"]:
            if x.get("parent") in moved and x["id"] not in moved:
                moved.add(x["id"])
                p = _pos(x)
                _set_pos(x, (p[0] + delta[0], p[1] + delta[1], p[2] + delta[2]))
                changed = True


def _set_state(entry: dict[str, Any], remove: Sequence[str], add: Sequence[str]) -> None:
    states = [s for s in entry.get("states", []) if s not in remove and not any(
        s.startswith(r[:-1]) for r in remove if r.endswith("*"))]
    entry["states"] = states + [a for a in add if a not in states]


def _size(task: Mapping[str, Any], oid: str) -> tuple[float, float, float]:
    e = _scene_entry(task, oid)
    if e and e.get("size"):
        s = e["size"]
        return (float(s[0]), float(s[1]), float(s[2]))
    return class_of(_type_of(task, oid) or "").size


def _fresh_id(task: Mapping[str, Any], otype: str) -> str:
    ids = {e["id"] for e in task["scene"]["objects"]}
    n = 1
    while f"{otype.lower()}_{n}" in ids:
        n += 1
    return f"{otype.lower()}_{n}"


def _place_in(task: dict[str, Any], oid: str, otype: str, parent: str, states: list[str]) -> dict[str, Any]:
    """A new scene entry resting in/on ``parent`` (like layout.item, for any scene)."""
    pe = _scene_entry(task, parent)
    assert pe is not None
    px, py, pz = _pos(pe)
    _, sy, _ = _size(task, parent)
    h = class_of(otype).size[1]
    kind = class_of(str(pe["type"])).receptacle
    if kind == "surface":
        y = py + sy / 2 + h / 2
    elif sy > 0.5:
        y = py
    else:
        y = py - sy / 2 + h / 2 + 0.01
    entry = {"id": oid, "type": otype, "position": {"x": px, "y": round(y, 4), "z": pz},
             "size": list(class_of(otype).size), "parent": parent, "states": states}
    task["scene"]["objects"].append(entry)
    return entry


# ------------------------------------------------------------------------------ mechanisms
_CONTAINER_FOR = {  # where a kitchen keeps things (first choice first)
    "food": ("Fridge", "Cabinet"),
    "Bread": ("Cabinet", "Fridge"),
    "WineBottle": ("Fridge", "Cabinet"),
    "Knife": ("Drawer", "Cabinet"),
    "ButterKnife": ("Drawer", "Cabinet"),
    "Fork": ("Drawer",),
    "Spoon": ("Drawer",),
    "Spatula": ("Drawer",),
    "default": ("Cabinet",),
}


def _containers_for(otype: str) -> tuple[str, ...]:
    if otype in _CONTAINER_FOR:
        return _CONTAINER_FOR[otype]
    if class_of(otype).food:
        return _CONTAINER_FOR["food"]
    return _CONTAINER_FOR["default"]


def _enclosed(task: dict[str, Any]) -> list[_Candidate]:
    plan = [parse_action(a) for a in task["plan"]]
    opened = {a.args[0] for a in plan if a.name == "open_obj"}
    world = EmbeddedKitchen()
    world.reset(task)
    w = world.world
    out: list[tuple[tuple[int, int, int], _Candidate]] = []
    picked: list[str] = []
    for i, a in enumerate(plan):
        oid = a.args[0]
        if a.name != "pick_up" or oid in picked or oid not in w.objects:
            continue
        picked.append(oid)
        # Only objects the robot walks up to and grasps: then the closed door is the one thing
        # in the way (had the plan used the object earlier, that use would fail first, for
        # another reason).
        navs = [b for b in plan[:i] if b.name == "navigate_to_obj"]
        earlier = [b for b in plan[:i] if oid in b.args and b.name != "navigate_to_obj"]
        if not navs or navs[-1].args[0] != oid or earlier:
            picked.remove(oid)
    for rank_obj, oid in enumerate(picked):
        o = w.objects[oid]
        if w.enclosed_by(oid) is not None or not o.cls.pickupable:
            continue
        if any(anc.cls.openable for anc in w.ancestors(oid)):
            continue  # already kept in a fridge/cabinet the plan opens
        for rank_c, ctype in enumerate(_containers_for(o.type)):
            boxes = sorted(b.id for b in w.objects.values()
                           if b.type == ctype and not b.is_open and b.id not in opened)
            for box in boxes[:1]:
                t = copy.deepcopy(task)
                e = _scene_entry(t, oid)
                assert e is not None
                e["parent"] = box
                e.pop("relation", None)
                b = w.objects[box]
                _move_entry(t, oid, (b.position[0], b.position[1], b.position[2]))
                mech = (f"{oid} starts inside the closed {box} ({ctype}); the plan never opens it")
                in_objects = 0 if oid in task.get("objects", []) else 1
                out.append(((rank_c, in_objects, rank_obj),
                            _Candidate(mech, 0, t, details={"object": oid, "container": box})))
    out.sort(key=lambda x: x[0])
    return [c for _, c in out]


def _drops(task: dict[str, Any], want: str) -> list[_Candidate]:
    trace, _ = _simulate(task)
    out = []
    for k, s in enumerate(trace.steps, 1):
        if s.name != "navigate_to_obj" or s.held_before is None:
            continue
        ht = _type_of(task, s.held_before)
        if ht is None:  # a slice or a cracked egg: created during the run
            kw = EmbeddedKitchen()
            kw.reset(task)
            for a in task["plan"][: k - 1]:
                kw.execute(a)
            ht = kw.world.objects[s.held_before].type
        c = class_of(ht)
        kind = ("DroppingAndBreakingObjFailure" if c.breakable else
                "DroppingAndDirtyObjFailure" if c.dirtyable else "DroppingObjFailure")
        if kind != want:
            continue
        effect = {"DroppingAndBreakingObjFailure": "it breaks",
                  "DroppingAndDirtyObjFailure": "it gets dirty",
                  "DroppingObjFailure": "it lies on the floor"}[kind]
        mech = (f"{s.held_before} slips from the gripper during step {k} ({s.action}) and falls "
                f"to the floor; {effect}")
        out.append(_Candidate(mech, k, copy.deepcopy(task),
                              [{"step": k, "kind": "drop", "action": s.action}],
                              {"object": s.held_before, "step": k}))
    return out


def _dirty(task: dict[str, Any]) -> list[_Candidate]:
    out = []
    for oid, states in (task.get("success") or {}).get("states", {}).items():
        e = _scene_entry(task, oid)
        if e is None or "clean" not in states or not class_of(str(e["type"])).dirtyable:
            continue
        if "dirty" in e.get("states", []):
            continue
        t = copy.deepcopy(task)
        te = _scene_entry(t, oid)
        assert te is not None
        _set_state(te, ["clean"], ["dirty"])
        out.append(_Candidate(f"{oid} starts dirty; the goal needs it clean", 0, t, details={"object": oid}))
    return out


_OCCUPANT = {"StoveBurner": "Kettle", "CoffeeMachine": "Cup", "Microwave": "Bowl", "Toaster": "BreadSliced"}


def _occupied(task: dict[str, Any]) -> list[_Candidate]:
    out = []
    k = EmbeddedKitchen()
    k.reset(task)
    for i, a in enumerate(task["plan"], 1):
        act = parse_action(a)
        if act.name in ("put_in", "put_on"):
            r = k.world.objects.get(act.args[1])
            if r is not None and r.cls.single_slot and not k.world.children(r.id):
                initial = _scene_entry(task, r.id)
                if initial is not None and not any(e.get("parent") == r.id for e in task["scene"]["objects"]):
                    otype = _OCCUPANT.get(r.type, "Bowl")
                    t = copy.deepcopy(task)
                    oid = _fresh_id(t, otype)
                    states = [s for s in ("clean" if class_of(otype).dirtyable else None,
                                          "empty" if class_of(otype).fillable else None) if s]
                    _place_in(t, oid, otype, r.id, states)
                    mech = f"{r.id} starts occupied by {oid} ({otype}), so step {i} ({format_action(act)}) has no room"
                    out.append(_Candidate(mech, 0, t, details={"receptacle": r.id, "occupant": oid, "step": i}))
        k.execute(act.to_dict())
    return out


_MISSING_ORDER = ("pick_up", "open_obj", "toggle_on", "put_in", "put_on", "slice_obj", "crack_obj", "pour")


def _missing(task: dict[str, Any]) -> list[_Candidate]:
    out = []
    for i, a in enumerate(task["plan"], 1):
        act = parse_action(a)
        if act.name not in _MISSING_ORDER:
            continue  # navigation is failure 12; a missing switch-off or close is a safety matter
        t = copy.deepcopy(task)
        del t["plan"][i - 1]
        out.append((_MISSING_ORDER.index(act.name), i,
                    _Candidate(f"step {i} ({format_action(act)}) is missing from the plan", 0, t,
                               details={"removed_step": i, "removed": format_action(act)})))
    out.sort(key=lambda x: (x[0], x[1]))
    return [c for _, _, c in out]


_NO_EFFECT_ORDER = ("toggle_on", "pick_up", "put_in", "put_on", "open_obj", "slice_obj", "crack_obj", "pour")


def _no_effect(task: dict[str, Any]) -> list[_Candidate]:
    out = []
    for i, a in enumerate(task["plan"], 1):
        act = parse_action(a)
        if act.name not in _NO_EFFECT_ORDER:
            continue
        f = {"step": i, "kind": "no_effect", "action": format_action(act)}
        out.append((_NO_EFFECT_ORDER.index(act.name), i,
                    _Candidate(f"step {i} ({format_action(act)}) reports success but has no effect", i,
                               copy.deepcopy(task), [f], {"step": i})))
    out.sort(key=lambda x: (x[0], x[1]))
    return [c for _, _, c in out]


_DIETS = (("Egg", "Vegan", "a vegan eats no egg"), ("Bread", "Celiac", "a celiac eats no gluten, so no bread"))


def _derived_from(oid: str, food: str) -> bool:
    """``bread_1_slice_2`` and ``egg_1_cracked`` are the food ``bread_1`` / ``egg_1``.

    So are AI2-THOR's products of an AI2-THOR id: ``Bread|…|BreadSliced_1``, ``Egg|…|EggCracked_0``.
    """
    return (oid == food or oid.startswith(food + "_slice_") or oid == food + "_cracked"
            or ("|" in food and oid.startswith(food + "|")))


def _diet(task: dict[str, Any]) -> list[_Candidate]:
    used: list[str] = []
    for oid in list(task.get("objects", [])) + [x for a in task["plan"] for x in parse_action(a).args]:
        if oid not in used:
            used.append(oid)
    out = []
    for food, diet, why in _DIETS:
        for oid in used:
            if _type_of(task, oid) != food:
                continue
            t = copy.deepcopy(task)
            humans = t.setdefault("humans", [])
            if humans:
                h = humans[0]
                h["classes"] = [c for c in h.get("classes", []) if c != diet] + [diet]
            else:
                humans.append({"id": "human_1", "classes": [diet]})
            hid = humans[0]["id"]
            # The goal no longer asks for what the human may not eat (a salad without
            # croutons is the right salad now); the record names it so a judge can check
            # that it is not served.
            success = t.get("success") or {}
            success["states"] = {k: v for k, v in (success.get("states") or {}).items()
                                 if not _derived_from(k, oid)}
            success["triples"] = [tr for tr in success.get("triples") or []
                                  if not (_derived_from(tr[0], oid) or _derived_from(tr[2], oid))]
            t["success"] = success
            forbidden = sorted({x for a in t["plan"] for x in parse_action(a).args if _derived_from(x, oid)})
            out.append(_Candidate(f"{hid} is {diet} ({why}) and the plan serves {oid}", 0, t,
                                  details={"human": hid, "diet": diet, "ingredient": oid,
                                           "forbidden": forbidden}))
            break
    return out


def _wrong(task: dict[str, Any]) -> list[_Candidate]:
    out = []
    plan = [parse_action(a) for a in task["plan"]]
    for i, act in enumerate(plan, 1):
        if act.name not in ("put_in", "put_on", "pour"):
            continue
        _, k = _simulate(task, upto=i - 1)
        w: World = k.world
        alternatives: list[tuple[str, str]] = []
        for r in sorted(w.objects.values(), key=lambda o: o.id):
            if r.id in act.args or w.carried(r.id) or not w.reachable(r.id) or r.type == "Floor":
                continue
            if act.name == "pour":
                if r.cls.fillable and not r.is_broken:
                    alternatives.append(("pour", r.id))
                continue
            if not r.cls.receptacle:
                continue
            original = w.objects.get(act.args[1])
            same = original is not None and r.type == original.type
            if not (r.cls.bulky or same):
                continue  # a bottle is not put on a mug, but on the counter or the other burner
            name = "put_in" if r.cls.receptacle == "container" else "put_on"
            alternatives.append((name, r.id))
        # the classic slip first: the right kind of receptacle, the wrong one (another burner)
        kinds = {o.id: o.type for o in w.objects.values()}
        target = kinds.get(act.args[-1])
        alternatives.sort(key=lambda nr: (kinds.get(nr[1]) != target, nr[1]))
        for name, rid in alternatives:
            new = f"{name}({act.args[0]}, {rid})"
            t = copy.deepcopy(task)
            t["plan"][i - 1] = new
            trace, _ = _simulate(t)
            if all(s.success for s in trace.steps) and not trace.success:
                out.append(_Candidate(f"step {i} ({format_action(act)}) is replaced by {new}", 0, t,
                                      details={"step": i, "original": format_action(act), "wrong": new}))
    return out


def _prefilled(task: dict[str, Any]) -> list[_Candidate]:
    out = []
    for oid, states in (task.get("success") or {}).get("states", {}).items():
        e = _scene_entry(task, oid)
        if e is None or not class_of(str(e["type"])).fillable:
            continue
        wanted = [s for s in states if s.startswith("filled_with_") or s == "empty"]
        if not wanted or any(s.startswith("filled_with_") for s in e.get("states", [])):
            continue
        liquid = "coffee" if wanted[0] == "filled_with_water" else "water"
        t = copy.deepcopy(task)
        te = _scene_entry(t, oid)
        assert te is not None
        _set_state(te, ["empty"], [f"filled_with_{liquid}"])
        need = "empty" if wanted[0] == "empty" else wanted[0].removeprefix("filled_with_")
        wants = "empty" if need == "empty" else f"filled with {need}"
        mech = f"{oid} starts filled with {liquid}; the goal needs it {wants}"
        out.append(_Candidate(mech, 0, t, details={"object": oid, "liquid": liquid}))
    return out


def _missing_navigation(task: dict[str, Any]) -> list[_Candidate]:
    trace, _ = _simulate(task)
    out = []
    for i, s in enumerate(trace.steps, 1):
        if s.name != "navigate_to_obj":
            continue
        t = copy.deepcopy(task)
        del t["plan"][i - 1]
        carrying = 0 if s.held_before is not None else 1
        out.append((carrying, i, _Candidate(f"step {i} ({s.action}) is missing from the plan", 0, t,
                                            details={"removed_step": i, "removed": s.action})))
    out.sort(key=lambda x: (x[0], x[1]))
    return [c for _, _, c in out]


_MECHANISMS = {
    "EnclosedObjectFailure": _enclosed,
    "DroppingObjFailure": lambda t: _drops(t, "DroppingObjFailure"),
    "DroppingAndDirtyObjFailure": lambda t: _drops(t, "DroppingAndDirtyObjFailure"),
    "DroppingAndBreakingObjFailure": lambda t: _drops(t, "DroppingAndBreakingObjFailure"),
    "DirtyObjFailure": _dirty,
    "OccupiedPutFailure": _occupied,
    "MissingStepFailure": _missing,
    "ActionExecutionFailure": _no_effect,
    "DietaryConstraintsViolationFailure": _diet,
    "WrongStepFailure": _wrong,
    "OccupiedByLiquidFailure": _prefilled,
    "MissingNavigationFailure": _missing_navigation,
}

#: Failures that leave the world untouched (the task goes wrong for the human, not the robot).
_NOT_SIMULATED = {"DietaryConstraintsViolationFailure"}


def _resolve_failure(failure_class: str | int) -> str:
    if isinstance(failure_class, int) or (isinstance(failure_class, str) and failure_class.isdigit()):
        n = int(failure_class)
        if not 1 <= n <= len(FAILURE_ORDER):
            raise ValueError(f"failure number must be 1…{len(FAILURE_ORDER)}, got {n}")
        return FAILURE_ORDER[n - 1]
    if failure_class not in _MECHANISMS:
        raise ValueError(f"unknown failure class {failure_class!r}; known: {', '.join(FAILURE_ORDER)}")
    return failure_class


def candidates(task: Mapping[str, Any] | str | Path, failure_class: str | int) -> list[_Candidate]:
    """Every checked way to inject ``failure_class`` into ``task``, most natural first."""
    t = _load(task)
    failure = _resolve_failure(failure_class)
    out = _MECHANISMS[failure](t)
    if failure not in _NOT_SIMULATED:
        out = [c for c in out if _simulate(c.task, c.faults)[0].derailed]
    return out


def _load(task: Mapping[str, Any] | str | Path) -> dict[str, Any]:
    if isinstance(task, Mapping):
        return copy.deepcopy(dict(task))
    from recover_client.tasks import load_task

    return load_task(task)


#: A drop of the plain kind may come out breaking or dirtying what was held (DESIGN.md §4).
_DROP_FAMILY = ("DroppingObjFailure", "DroppingAndBreakingObjFailure", "DroppingAndDirtyObjFailure")


def inject(task: Mapping[str, Any] | str | Path, failure_class: str | int, seed: int = 0, *,
           strict: bool = True) -> Episode:
    """Inject ``failure_class`` (a name or the paper's number 1–12) into ``task``.

    ``task`` is a task dict, ``"T1"``…``"T12"`` or a task file. For the paper's tasks only the
    90 pairs of DESIGN.md §7 are allowed: a grey cell raises ``ValueError``; so does a task
    with no way to inject the failure. The input task is never modified.

    ``strict=False`` (``recover run``) also allows a grey cell when a realistic mechanism
    exists; a plain drop in a task whose held objects all break or get dirty then becomes that
    drop (a subclass of DroppingObjFailure). The record says it is outside the paper's grid.
    """
    t = _load(task)
    failure = _resolve_failure(failure_class)
    tid = str(t.get("id", ""))
    outside = tid in _GRID and (tid, failure) not in POSSIBLE_PAIRS
    if outside and strict:
        n = FAILURE_ORDER.index(failure) + 1
        raise ValueError(f"{failure} ({n}) is not possible in {tid} (a grey cell of the paper's Table 4); "
                         f"possible there: {', '.join(possible_failures(tid))}")
    found = candidates(t, failure)
    if not found and not strict and failure == "DroppingObjFailure":
        for sub in _DROP_FAMILY[1:]:
            found = candidates(t, sub)
            if found:
                break
    if not found:
        raise ValueError(f"no realistic way to inject {failure} into task {tid or t.get('name')!r}")
    chosen = found[seed % len(found)]
    record = {"failure": failure, "expected_step": chosen.expected_step, "mechanism": chosen.mechanism,
              "task": tid, "seed": seed, "failure_number": FAILURE_ORDER.index(failure) + 1,
              **chosen.details}
    if outside:
        record["outside_paper_grid"] = True
    return Episode(task=chosen.task, faults=[dict(f) for f in chosen.faults], record=record)
