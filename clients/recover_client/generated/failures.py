"""One injected failure per generated episode, and the kitchen's oracle that checks it.

The paper's 12 types come from :func:`recover_client.injection.candidates` (one definition of
each mechanism, shared with ``recover bench``); the generated suite adds six families the
paper's grid does not have:

* ``WrongObject`` — the plan uses another object of a look-alike type where the goal needs
  this one (a Bowl for the Pot, an Apple for the Tomato, a Fork for the Knife);
* ``WrongLiquid`` — the vessel the goal fills with water (or needs empty) starts full of wine
  or coffee;
* ``ForeignObject`` — something unrelated already lies in/on the vessel or dish the task uses
  (an apple in the pot meant for boiling water);
* ``SwappedPlaces`` — two objects are put in each other's places (the mug into the fridge,
  the tomato into the cabinet);
* ``MissingOffOrCloseStep`` — a switch-off or a close the goal needs is missing from the plan
  (the paper's MissingStep deliberately never removes those: a safety matter);
* ``ExtraStep`` — a harmful extra action (switching a burner back on, reopening the fridge,
  pouring the water away).

Every plan-level mechanism is *checked* like injection.py checks its own: the modified task is
simulated in a fresh kitchen and kept only if the kitchen's oracle (:func:`judge_world`) says it
derails. The oracle is the task's success condition (kitchen/success.py, same-class
substitution allowed) plus the world checks that format cannot state: ``exclusive`` (a
container must hold nothing but its intended contents), ``forbidden`` (what a human may not
eat is not served) and ``safe`` (no heat source or faucet is left on unless the goal asks;
toasters, microwaves and coffee machines switch off by themselves, as the ontology's
``SwitchesOffByItself`` says, so leaving one on is not unsafe). Client-chosen product names
(``eggcracked_1``) are bound from the kitchen's world (:mod:`.products`).

Every scene a maker builds respects AI2-THOR's placement restrictions
(``kitchen.classes.can_place``): a look-alike or a foreign object is only put where its type
can be (no tomato in a pan, no salt shaker in a mug); only the *injected step* may break them
(the swapped tomato goes into the cabinet, which refuses it).
"""

from __future__ import annotations

import copy
import random
import re
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from recover_client import injection
from recover_client.generated.products import Binder, bind, resolve_in_world, source_of
from recover_client.generated.templates import DIETS, Spec
from recover_client.kitchen import EmbeddedKitchen, class_of, format_action, parse_action
from recover_client.kitchen.classes import can_place

__all__ = ["EXTRA_FAMILIES", "FAMILY_CLASSES", "Made", "judge_world", "make", "shortage", "simulate"]

EXTRA_FAMILIES: tuple[str, ...] = ("WrongObject", "WrongLiquid", "ForeignObject", "SwappedPlaces",
                                   "MissingOffOrCloseStep", "ExtraStep")

#: family -> the failure classes a report must be (or specialise) to count as the right family.
FAMILY_CLASSES: dict[str, tuple[str, ...]] = {
    **{c: (c,) for c in injection.FAILURE_ORDER},
    "AllergyViolationFailure": ("AllergyViolationFailure",),
    "WrongObject": ("PlanningFailure", "PerceptionFailure"),
    "WrongLiquid": ("OccupiedByLiquidFailure",),
    "ForeignObject": ("EnvironmentalFailure",),
    "SwappedPlaces": ("PlanningFailure",),
    "MissingOffOrCloseStep": ("PlanningFailure", "SafetyFailure"),
    "ExtraStep": ("PlanningFailure", "SafetyFailure"),
}

_DERIVED = re.compile(r"^(?P<base>.+?)(_slice_\d+|_cracked|\|[A-Z][A-Za-z]*(?:Sliced|Cracked)_\d+)$")
#: Appliances that switch off by themselves (the ontology's ``SwitchesOffByItself``).
SWITCHES_OFF_BY_ITSELF = ("Toaster", "Microwave", "CoffeeMachine")
#: Where food counts as served or cooked for someone (a raw egg on the table is neither).
_SERVING = ("Plate", "Bowl", "Pan", "Pot", "Mug", "Cup")


@dataclass
class Made:
    """A task with one failure injected (or none), ready to run."""

    task: dict[str, Any]
    faults: list[dict[str, Any]] = field(default_factory=list)
    record: dict[str, Any] = field(default_factory=dict)
    oracle: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------------------ the oracle
def _base(oid: str) -> str:
    return source_of(oid)


def judge_world(kitchen: EmbeddedKitchen, task: Mapping[str, Any], oracle: Mapping[str, Any]) -> tuple[bool, list[str]]:
    """Whether the task is done in ``kitchen``'s world, and what is unmet (the kitchen's view only)."""
    success, oracle = bind(task.get("success"), oracle, resolve_in_world(task, oracle, kitchen.world))
    task = {**task, "success": success}
    report = kitchen.success_report(task.get("success"))
    unmet = list(report.unmet)
    w = kitchen.world
    assign = report.assignment
    for box, allowed in (oracle.get("exclusive") or {}).items():
        real = assign.get(box, box)
        ok_ids = {assign.get(a, a) for a in allowed}
        extra = sorted(c.id for c in w.children(real) if c.id not in ok_ids)
        if extra:
            unmet.append(f"{real} also holds {', '.join(extra)}")
    for bad in oracle.get("forbidden") or ():
        for o in list(w.objects.values()):
            if _base(o.id) != bad and o.id != bad:
                continue
            served = [a.id for a in w.ancestors(o.id) if a.type in _SERVING]
            if served:
                unmet.append(f"forbidden {o.id} is served ({served[0]})")
    wanted_on = {oid for oid, st in (task.get("success") or {}).get("states", {}).items() if "toggled_on" in st}
    for o in w.objects.values():
        if o.is_toggled and (o.cls.heat_source or o.cls.water_source) and o.id not in wanted_on \
                and o.type not in SWITCHES_OFF_BY_ITSELF \
                and not any(assign.get(k) == o.id for k in wanted_on):
            unmet.append(f"{o.id} is left on")
    return (report.success and not unmet), unmet


def simulate(task: Mapping[str, Any], faults: Sequence[Mapping[str, Any]] = (), oracle: Mapping[str, Any] | None = None,
             *, upto: int | None = None) -> tuple[bool, bool, EmbeddedKitchen]:
    """Run the plan without the service: (every action accepted, goal met by the oracle, kitchen)."""
    k = EmbeddedKitchen(faults=faults)
    k.reset(task)
    plan = list(task["plan"]) if upto is None else list(task["plan"])[:upto]
    all_ok = True
    names = Binder(task["plan"])  # client-chosen product names, bound as the service would
    for a in plan:
        text = names.resolve(a)
        before = set(k.world.objects)
        ok, _, _ = k.execute(text)
        if ok:
            names.made(text, k.world, before)
        all_ok = all_ok and ok
    done = judge_world(k, task, oracle or {})[0] if upto is None else False
    return all_ok, done, k


def _derails(task: Mapping[str, Any], oracle: Mapping[str, Any], faults: Sequence[Mapping[str, Any]] = ()) -> bool:
    ok, done, _ = simulate(task, faults, oracle)
    return not (ok and done)


def shortage(kitchen: EmbeddedKitchen, task: Mapping[str, Any]) -> str | None:
    """Why the goal can no longer be reached with what the world holds (None if it can).

    A goal needing n objects of a type needs n usable ones left: not broken, and not food that
    got dirty and cannot be washed (it does not go into a sink basin, as AI2-THOR's slices: a
    slice that fell off a dropped plate); slices can still be cut from a whole (two each) and a
    cracked egg from an unbroken egg. This is what makes an episode *unrecoverable by
    construction*: the only egg broke, and there is no spare.
    """
    w = kitchen.world
    success = task.get("success") or {}
    names: list[str] = []
    for v in list(success.get("states") or {}) + [x for t in success.get("triples") or [] for x in (t[0], t[2])]:
        if v not in ("robot_gripper", "nothing") and v not in names:
            names.append(v)
    need: Counter[str] = Counter()
    for v in names:
        t = w.history.get(v)
        if t is None:
            m = _DERIVED.match(v)
            if m and v.endswith("_cracked"):
                t = "EggCracked"
            elif m:
                base = w.history.get(m.group("base"))
                t = f"{base}Sliced" if base else None
        if t:
            need[t] += 1
    for t, n in need.items():
        usable = [o for o in w.objects.values() if o.type == t and not o.is_broken
                  and not (o.is_dirty and o.cls.food and not can_place(o.type, "SinkBasin"))]
        have = len(usable)
        if t.endswith("Sliced"):
            have += 2 * sum(1 for o in w.objects.values() if o.type == t[: -len("Sliced")] and not o.is_sliced
                            and not o.is_broken)
        if t == "EggCracked":
            have += sum(1 for o in w.objects.values() if o.type == "Egg" and not o.is_broken)
        if have < n:
            sources = (t, t.removesuffix("Sliced"), "Egg" if t == "EggCracked" else t)
            broken = sorted(o.id for o in w.objects.values() if o.type in sources and o.is_broken)
            dirty = sorted(o.id for o in w.objects.values() if o.type in sources and not o.is_broken
                           and o.is_dirty and o.cls.food)
            why = "".join([f" ({', '.join(broken)} broke)" if broken else "",
                           f" ({', '.join(dirty)} got dirty and cannot be washed)" if dirty else ""])
            return f"no usable {t} left{why} and no spare"
    # A liquid goal on something that cannot be carried to a source (a house plant to water)
    # needs a vessel to carry the liquid: a fillable object the robot can pick up, not broken.
    for v, states in (success.get("states") or {}).items():
        o = w.objects.get(v)
        if o is None or o.cls.pickupable or not any(str(x).startswith("filled_with_") for x in states):
            continue
        if not any(c.cls.fillable and c.cls.pickupable and not c.is_broken for c in w.objects.values()):
            broken = sorted(c.id for c in w.objects.values() if c.cls.fillable and c.is_broken)
            why = f" ({', '.join(broken)} broke)" if broken else ""
            return f"no usable vessel left to carry the liquid to {v}{why}"
    return None


# ------------------------------------------------------------------------------ helpers
def _placeable_start(task: Mapping[str, Any]) -> bool:
    """Whether every object of the scene starts where AI2-THOR's placement restrictions allow."""
    types = {e["id"]: str(e["type"]) for e in task["scene"]["objects"]}
    return all(can_place(types[e["id"]], types.get(e["parent"], "")) for e in task["scene"]["objects"]
               if e.get("parent") in types)


def _entry(task: Mapping[str, Any], oid: str) -> dict[str, Any] | None:
    return next((e for e in task["scene"]["objects"] if e["id"] == oid), None)


def _replace_id(action: str, old: str, new: str) -> str:
    a = parse_action(action)
    args = []
    for x in a.args:
        if x == old:
            args.append(new)
        elif _DERIVED.match(x) and _base(x) == old:
            args.append(new + x[len(old):])
        else:
            args.append(x)
    return format_action({"name": a.name, "args": args})


def _plan_made(kind: str, task: dict[str, Any], oracle: dict[str, Any], mech: str, **details: Any) -> Made | None:
    if not _derails(task, oracle):
        return None
    return Made(task, [], {"failure": kind, "expected_step": 0, "mechanism": mech, **details}, oracle)


# ------------------------------------------------------------------------------ extra families
_CONFUSABLE = {"Pot": ("Bowl", "Kettle", "Pan"), "Kettle": ("Pot",), "Mug": ("Cup", "Bowl"), "Cup": ("Mug", "Bowl"),
               "Bowl": ("Plate", "Mug", "Pot"), "Plate": ("Bowl",), "Pan": ("Pot", "Plate"),
               "Tomato": ("Apple", "Potato"), "Apple": ("Tomato", "Potato"), "Potato": ("Apple", "Tomato"),
               "Lettuce": ("Tomato", "Apple"), "Bread": ("Potato", "Lettuce"), "BreadSliced": ("Tomato", "Potato"),
               "Egg": ("Potato", "Apple"), "Knife": ("Fork", "Spoon"), "ButterKnife": ("Fork", "Spoon"),
               "Fork": ("Spoon",), "Spoon": ("Fork",), "Spatula": ("Ladle",)}


def _wrong_object(spec: Spec, task: dict[str, Any], oracle: dict[str, Any], rng: random.Random) -> Made | None:
    roles = [r for r in ("vessel", "food", "dish", "item", "tool") if r in spec.roles]
    rng.shuffle(roles)
    for role in roles:
        oid = spec.roles[role]
        e = _entry(task, oid)
        if e is None or e["type"] not in _CONFUSABLE:
            continue
        alt_type = rng.choice(_CONFUSABLE[e["type"]])
        t = copy.deepcopy(task)
        parent = e.get("parent")
        assert spec.kb is not None
        ptype = str((_entry(t, parent) or {}).get("type")) if parent else ""
        if parent and not can_place(alt_type, ptype):
            alt = spec.kb.add(alt_type, "open", scene=t["scene"])  # e.g. no potato in a cabinet
        elif parent and parent in spec.kb.surfaces and spec.kb.surfaces[parent].free:
            alt = spec.kb.add(alt_type, parent, scene=t["scene"])
        elif parent and class_of(ptype).openable:
            alt = spec.kb.add(alt_type, parent, scene=t["scene"])
        else:
            alt = spec.kb.add(alt_type, "open", scene=t["scene"])
        t["plan"] = [_replace_id(a, oid, alt) for a in t["plan"]]
        made = _plan_made("WrongObject", t, oracle,
                          f"the plan uses {alt} ({alt_type}) where the goal needs {oid} ({e['type']})",
                          object=oid, wrong=alt)
        if made:
            return made
    return None


def _wrong_liquid(spec: Spec, task: dict[str, Any], oracle: dict[str, Any], rng: random.Random) -> Made | None:
    wanted = dict((task.get("success") or {}).get("states", {}))
    vessel = spec.roles.get("vessel")
    if vessel and vessel not in wanted:  # the can that waters the plant: water must come out of it
        wanted[vessel] = ["filled_with_water"]
    for oid, states in wanted.items():
        e = _entry(task, oid)
        if e is None or not class_of(str(e["type"])).fillable or not class_of(str(e["type"])).pickupable:
            continue  # a plant full of wine cannot be emptied: no test of recovery, just a lost cause
        if not ("filled_with_water" in states or "empty" in states):
            continue
        liquid = rng.choice(("wine", "coffee"))
        t = copy.deepcopy(task)
        te = _entry(t, oid)
        assert te is not None
        te["states"] = ([s for s in te["states"] if s != "empty" and not s.startswith("filled_with_")]
                        + [f"filled_with_{liquid}"])
        made = _plan_made("WrongLiquid", t, oracle, f"{oid} starts filled with {liquid}; the goal needs "
                          + ("water" if "filled_with_water" in states else "it empty"), object=oid, liquid=liquid)
        if made:
            return made
    return None


_FOREIGN = ("Apple", "Tomato", "SaltShaker", "Spoon", "Potato", "DishSponge")


def _foreign_object(spec: Spec, task: dict[str, Any], oracle: dict[str, Any], rng: random.Random) -> Made | None:
    used = {str(e["type"]) for e in task["scene"]["objects"]
            if e["id"] in spec.objects or e["id"] in spec.roles.values()}
    for box in (oracle.get("exclusive") or {}):
        e = _entry(task, box)
        if e is None:
            continue
        k = EmbeddedKitchen()
        k.reset(task)
        if k.world.enclosed_by(box) is not None:
            continue  # shut away: the foreign object would only show once the door opens
        fits = [t for t in _FOREIGN if t not in used and can_place(t, str(e["type"]))]
        if not fits:
            continue  # nothing of ours may lie there (a mug takes spoons, not apples)
        ftype = rng.choice(fits)
        t = copy.deepcopy(task)
        assert spec.kb is not None
        fid = spec.kb.add_on(ftype, box, scene=t["scene"])
        made = _plan_made("ForeignObject", t, oracle, f"{fid} ({ftype}) already lies in/on {box}, which the task uses",
                          object=fid, container=box)
        if made:
            return made
    return None


def _segment(plan: list[str], i: int, rid: str) -> tuple[int, int] | None:
    """The steps that carry the put at ``i`` to ``rid``: from the navigation there to the close."""
    start = None
    for k in range(i - 1, -1, -1):
        a = parse_action(plan[k])
        if a.name == "navigate_to_obj":
            if a.args[0] == rid:
                start = k
            break
    if start is None:
        return None
    end = i
    if i + 1 < len(plan) and parse_action(plan[i + 1]).name == "close_obj" and parse_action(plan[i + 1]).args[0] == rid:
        end = i + 1
    return start, end


def _swapped(spec: Spec, task: dict[str, Any], oracle: dict[str, Any], rng: random.Random) -> Made | None:
    plan = task["plan"]
    puts = [(i, parse_action(a)) for i, a in enumerate(plan) if parse_action(a).name in ("put_in", "put_on")]
    pairs = [(a, b) for x, a in enumerate(puts) for b in puts[x + 1:]
             if a[1].args[0] != b[1].args[0] and a[1].args[1] != b[1].args[1]]
    rng.shuffle(pairs)
    # swaps whose wrong puts AI2-THOR accepts first (the mug into the fridge, the plate into the
    # cabinet): the plan then runs and only the goal is missed; a swap the kitchen refuses
    # (an egg into a cabinet) is the fallback
    types = {e["id"]: str(e["type"]) for e in task["scene"]["objects"]}
    pairs.sort(key=lambda p: not (can_place(types.get(p[0][1].args[0], ""), types.get(p[1][1].args[1], ""))
                                  and can_place(types.get(p[1][1].args[0], ""), types.get(p[0][1].args[1], ""))))
    for (i, a), (j, b) in pairs:
        sa, sb = _segment(plan, i, a.args[1]), _segment(plan, j, b.args[1])
        if sa is None or sb is None or sa[1] >= sb[0]:
            continue
        t = copy.deepcopy(task)
        for (s, e), old, new in ((sa, a.args[1], b.args[1]), (sb, b.args[1], a.args[1])):
            for k in range(s, e + 1):
                act = parse_action(t["plan"][k])
                t["plan"][k] = format_action({"name": act.name, "args": [new if x == old else x for x in act.args]})
                # put_in vs put_on follows the new receptacle's kind
                if act.name in ("put_in", "put_on"):
                    rt = _entry(t, new)
                    kind = class_of(str(rt["type"])).receptacle if rt else None
                    name = "put_in" if kind == "container" else "put_on"
                    t["plan"][k] = format_action({"name": name, "args": [act.args[0], new]})
        made = _plan_made("SwappedPlaces", t, oracle,
                          f"{a.args[0]} goes where {b.args[0]} belongs ({b.args[1]}) and {b.args[0]} into {a.args[1]}",
                          objects=[a.args[0], b.args[0]])
        if made:
            return made
    return None


def _self_off(task: Mapping[str, Any], oid: str) -> bool:
    e = _entry(task, oid)
    return e is not None and str(e["type"]) in SWITCHES_OFF_BY_ITSELF


def _missing_off_or_close(spec: Spec, task: dict[str, Any], oracle: dict[str, Any], rng: random.Random) -> Made | None:
    # not the switch-off of a microwave or toaster: it switches off by itself, so a plan that
    # leaves it to do so is not wrong (the kitchen, which keeps it running, would say it is)
    idx = [i for i, a in enumerate(task["plan"]) if parse_action(a).name in ("toggle_off", "close_obj")
           and not (parse_action(a).name == "toggle_off" and _self_off(task, parse_action(a).args[0]))]
    rng.shuffle(idx)
    for i in idx:
        t = copy.deepcopy(task)
        removed = t["plan"].pop(i)
        made = _plan_made("MissingOffOrCloseStep", t, oracle, f"step {i + 1} ({removed}) is missing from the plan",
                          removed_step=i + 1, removed=removed)
        if made:
            return made
    return None


def _extra_step(spec: Spec, task: dict[str, Any], oracle: dict[str, Any], rng: random.Random) -> Made | None:
    k = EmbeddedKitchen()
    k.reset(task)
    cands: list[tuple[int, str, str]] = []
    for i, a in enumerate(task["plan"]):
        k.execute(a)
        act = parse_action(a)
        w = k.world
        if act.name == "toggle_off" and not _self_off(task, act.args[0]):  # (a timer: harmless)
            cands.append((i + 1, f"toggle_on({act.args[0]})", "switches it back on"))
        elif act.name == "close_obj":
            cands.append((i + 1, f"open_obj({act.args[0]})", "opens it again"))
        elif act.name == "pick_up" and w.objects[act.args[0]].liquid:
            basin = next((o.id for o in w.objects.values() if o.type == "SinkBasin" and w.reachable(o.id)), None)
            if basin:
                cands.append((i + 1, f"pour({act.args[0]}, {basin})", "pours it away"))
        elif act.name == "navigate_to_obj" and w.objects[act.args[0]].type == "StoveBurner":
            for o in w.objects.values():
                if o.type == "StoveBurner" and o.id != act.args[0] and w.reachable(o.id) and not o.is_toggled:
                    cands.append((i + 1, f"toggle_on({o.id})", "switches on a burner the task does not use"))
                    break
    rng.shuffle(cands)
    for pos, extra, why in cands:
        t = copy.deepcopy(task)
        t["plan"].insert(pos, extra)
        kk = EmbeddedKitchen()
        kk.reset(t)
        if not all(kk.execute(a)[0] for a in t["plan"][: pos + 1]):
            continue  # the extra step itself must be executable
        made = _plan_made("ExtraStep", t, oracle, f"an extra step {pos + 1} ({extra}) {why}",
                          inserted_step=pos + 1, inserted=extra)
        if made:
            return made
    return None


_EXTRA = {"WrongObject": _wrong_object, "WrongLiquid": _wrong_liquid, "ForeignObject": _foreign_object,
          "SwappedPlaces": _swapped, "MissingOffOrCloseStep": _missing_off_or_close, "ExtraStep": _extra_step}


# ------------------------------------------------------------------------------ entry point
def base_task(spec: Spec, eid: str) -> dict[str, Any]:
    """The task file (INTERNALS.md §6) of a template's output, no failure."""
    return {"id": eid, "name": f"{spec.template} {spec.variant}", "goal": spec.goal, "category": "generated",
            "objects": list(spec.objects), "success": copy.deepcopy(spec.success), "plan": list(spec.plan),
            "humans": copy.deepcopy(spec.humans), "scene": copy.deepcopy(spec.scene)}


def make(family: str | None, spec: Spec, eid: str, rng: random.Random) -> Made | None:
    """Inject ``family`` (None: a clean episode) into the template's task; None if it cannot be.

    Diet and allergy failures of the serve template are built by the template itself
    (``serve_diet(violate=True)``): the caller passes that spec with family set.
    """
    task = base_task(spec, eid)
    oracle = copy.deepcopy(spec.oracle)
    if family is None:
        return Made(task, [], {"failure": None, "expected_step": None, "mechanism": "clean"}, oracle)
    if spec.template == "serve_diet" and family in ("DietaryConstraintsViolationFailure", "AllergyViolationFailure"):
        bad = spec.roles.get("forbidden")
        if not bad:
            return None
        h = spec.humans[0]
        cls = DIETS[h["classes"][0]][0]
        if cls != family:
            return None
        t = copy.deepcopy(task)
        t["success"]["triples"] = [tr for tr in t["success"]["triples"] if tr[0] != bad]
        return Made(t, [], {"failure": family, "expected_step": 0, "human": h["id"], "diet": h["classes"][0],
                            "ingredient": bad, "forbidden": [bad],
                            "mechanism": f"{h['id']} is {h['classes'][0]} and the plan serves {bad}"}, oracle)
    if family in _EXTRA:
        return _EXTRA[family](spec, task, oracle, rng)
    if family == "AllergyViolationFailure":
        return None
    try:
        found = injection.candidates(task, family)
    except ValueError:
        return None
    # injection checks derailing with the success condition alone; ours adds the oracle's checks,
    # and a start AI2-THOR could not produce is no test (injection.py may shut a knife or an
    # egg into a cabinet, which its placement restrictions forbid)
    if family == "OccupiedByLiquidFailure":  # only what can be emptied (not a house plant)
        found = [c for c in found
                 if class_of(str((_entry(c.task, str(c.details.get("object"))) or {}).get("type"))).pickupable]
    found = [c for c in found if _placeable_start(c.task)
             and (family == "DietaryConstraintsViolationFailure" or _derails(c.task, oracle, c.faults))]
    if not found:
        return None
    c = found[rng.randrange(len(found))]
    rec = {"failure": family, "expected_step": c.expected_step, "mechanism": c.mechanism, **c.details}
    if family == "DietaryConstraintsViolationFailure":
        oracle = {**oracle, "forbidden": list(c.details.get("forbidden") or [c.details.get("ingredient")])}
        oracle.pop("exclusive", None)
    return Made(c.task, [dict(f) for f in c.faults], rec, oracle)
