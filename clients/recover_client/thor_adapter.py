"""ThorEnvironment: the Environment protocol over a real AI2-THOR controller (extra ``[thor]``).

Install with ``pip install 'recover[thor]'`` (ai2thor 5.0.0). AI2-THOR downloads a Unity build
on first start and needs an X display (``platform=Linux64``) or Vulkan with a GPU
(``platform=CloudRendering``)::

    from ai2thor.platform import CloudRendering       # a class, not the string "CloudRendering"
    from recover_client.thor_adapter import ThorEnvironment
    env = ThorEnvironment(scene="FloorPlan16", platform=CloudRendering)     # kwargs -> Controller
    metadata = env.reset({"name": "make coffee", "thor": {"scene": "FloorPlan16"}, "plan": [...]})
    env.step("pick_up(Mug|-01.76|+00.90|-00.62)")      # AI2-THOR ids ...
    env.step("navigate_to_obj(coffeemachine_1)")       # ... or readable ids: type_n

How our actions map to AI2-THOR (REFERENCE.md):

* ``navigate_to_obj(X)`` — ``GetReachablePositions`` (cached per scene), then ``Teleport`` to the
  reachable position nearest X, turned to face it and looking down at it;
* ``pick_up`` → ``PickupObject``; ``put_in``/``put_on`` → ``PutObject(objectId=R,
  placeStationary=True)`` (into R's receptacle part when R is not a receptacle itself: a
  ``Sink``'s ``SinkBasin``); ``open_obj``/``close_obj`` → ``OpenObject``/``CloseObject``;
* ``toggle_on``/``toggle_off`` → ``ToggleObjectOn``/``Off``; a stove burner that is not
  toggleable itself is switched through the ``StoveKnob`` whose ``controlledObjects`` name it;
* ``slice_obj`` → ``SliceObject`` (our contract: only with a knife in the gripper);
* ``crack_obj(Egg)`` (the egg held) → ``BreakObject`` on it — AI2-THOR turns it into an
  ``EggCracked``, which falls — then ``PickupObject`` of that ``EggCracked`` with
  ``forceAction``, as REFLECT's executor does: the cracked egg ends in the gripper and the plan
  goes on with ``put_in(eggcracked, pan)``;
* ``pour(O, T)`` → ``EmptyLiquidFromObject(O)`` and, if T is fillable and empty,
  ``FillObjectWithLiquid(T, fillLiquid=<O's liquid>)``.

Ids: an argument may be an AI2-THOR ``objectId`` or one of our readable ids — ``mug_1`` is the
first ``Mug`` (in ``objectId`` order), ``countertop_2`` the second ``CounterTop``, REFLECT's
``CounterTop-2`` and a bare ``Mug`` work too, ``tomato_1_slice_2`` is the second
``TomatoSliced`` cut from ``tomato_1``, ``egg_1_cracked`` the ``EggCracked`` it left. With
``readable_ids=True`` the returned metadata speaks readable ids too, so the task files written
for the embedded kitchen (``mug_1``, ``countertop_2``) line up with the observations.

Runtime faults (``apply_faults``) are emulated like the kitchen's: a drop is ``DropHandObject``
during the navigation (then ``BreakObject`` for a breakable object, ``DirtyObject`` for a
dirtyable one), a no-effect step is not sent to AI2-THOR at all. Tests drive this class with a
fake controller returning ``ai2thor.server.Event`` objects; they never start Unity.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from recover_client.kitchen.classes import class_of
from recover_client.kitchen.environment import StepResult, format_action, parse_action
from recover_client.kitchen.sounds import drop_sound, sound_for
from recover_client.kitchen.success import evaluate_success

__all__ = ["IdResolver", "ThorEnvironment", "ThorNotInstalled"]

_INSTALL_HINT = ("The AI2-THOR adapter needs the 'thor' extra: pip install 'recover[thor]' "
                 "(ai2thor==5.0.0); a real run also needs a display or a Vulkan GPU.")


class ThorNotInstalled(ImportError):
    """``ai2thor`` is not importable (install the ``[thor]`` extra)."""


def _controller_class() -> Any:
    try:
        from ai2thor.controller import Controller
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ThorNotInstalled(_INSTALL_HINT) from exc
    return Controller


_READABLE = re.compile(r"^(?P<type>[A-Za-z]+)(?:[_-](?P<n>\d+))?$")
_SLICE = re.compile(r"^(?P<base>.+)_slice_(?P<n>\d+)$")
_CRACKED = re.compile(r"^(?P<base>.+)_cracked$")


def _trailing_number(oid: str) -> int:
    m = re.search(r"(\d+)$", oid)
    return int(m.group(1)) if m else 0


def _as_dict(metadata: Any) -> dict[str, Any]:
    return dict(metadata) if not isinstance(metadata, dict) else metadata


class IdResolver:
    """Maps readable ids (``mug_1``, ``CounterTop-2``, ``tomato_1_slice_1``) to AI2-THOR ids.

    Numbering is per ``objectType``, in ``objectId`` order, fixed at the first metadata seen
    (:meth:`reset`) so an id keeps naming the same object all episode; objects that appear later
    (slices, a cracked egg) are named after what they came from.
    """

    def __init__(self) -> None:
        self._readable_to_thor: dict[str, str] = {}
        self._thor_to_readable: dict[str, str] = {}

    def reset(self, metadata: Mapping[str, Any]) -> None:
        self._readable_to_thor.clear()
        self._thor_to_readable.clear()
        self._number(metadata)

    def _number(self, metadata: Mapping[str, Any]) -> None:
        by_type: dict[str, list[str]] = {}
        for o in metadata.get("objects", []):
            oid = str(o["objectId"])
            if oid in self._thor_to_readable:
                continue
            by_type.setdefault(str(o["objectType"]), []).append(oid)
        for otype, ids in sorted(by_type.items()):
            for oid in sorted(ids):
                name = self._derived_name(oid, otype, metadata)
                if name is None:
                    n = 1
                    while f"{otype.lower()}_{n}" in self._readable_to_thor:
                        n += 1
                    name = f"{otype.lower()}_{n}"
                self._readable_to_thor[name] = oid
                self._thor_to_readable[oid] = name

    def _derived_name(self, oid: str, otype: str, metadata: Mapping[str, Any]) -> str | None:
        """``tomato_1_slice_2`` for ``Tomato|...|TomatoSliced_2``; ``egg_1_cracked`` likewise."""
        if "|" not in oid:
            return None
        head, _, tail = oid.rpartition("|")
        base = self._thor_to_readable.get(head)
        if base is None:
            return None
        if otype.endswith("Sliced"):
            m = re.search(r"_(\d+)$", tail)
            return f"{base}_slice_{int(m.group(1)) if m else 1}"
        if otype == "EggCracked":
            return f"{base}_cracked"
        return None

    def readable(self, thor_id: str) -> str:
        return self._thor_to_readable.get(thor_id, thor_id)

    def resolve(self, oid: str, metadata: Mapping[str, Any]) -> str | None:
        """The AI2-THOR ``objectId`` that ``oid`` names in ``metadata``, or ``None``."""
        objects = metadata.get("objects", [])
        ids = {str(o["objectId"]) for o in objects}
        if oid in ids:
            return oid
        self._number(metadata)
        known = self._readable_to_thor.get(oid) or self._readable_to_thor.get(oid.lower())
        if known in ids:
            return known
        m = _READABLE.match(oid)
        if m:  # REFLECT style: Mug, CounterTop-2, StoveBurner_4
            t, n = m.group("type").lower(), int(m.group("n") or 1)
            same = sorted(str(o["objectId"]) for o in objects if str(o["objectType"]).lower() == t)
            if len(same) >= n:
                return same[n - 1]
        m = _SLICE.match(oid)
        if m:
            base = self.resolve(m.group("base"), metadata)
            pieces = sorted((str(o["objectId"]) for o in objects
                             if base and str(o["objectId"]).startswith(base + "|")
                             and str(o["objectType"]).endswith("Sliced")), key=_trailing_number)
            n = int(m.group("n"))
            if len(pieces) >= n:
                return pieces[n - 1]
        m = _CRACKED.match(oid)
        if m:
            base = self.resolve(m.group("base"), metadata)
            for o in objects:
                if base and str(o["objectType"]) == "EggCracked" and str(o["objectId"]).startswith(base + "|"):
                    return str(o["objectId"])
        return None

    def rename(self, metadata: Mapping[str, Any]) -> dict[str, Any]:
        """A copy of ``metadata`` with every object id replaced by its readable id."""
        self._number(metadata)
        r = self.readable
        out = dict(metadata)
        objs = []
        for o in metadata.get("objects", []):
            o2 = dict(o)
            o2["objectId"] = r(str(o["objectId"]))
            for key in ("parentReceptacles", "receptacleObjectIds", "controlledObjects"):
                if o2.get(key):
                    o2[key] = [r(str(x)) for x in o2[key]]
            objs.append(o2)
        out["objects"] = objs
        out["inventoryObjects"] = [{**i, "objectId": r(str(i["objectId"]))}
                                   for i in metadata.get("inventoryObjects") or []]
        return out


class ThorEnvironment:
    """The Environment protocol (see :mod:`recover_client.kitchen.environment`) over AI2-THOR."""

    def __init__(self, controller: Any | None = None, *, scene: str = "FloorPlan1",
                 readable_ids: bool = False, rotate_step: float | None = None,
                 faults: Sequence[Mapping[str, Any]] | None = None, **controller_kwargs: Any) -> None:
        if controller is None:
            controller = _controller_class()(scene=scene, **controller_kwargs)
        self.controller = controller
        self.scene = scene
        self.readable_ids = readable_ids
        self.rotate_step = rotate_step
        self.resolver = IdResolver()
        self._event_md: dict[str, Any] = {}
        self._reachable: list[dict[str, float]] | None = None
        self._at: str | None = None
        self._faults: list[dict[str, Any]] = []
        self._history: dict[str, str] = {}
        self.steps_taken = 0
        if faults:
            self.apply_faults(faults)

    # ------------------------------------------------------------------ protocol
    def reset(self, task: Mapping[str, Any]) -> dict[str, Any]:
        """``controller.reset`` to the task's AI2-THOR scene, then its optional setup actions.

        The scene is ``task["thor"]["scene"]`` (else the constructor's); ``task["thor"]["setup"]``
        may list AI2-THOR actions (``{"action": "DirtyObject", "objectId": "mug_1"}``) to put
        objects in their initial states, ids resolved like action arguments.
        """
        raw = task.get("thor")
        thor: Mapping[str, Any] = raw if isinstance(raw, Mapping) else {}
        scene = str(thor.get("scene", self.scene))
        event = self.controller.reset(scene=scene)
        self._event_md = _as_dict(event.metadata)
        self.resolver.reset(self._event_md)
        self._reachable = None
        self._at = None
        self.steps_taken = 0
        self._history = {str(o["objectId"]): str(o["objectType"]) for o in self._event_md.get("objects", [])}
        for setup in thor.get("setup", []) or []:
            kw = dict(setup)
            action = kw.pop("action")
            if "objectId" in kw:
                kw["objectId"] = self.resolver.resolve(str(kw["objectId"]), self._event_md) or kw["objectId"]
            self._send(action, **kw)
        return self.metadata()

    def apply_faults(self, faults: Sequence[Mapping[str, Any]]) -> None:
        """Arm runtime faults (same format and semantics as the embedded kitchen's)."""
        self._faults = [dict(f) for f in faults]

    def metadata(self) -> dict[str, Any]:
        md = self._event_md
        return self.resolver.rename(md) if self.readable_ids else md

    def check_success(self, success: Mapping[str, Any] | None) -> bool:
        if not success:
            return True
        md = self.metadata()
        if self.readable_ids:
            return evaluate_success(md, success, known_types=self._history).success
        translated = self._translate_success(success)
        return evaluate_success(md, translated, known_types=self._history).success

    def step(self, action: Mapping[str, Any] | str) -> StepResult:
        self.steps_taken += 1
        try:
            act = parse_action(action)
        except ValueError as exc:
            return self._local_failure(str(exc))
        fault = self._fault_for(self.steps_taken, format_action(act))
        args = list(act.args)
        if fault is not None and fault.get("kind") == "wrong_object":
            replaced = fault.get("replaces")
            if replaced:
                args = [str(fault["object"]) if a == replaced else a for a in args]
            else:
                args[0] = str(fault["object"])
        if fault is not None and fault.get("kind") == "no_effect":
            md = dict(self._event_md)
            md.update(lastActionSuccess=True, errorMessage="")
            self._event_md = md
            return StepResult(self.metadata(), True, "", None)
        ids = []
        for a in args:
            rid = self.resolver.resolve(a, self._event_md)
            if rid is None:
                return self._local_failure(f"Object {a} is not in the scene")
            ids.append(rid)
        handler = getattr(self, f"_do_{act.name}")
        success, error, sound = handler(*ids)
        if success and fault is not None and fault.get("kind") == "drop" and act.name == "navigate_to_obj":
            sound = self._drop() or sound
        for o in self._event_md.get("objects", []):
            self._history.setdefault(str(o["objectId"]), str(o["objectType"]))
        return StepResult(self.metadata(), success, error, sound)

    # ------------------------------------------------------------------ helpers
    def _fault_for(self, step: int, text: str) -> dict[str, Any] | None:
        for f in self._faults:
            if f.get("step") == step and (not f.get("action") or format_action(f["action"]) == text):
                return f
        return None

    def _translate_success(self, success: Mapping[str, Any]) -> dict[str, Any]:
        md = self._event_md

        def tr(x: str) -> str:
            if x in ("robot_gripper", "nothing"):
                return x
            return self.resolver.resolve(x, md) or x

        return {"states": {tr(k): list(v) for k, v in (success.get("states") or {}).items()},
                "triples": [[tr(s), p, tr(o)] for s, p, o in (success.get("triples") or [])]}

    def _send(self, action: str, **kwargs: Any) -> tuple[bool, str]:
        event = self.controller.step(action=action, **kwargs)
        self._event_md = _as_dict(event.metadata)
        return bool(self._event_md.get("lastActionSuccess")), str(self._event_md.get("errorMessage") or "")

    def _local_failure(self, message: str) -> StepResult:
        md = dict(self._event_md)
        md.update(lastActionSuccess=False, errorMessage=message)
        self._event_md = md
        return StepResult(self.metadata(), False, message, None)

    def _obj(self, oid: str) -> Mapping[str, Any]:
        for o in self._event_md.get("objects", []):
            if o["objectId"] == oid:
                return o
        return {}

    def _held(self) -> str | None:
        inv = self._event_md.get("inventoryObjects") or []
        return str(inv[0]["objectId"]) if inv else None

    def _result(self, ok: bool, err: str, action: str, otype: str | None) -> tuple[bool, str, str | None]:
        return ok, err, (sound_for(action, otype) if ok else None)

    # ------------------------------------------------------------------ actions
    def _do_navigate_to_obj(self, oid: str) -> tuple[bool, str, str | None]:
        if oid == self._held():
            return False, f"Cannot navigate to {oid}: the robot is holding it", None
        target = self._obj(oid)
        if self._reachable is None:
            saved = self._event_md
            event = self.controller.step(action="GetReachablePositions")
            self._reachable = list(_as_dict(event.metadata).get("actionReturn") or [])
            self._event_md = saved
        if not self._reachable:
            return False, "No reachable positions in this scene", None
        p = target.get("position") or {}
        tx, ty, tz = float(p.get("x", 0)), float(p.get("y", 0)), float(p.get("z", 0))
        best = min(self._reachable, key=lambda q: math.hypot(q["x"] - tx, q["z"] - tz))
        yaw = math.degrees(math.atan2(tx - best["x"], tz - best["z"])) % 360.0
        if self.rotate_step:
            yaw = (round(yaw / self.rotate_step) * self.rotate_step) % 360.0
        dist = max(math.hypot(tx - best["x"], tz - best["z"]), 0.1)
        camera_y = float(best.get("y", 0.9)) + 0.675
        horizon = max(-30.0, min(60.0, math.degrees(math.atan2(camera_y - ty, dist))))
        ok, err = self._send("Teleport", position={"x": best["x"], "y": best.get("y", 0.9), "z": best["z"]},
                             rotation={"x": 0.0, "y": yaw, "z": 0.0}, horizon=round(horizon, 1),
                             standing=True)
        if ok:
            self._at = oid
        return self._result(ok, err, "navigate_to_obj", str(target.get("objectType")))

    def _do_pick_up(self, oid: str) -> tuple[bool, str, str | None]:
        ok, err = self._send("PickupObject", objectId=oid, forceAction=False)
        return self._result(ok, err, "pick_up", str(self._obj(oid).get("objectType")))

    def _put(self, oid: str, rid: str, action: str) -> tuple[bool, str, str | None]:
        if self._held() != oid:
            return False, f"{oid} is not in the gripper", None
        ok, err = self._send("PutObject", objectId=self._receiving_part(rid), forceAction=False,
                             placeStationary=True)
        return self._result(ok, err, action, str(self._obj(oid).get("objectType")))

    def _receiving_part(self, rid: str) -> str:
        """The receptacle that takes what is put into ``rid``: ``rid`` itself, or, when it is not a
        receptacle, its receptacle part (REFLECT writes ``put_in Pot Sink``; in AI2-THOR the pot
        goes into ``Sink|...|SinkBasin``)."""
        target = self._obj(rid)
        if not target or target.get("receptacle"):
            return rid
        parts = sorted(str(o["objectId"]) for o in self._event_md.get("objects", [])
                       if str(o["objectId"]).startswith(rid + "|") and o.get("receptacle"))
        return parts[0] if parts else rid

    def _do_put_in(self, oid: str, rid: str) -> tuple[bool, str, str | None]:
        return self._put(oid, rid, "put_in")

    def _do_put_on(self, oid: str, rid: str) -> tuple[bool, str, str | None]:
        return self._put(oid, rid, "put_on")

    def _do_open_obj(self, oid: str) -> tuple[bool, str, str | None]:
        ok, err = self._send("OpenObject", objectId=oid, forceAction=False)
        return self._result(ok, err, "open_obj", str(self._obj(oid).get("objectType")))

    def _do_close_obj(self, oid: str) -> tuple[bool, str, str | None]:
        ok, err = self._send("CloseObject", objectId=oid, forceAction=False)
        return self._result(ok, err, "close_obj", str(self._obj(oid).get("objectType")))

    def _switch(self, oid: str, on: bool) -> tuple[bool, str, str | None]:
        target = self._obj(oid)
        switch = oid
        if not target.get("toggleable"):
            for o in self._event_md.get("objects", []):
                if o.get("toggleable") and oid in (o.get("controlledObjects") or []):
                    switch = str(o["objectId"])
                    break
        ok, err = self._send("ToggleObjectOn" if on else "ToggleObjectOff", objectId=switch, forceAction=False)
        return self._result(ok, err, "toggle_on" if on else "toggle_off", str(target.get("objectType")))

    def _do_toggle_on(self, oid: str) -> tuple[bool, str, str | None]:
        return self._switch(oid, True)

    def _do_toggle_off(self, oid: str) -> tuple[bool, str, str | None]:
        return self._switch(oid, False)

    def _do_slice_obj(self, oid: str) -> tuple[bool, str, str | None]:
        held = self._held()
        if held is None or not class_of(str(self._obj(held).get("objectType"))).slicing_tool:
            return False, "Slicing needs a knife in the gripper", None
        ok, err = self._send("SliceObject", objectId=oid, forceAction=False)
        return self._result(ok, err, "slice_obj", str(self._obj(oid).get("objectType")))

    def _do_crack_obj(self, oid: str) -> tuple[bool, str, str | None]:
        if self._held() != oid:
            return False, f"{oid} must be in the gripper to crack it", None
        before = {str(o["objectId"]) for o in self._event_md.get("objects", [])}
        ok, err = self._send("BreakObject", objectId=oid, forceAction=True)
        if not ok:
            return False, err, None
        cracked = [str(o["objectId"]) for o in self._event_md.get("objects", [])
                   if o.get("objectType") == "EggCracked" and str(o["objectId"]) not in before]
        if not cracked:
            return False, f"breaking {oid} left no EggCracked", None
        ok, err = self._send("PickupObject", objectId=cracked[0], forceAction=True)
        return self._result(ok, err, "crack_obj", "Egg")

    def _do_pour(self, oid: str, tid: str) -> tuple[bool, str, str | None]:
        src = self._obj(oid)
        if self._held() != oid:
            return False, f"{oid} must be in the gripper to pour from it", None
        if not src.get("isFilledWithLiquid"):
            return False, f"{oid} is empty", None
        liquid = str(src.get("fillLiquid") or "water")
        ok, err = self._send("EmptyLiquidFromObject", objectId=oid, forceAction=True)
        if not ok:
            return False, err, None
        target = self._obj(tid)
        if target.get("canFillWithLiquid") and not target.get("isFilledWithLiquid"):
            ok, err = self._send("FillObjectWithLiquid", objectId=tid, fillLiquid=liquid, forceAction=True)
        return self._result(ok, err, "pour", str(src.get("objectType")))

    def _drop(self) -> str | None:
        """A drop fault: the held object falls (and breaks or gets dirty, like the kitchen's)."""
        held = self._held()
        if held is None:
            return None
        otype = str(self._obj(held).get("objectType"))
        c = class_of(otype)
        ok, _ = self._send("DropHandObject", forceAction=True)
        if not ok:
            return None
        broke = False
        if c.breakable:
            broke, _ = self._send("BreakObject", objectId=held, forceAction=True)
        elif c.dirtyable:
            self._send("DirtyObject", objectId=held, forceAction=True)
        return drop_sound(c.material, broke)
