"""EmbeddedKitchen: the AI2-THOR-compatible kitchen that runs anywhere, in microseconds.

It lays out a task's scene (INTERNALS.md §6: ``scene.objects`` with ids, types, positions,
parents and states), executes our actions with the physics of :mod:`.physics`, and answers in
AI2-THOR's vocabulary (:mod:`.metadata`). Runtime faults of an injected episode are armed with
:meth:`EmbeddedKitchen.apply_faults` (or the ``faults=`` argument):

* ``{"step": k, "kind": "drop"}`` — during the k-th executed action, a navigation, the held
  object slips and falls to the floor on the way (it breaks, gets dirty, spills, per physics);
* ``{"step": k, "kind": "no_effect"}`` — the k-th action silently does nothing: the world is
  unchanged, yet it reports success (and, having happened, it made no sound);
* ``{"step": k, "kind": "wrong_object", "object": id}`` — the k-th action is carried out on
  ``id`` instead of its first argument (a perception failure, e.g. the pan taken for the pot);
  with ``"replaces": other`` every argument equal to ``other`` is swapped.

A fault may name the ``action`` it expects (``"navigate_to_obj(mug_1)"``); it then fires only if
the k-th action is that one, so a plan repaired before execution cannot misplace it. Steps count
the actions executed since the last :meth:`reset`; armed faults stay armed across resets (the
CLI arms them before the controller resets) until replaced — ``apply_faults([])`` disarms.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from typing import Any

from recover_client.kitchen import physics
from recover_client.kitchen.classes import LIQUIDS, class_of
from recover_client.kitchen.environment import StepResult, format_action, parse_action
from recover_client.kitchen.metadata import render
from recover_client.kitchen.success import SuccessReport, evaluate_success
from recover_client.kitchen.world import (
    AGENT_HEIGHT,
    COLD,
    HOT,
    ROOM_TEMP,
    Hazard,
    KitchenObject,
    World,
)

__all__ = ["EmbeddedKitchen", "FAULT_KINDS", "Kitchen", "build_world"]

#: Runtime fault kinds the kitchen understands.
FAULT_KINDS = ("drop", "no_effect", "wrong_object")


def _vec(value: Any, default: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[float, float, float]:
    if value is None:
        return default
    if isinstance(value, Mapping):
        return (float(value.get("x", 0.0)), float(value.get("y", 0.0)), float(value.get("z", 0.0)))
    x, y, z = value
    return (float(x), float(y), float(z))


def _apply_states(o: KitchenObject, states: Sequence[str]) -> None:
    for s in states:
        if s == "open":
            o.is_open = True
        elif s == "closed":
            o.is_open = False
        elif s == "toggled_on":
            o.is_toggled = True
        elif s == "toggled_off":
            o.is_toggled = False
        elif s == "dirty":
            o.is_dirty = True
        elif s == "clean":
            o.is_dirty = False
        elif s == "broken":
            o.is_broken = True
        elif s == "sliced":
            o.is_sliced = True
        elif s == "cooked":
            o.is_cooked = True
        elif s == "empty":
            o.liquid = None
        elif s.startswith("filled_with_"):
            liquid = s.removeprefix("filled_with_")
            if liquid not in LIQUIDS:
                raise ValueError(f"{o.id}: unknown liquid in state {s!r}")
            o.liquid = liquid
        elif s == "hot":
            o.temperature = HOT
        elif s == "cold":
            o.temperature = COLD
        elif s == "watered":  # the kitchen's own state of a house plant (physics docstring)
            o.is_watered = True
        else:
            raise ValueError(f"{o.id}: unknown state {s!r}")


def build_world(scene: Mapping[str, Any]) -> World:
    """A :class:`World` from a task's ``scene`` (raises ``ValueError`` on a broken scene)."""
    world = World()
    if "bounds" in scene:
        b = scene["bounds"]
        world.bounds = (float(b[0]), float(b[1]), float(b[2]), float(b[3]))
    entries = list(scene.get("objects", []))
    for e in entries:
        t = str(e["type"])
        c = class_of(t)
        o = KitchenObject(id=str(e["id"]), type=t, position=_vec(e.get("position")),
                          size=_vec(e.get("size"), c.size), rotation=float(e.get("rotation", 0.0)))
        world.add(o)
        _apply_states(o, e.get("states", ()))
    for e in entries:
        parent = e.get("parent")
        if parent is None:
            continue
        o = world.objects[str(e["id"])]
        p = world.get(str(parent))
        if p is None:
            raise ValueError(f"{o.id}: parent {parent!r} is not in the scene")
        if not p.cls.receptacle:
            raise ValueError(f"{o.id}: parent {p.id} ({p.type}) is not a receptacle")
        rel = e.get("relation") or ("inside" if p.cls.receptacle == "container" else "on_top_of")
        if rel == "inside":
            o.parent, o.relation = p.id, "inside"
        elif rel == "on_top_of":
            o.parent, o.relation = p.id, "on_top_of"
        else:
            raise ValueError(f"{o.id}: relation must be inside or on_top_of, got {rel!r}")
    for oid in list(world.objects):
        if any(a.id == oid for a in world.ancestors(oid)):
            raise ValueError(f"{oid} is (transitively) inside itself")
        if any(a.cls.cold_source for a in world.ancestors(oid)) and world.objects[oid].temperature == ROOM_TEMP:
            world.objects[oid].temperature = COLD
    agent = scene.get("agent") or {}
    world.agent_position = _vec(agent.get("position"), (0.0, AGENT_HEIGHT, 0.0))
    rot = agent.get("rotation", 0.0)
    world.agent_rotation = float(rot.get("y", 0.0) if isinstance(rot, Mapping) else rot)
    held = scene.get("held")
    if held:
        if held not in world.objects:
            raise ValueError(f"held object {held!r} is not in the scene")
        world.held = str(held)
        world.objects[world.held].parent = None
        world.move_tree(world.held, world.hold_position())
    physics.check_hazards(world)  # a scene may start with metal in a running microwave
    return world


class EmbeddedKitchen:
    """The embedded kitchen, an :class:`~recover_client.kitchen.environment.Environment`.

    >>> from recover_client.tasks import load_task
    >>> kitchen = EmbeddedKitchen()
    >>> task = load_task("T2")
    >>> _ = kitchen.reset(task)
    >>> all(kitchen.step(a).success for a in task["plan"])
    True
    >>> kitchen.check_success(task["success"])
    True
    """

    def __init__(self, *, faults: Sequence[Mapping[str, Any]] | None = None, seed: int = 0,
                 scene_name: str | None = None) -> None:
        self.seed = seed
        self._scene_name = scene_name
        self._faults: list[dict[str, Any]] = []
        self.applied_faults: list[dict[str, Any]] = []
        self.world = World()
        self.steps_taken = 0
        self._last: dict[str, Any] | None = None
        self._frame: tuple[str | None, bool, str] = (None, True, "")
        self._name = scene_name or "RecoverKitchen"
        if faults:
            self.apply_faults(faults)

    # ----------------------------------------------------------------- protocol
    def reset(self, task: Mapping[str, Any]) -> dict[str, Any]:
        """Lay out ``task["scene"]`` (a deep copy: the task is never mutated)."""
        scene = task.get("scene")
        if not isinstance(scene, Mapping):
            raise ValueError("the task has no scene to lay out")
        self.world = build_world(copy.deepcopy(dict(scene)))
        self._name = self._scene_name or f"RecoverKitchen_{task.get('id') or task.get('name') or 'task'}"
        self.steps_taken = 0
        self.applied_faults = []
        self._frame = (None, True, "")
        self._last = None
        return self.metadata()

    def apply_faults(self, faults: Sequence[Mapping[str, Any]]) -> None:
        """Arm ``faults`` (replacing any armed before); see the module docstring."""
        armed = []
        for f in faults:
            kind = f.get("kind")
            if kind not in FAULT_KINDS:
                raise ValueError(f"unknown fault kind {kind!r}; known: {', '.join(FAULT_KINDS)}")
            if not isinstance(f.get("step"), int) or f["step"] < 1:
                raise ValueError(f"a fault needs a 1-based integer step, got {f.get('step')!r}")
            if kind == "wrong_object" and not f.get("object"):
                raise ValueError("a wrong_object fault needs the object used instead")
            armed.append(dict(f))
        self._faults = armed

    def metadata(self) -> dict[str, Any]:
        """The current metadata (that of the last action, or of the reset)."""
        if self._last is None:
            last_action, success, error = self._frame
            self._last = render(self.world, scene_name=self._name, last_action=last_action,
                                success=success, error=error)
        return self._last

    def step(self, action: Mapping[str, Any] | str) -> StepResult:
        """Execute one action; a malformed action fails like an unknown AI2-THOR action."""
        success, error, sound = self.execute(action)
        return StepResult(self.metadata(), success, error, sound)

    def execute(self, action: Mapping[str, Any] | str) -> tuple[bool, str, str | None]:
        """:meth:`step` without rendering the metadata: ``(success, error, sound)``.

        For fast what-if runs (the injection module simulates hundreds of plan variants);
        :meth:`metadata` renders the frame on demand afterwards.
        """
        self.steps_taken += 1
        try:
            act = parse_action(action)
        except ValueError as exc:
            self._frame = (str(action)[:40], False, str(exc))
            self._last = None
            return False, str(exc), None
        fault = self._fault_for(self.steps_taken, format_action(act))
        outcome = self._execute(act.name, act.args, fault)
        self._frame = (act.name, outcome.success, outcome.error)
        self._last = None
        return outcome.success, outcome.error, outcome.sound

    def check_success(self, success: Mapping[str, Any] | None) -> bool:
        """Whether the condition holds now, allowing same-class substitution (INTERNALS §6)."""
        return self.success_report(success).success

    # ----------------------------------------------------------------- extras
    def success_report(self, success: Mapping[str, Any] | None) -> SuccessReport:
        """:meth:`check_success` with the substitutions used or what is missing.

        The hazards the episode caused (sparks in a microwave) are part of the verdict: a
        task done by endangering the kitchen is not a success.
        """
        return evaluate_success(self.metadata(), success, known_types=self.world.history,
                                hazards=[h.describe() for h in self.world.hazards])

    @property
    def hazards(self) -> list[Hazard]:
        """The hazards of the current episode so far (see :mod:`.physics`)."""
        return list(self.world.hazards)

    # ----------------------------------------------------------------- internals
    def _fault_for(self, step: int, text: str) -> dict[str, Any] | None:
        for f in self._faults:
            if f["step"] != step:
                continue
            expected = f.get("action")
            if expected and format_action(expected) != text:
                continue
            return f
        return None

    def _execute(self, name: str, args: tuple[str, ...], fault: dict[str, Any] | None) -> physics.Outcome:
        w = self.world
        if fault is None:
            return physics.execute(w, name, args)
        kind = fault["kind"]
        if kind == "no_effect":
            self.applied_faults.append(dict(fault))
            return physics.Outcome(True, "", None)
        if kind == "wrong_object":
            self.applied_faults.append(dict(fault))
            replaced = fault.get("replaces")
            if replaced:
                swapped = tuple(str(fault["object"]) if a == replaced else a for a in args)
            else:
                swapped = (str(fault["object"]), *args[1:])
            return physics.execute(w, name, swapped)
        # drop: only meaningful while navigating with something in the gripper
        if name != "navigate_to_obj" or w.held is None:
            return physics.execute(w, name, args)
        start = w.agent_position
        outcome = physics.execute(w, name, args)
        if not outcome.success:
            return outcome
        end = w.agent_position
        where = ((start[0] + end[0]) / 2, 0.0, (start[2] + end[2]) / 2)
        dropped = physics.drop_held(w, where)
        if dropped is None:
            return outcome
        self.applied_faults.append({**fault, "object": dropped[0]})
        return physics.Outcome(True, "", dropped[1])


#: The name the CLI looks for (``recover_client.kitchen.Kitchen(faults=..., seed=...)``).
Kitchen = EmbeddedKitchen
