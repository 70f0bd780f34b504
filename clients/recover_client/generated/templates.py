"""Task templates over AI2-THOR types: each builds a scene, a plan and a success condition.

Why templates and not more task files: a hand-written task is tuned by whoever writes it; a
template draws the object types, the kitchen and the starting places at random, so the suite
measures what the service does on tasks nobody here looked at. Every plan is written against
a live :class:`~recover_client.kitchen.EmbeddedKitchen` by :class:`PlanBuilder` (each action is
executed as it is appended, and refused actions abort the template), so a clean plan is known
to execute; :func:`recover_client.generated.oracle` then checks that it completes the goal.

A template returns a :class:`Spec`; ``roles`` names the objects failure makers may use
(``vessel``, ``dish``, ``food``, ``tool``, ``heater``...). When the kitchen does not know a
type a variant needs, the variant raises :class:`Unsupported` with a note instead of building
a task the kitchen cannot run (since kitchen/classes.py holds all 125 AI2-THOR types, none is
skipped). Every put of a clean plan is placeable (AI2-THOR's placement restrictions,
``kitchen.classes.can_place``): the private kitchen refuses any other, so a template that
tried one fails with :class:`TemplateError` and is drawn again.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from recover_client.generated.scene import KitchenBuilder, known
from recover_client.kitchen import EmbeddedKitchen
from recover_client.kitchen.classes import can_place, class_of

__all__ = ["DIETS", "PlanBuilder", "Spec", "TEMPLATES", "TemplateError", "Unsupported"]


class TemplateError(RuntimeError):
    """A template wrote an action the kitchen refused (a bug or an unlucky layout)."""


class Unsupported(RuntimeError):
    """The kitchen does not know a type this variant needs (skipped, with a note)."""


@dataclass
class Spec:
    """What a template produced (before any failure is injected)."""

    template: str
    variant: str
    goal: str
    scene: dict[str, Any]
    plan: list[str]
    success: dict[str, Any]
    objects: list[str]
    humans: list[dict[str, Any]] = field(default_factory=list)
    roles: dict[str, str] = field(default_factory=dict)
    #: extra world checks the success format cannot say: {"exclusive": {container: [ids]},
    #: "forbidden": [ids]} (see generated.oracle)
    oracle: dict[str, Any] = field(default_factory=dict)
    spares: list[str] = field(default_factory=list)
    #: the builder of the scene (failure makers place extra objects with it)
    kb: KitchenBuilder | None = None


class PlanBuilder:
    """Appends actions to a plan while executing them in a private kitchen."""

    def __init__(self, kb: KitchenBuilder) -> None:
        self.kb = kb
        self.k = EmbeddedKitchen()
        self.k.reset({"id": "template", "scene": kb.scene})
        self.plan: list[str] = []

    @property
    def w(self) -> Any:
        """The kitchen world as the plan so far left it."""
        return self.k.world

    def do(self, name: str, *args: str) -> None:
        """Append one action; raise TemplateError if the kitchen refuses it."""
        text = f"{name}({', '.join(args)})"
        ok, err, _ = self.k.execute(text)
        if not ok:
            raise TemplateError(f"{text}: {err}")
        self.plan.append(text)

    def goto(self, oid: str, *, force: bool = False) -> None:
        """Navigate to ``oid`` unless it is already within reach (``force``: always)."""
        if force or (self.w.at != oid and not self.w.reachable(oid)):
            self.do("navigate_to_obj", oid)

    def fetch(self, oid: str) -> None:
        """Pick ``oid`` up, opening (and closing again) what it is shut in."""
        box = self.w.enclosed_by(oid)
        if box is not None:
            self.goto(box.id, force=True)
            self.do("open_obj", box.id)
            self.do("pick_up", oid)
            self.do("close_obj", box.id)
        else:
            self.goto(oid, force=True)
            self.do("pick_up", oid)

    def put(self, oid: str, rid: str, *, close: bool = True, verb: str | None = None) -> None:
        """Put the held ``oid`` in/on ``rid`` (opening a closed receptacle first).

        The verb follows the receptacle's kind, except in one put of five: ``put_in`` and
        ``put_on`` are one action (AI2-THOR's ``PutObject``), and plans written by others
        (REFLECT's ``put_in(eggcracked_1, pan_1)``) use either.
        """
        r = self.w.objects[rid]
        self.goto(rid)
        opened = False
        if r.cls.openable and not r.is_open:
            self.do("open_obj", rid)
            opened = True
        if verb is None:
            verb = "put_in" if r.cls.receptacle == "container" else "put_on"
            if self.kb.rng.random() < 0.2:
                verb = "put_on" if verb == "put_in" else "put_in"
        self.do(verb, oid, rid)
        if opened and close:
            self.do("close_obj", rid)

    def fill_at_sink(self, oid: str) -> tuple[str, str]:
        """Fetch ``oid``, put it into the sink basin, run the faucet (on, off) and take it
        again: it comes out filled with water (if fillable) and clean. Returns (basin, faucet)."""
        basin, faucet = self.kb.names["sink"][0], self.kb.names["faucet"][0]
        self.fetch(oid)
        self.goto(basin, force=True)
        self.put(oid, basin)
        self.do("toggle_on", faucet)
        self.do("toggle_off", faucet)
        self.do("pick_up", oid)
        return basin, faucet

    def slice_and_take(self, food: str, tool: str) -> str:
        """Fetch the knife ``tool``, slice ``food`` where it lies, put the knife down there and
        pick up the first slice (REFLECT's order: the gripper holds one thing). Returns it."""
        self.fetch(tool)
        self.goto(food, force=True)
        self.do("slice_obj", food)
        self.do("put_on", tool, self.parent(food) or self.kb.one("counter"))
        piece = f"{food}_slice_1"
        self.do("pick_up", piece)
        return piece

    def bring_out(self, oid: str) -> None:
        """If ``oid`` is shut away, take it out onto the counter of its cabinet (or any)."""
        box = self.w.enclosed_by(oid)
        if box is None:
            return
        self.fetch(oid)
        counter = self.kb.counter_of.get(box.id) or self.kb.one("counter")
        self.goto(counter, force=True)
        self.do("put_on", oid, counter)

    def parent(self, oid: str) -> str | None:
        """Where ``oid`` is now."""
        return self.w.objects[oid].parent


def _with(kb: KitchenBuilder, spec: Spec) -> Spec:
    spec.kb = kb
    return spec


def _rel(rid: str, kb: KitchenBuilder) -> str:
    t = next(e["type"] for e in kb.scene["objects"] if e["id"] == rid)
    return "inside" if class_of(t).receptacle == "container" else "on_top_of"


def _spare(kb: KitchenBuilder, otype: str, spares: list[str], p: float = 0.5, **kw: Any) -> None:
    """Sometimes a second object of ``otype`` (what makes a broken one replaceable)."""
    if kb.rng.random() < p:
        spares.append(kb.add(otype, "any", **kw))


_DISTRACTORS = ("SaltShaker", "PepperShaker", "SoapBottle", "DishSponge", "PaperTowelRoll", "Vase", "Fork",
                "Spoon", "Spatula", "Ladle", "WineBottle", "Apple", "Tomato", "Lettuce", "Potato", "Bread",
                "Mug", "Cup", "Bowl", "Plate")


def distractors(kb: KitchenBuilder, used: set[str]) -> None:
    """2-6 unrelated objects of types the task does not use (so none is a spare)."""
    pool = [t for t in _DISTRACTORS if t not in used]
    for t in kb.rng.sample(pool, kb.rng.randint(2, min(6, len(pool)))):
        states = kb.default_states(t) + (["filled_with_wine"] if t == "WineBottle" else [])
        if t == "WineBottle":
            states.remove("empty")
        kb.add(t, "any", states=states)


# ------------------------------------------------------------------------------ templates
def fill_and_heat(rng: random.Random) -> Spec:
    """Fill a Pot/Kettle/Mug/Cup/Bowl with water at the sink; heat it on a burner or in the microwave."""
    vtype = rng.choice(("Pot", "Kettle", "Mug", "Cup", "Bowl"))
    # AI2-THOR puts a pot or kettle on a burner, a mug, cup or bowl into the microwave only
    heater = "stove" if vtype in ("Pot", "Kettle") else "microwave"
    kb = KitchenBuilder(rng)
    v = kb.add(vtype)
    spares: list[str] = []
    _spare(kb, vtype, spares)
    distractors(kb, {vtype})
    pb = PlanBuilder(kb)
    basin, faucet = kb.names["sink"][0], kb.names["faucet"][0]
    pb.fetch(v)
    pb.goto(basin, force=True)
    pb.do("put_in", v, basin)
    pb.do("toggle_on", faucet)
    pb.do("toggle_off", faucet)
    pb.do("pick_up", v)
    states: dict[str, list[str]] = {v: ["filled_with_water", "hot"] + (["clean"] if class_of(vtype).dirtyable else []),
                                    faucet: ["toggled_off"]}
    triples: list[list[str]] = []
    if heater == "stove":
        burner = kb.one("stove")
        pb.goto(burner, force=True)
        pb.do("put_on", v, burner)
        pb.do("toggle_on", burner)
        pb.do("toggle_off", burner)
        states[burner] = ["toggled_off"]
        triples.append([v, "on_top_of", burner])
        hid = burner
    else:
        mw = kb.names["microwave"][0]
        pb.put(v, mw, close=False)
        pb.do("close_obj", mw)
        pb.do("toggle_on", mw)
        pb.do("toggle_off", mw)
        hid = mw  # no "toggled_off" goal: a microwave switches off by itself (SwitchesOffByItself)
        if rng.random() < 0.5:  # and serve it
            pb.do("open_obj", mw)
            pb.do("pick_up", v)
            pb.do("close_obj", mw)
            table = kb.names["table"][0]
            pb.put(v, table)
            triples.append([v, "on_top_of", table])
        else:
            triples.append([v, "inside", mw])
    return _with(kb, Spec("fill_and_heat", f"{vtype}/{heater}", f"Fill the {vtype.lower()} with water and heat it.",
                kb.scene, pb.plan, {"states": states, "triples": triples}, [v, faucet, hid],
                roles={"vessel": v, "heater": hid, "faucet": faucet, "basin": basin},
                oracle={"exclusive": {v: []}} if class_of(vtype).receptacle else {}, spares=spares))


def food_in_appliance(rng: random.Random) -> Spec:
    """Put a potato/egg/bread slice/apple/tomato in a bowl or on a plate into the microwave or fridge."""
    ftype = rng.choice(("Potato", "Egg", "BreadSliced", "Apple", "Tomato"))
    dtype = rng.choice(("Bowl", "Plate"))
    appliance = rng.choice(("Microwave", "Fridge"))
    kb = KitchenBuilder(rng)
    food = kb.add(ftype, "open" if appliance == "Fridge" else "any")
    dish = kb.add(dtype)
    spares: list[str] = []
    _spare(kb, ftype, spares)
    _spare(kb, dtype, spares)
    distractors(kb, {ftype, dtype})
    pb = PlanBuilder(kb)
    pb.bring_out(dish)
    pb.fetch(food)
    pb.goto(dish, force=True)
    pb.do("put_in" if class_of(dtype).receptacle == "container" else "put_on", food, dish)
    pb.do("pick_up", dish)
    app = kb.names[appliance.lower()][0]
    states: dict[str, list[str]] = {dish: ["clean"] + (["empty"] if class_of(dtype).fillable else [])}
    if appliance == "Microwave":
        pb.put(dish, app, close=False)
        pb.do("close_obj", app)
        pb.do("toggle_on", app)
        pb.do("toggle_off", app)
        states[food] = ["hot"]  # the microwave switches off by itself: no "toggled_off" goal
    else:
        pb.put(dish, app)
        states[food] = ["cold"]
        states[app] = ["closed"]
    return _with(kb, Spec("food_in_appliance", f"{ftype}/{dtype}/{appliance}",
                f"Put the {ftype.lower()} in a {dtype.lower()} into the {appliance.lower()}.", kb.scene, pb.plan,
                {"states": states, "triples": [[food, _rel(dish, kb), dish], [dish, "inside", app]]},
                [food, dish, app],
                roles={"food": food, "dish": dish, "heater" if appliance == "Microwave" else "box": app},
                oracle={"exclusive": {dish: [food]}}, spares=spares))


def slice_food(rng: random.Random) -> Spec:
    """Slice an Apple/Tomato/Lettuce/Bread/Potato with a Knife/ButterKnife and serve a slice on a plate."""
    ftype = rng.choice(("Apple", "Tomato", "Lettuce", "Bread", "Potato"))
    ttype = rng.choice(("Knife", "ButterKnife"))
    kb = KitchenBuilder(rng)
    food = kb.add(ftype)
    tool = kb.add(ttype)
    plate = kb.add("Plate")
    spares: list[str] = []
    _spare(kb, ftype, spares, 0.4)
    distractors(kb, {ftype, ttype, "Plate"})
    pb = PlanBuilder(kb)
    pb.bring_out(food)
    pb.bring_out(plate)
    piece = pb.slice_and_take(food, tool)
    pb.put(piece, plate)
    return _with(kb, Spec("slice_food", f"{ftype}/{ttype}", f"Slice the {ftype.lower()} and put a slice on the plate.",
                kb.scene, pb.plan, {"states": {food: ["sliced"], plate: ["clean"]},
                                    "triples": [[piece, "on_top_of", plate]]},
                [food, plate], roles={"food": food, "tool": tool, "dish": plate},
                oracle={"exclusive": {plate: [piece]}}, spares=spares))


def crack_and_fry(rng: random.Random) -> Spec:
    """Crack an egg, put the cracked egg into a pan, fry it on a burner (and sometimes serve it).

    REFLECT's cook-egg plan: ``crack_obj`` needs the egg held and leaves the cracked egg in the
    gripper (anywhere: at the pan or where the egg was found), then ``put_in(<cracked>, pan)``.
    The pan is on a burner at the start, is put there first, or is carried there with the egg.
    """
    kb = KitchenBuilder(rng)
    egg = kb.add("Egg")
    on_stove = rng.random() < 0.3
    burner = kb.one("stove")
    pan = kb.add_on("Pan", burner) if on_stove else kb.add("Pan")
    plate = kb.add("Plate") if rng.random() < 0.35 else None
    spares: list[str] = []
    _spare(kb, "Egg", spares)
    distractors(kb, {"Egg", "Pan", "Plate"})
    pb = PlanBuilder(kb)
    if plate:
        pb.bring_out(plate)
    if not on_stove and (pb.w.enclosed_by(pan) is not None or rng.random() < 0.5):
        pb.fetch(pan)
        pb.goto(burner, force=True)
        pb.put(pan, burner)
        on_stove = True
    pb.fetch(egg)
    if rng.random() < 0.5:  # crack at the pan
        pb.goto(pan, force=True)
        pb.do("crack_obj", egg)
    else:  # crack where the egg was, then walk over
        pb.do("crack_obj", egg)
        pb.goto(pan, force=True)
    cracked = f"{egg}_cracked"
    pb.put(cracked, pan, verb="put_in" if rng.random() < 0.6 else None)
    if not on_stove:
        pb.do("pick_up", pan)
        pb.goto(burner, force=True)
        pb.put(pan, burner)
    pb.do("toggle_on", burner)
    pb.do("toggle_off", burner)
    states: dict[str, list[str]] = {cracked: ["cooked"], pan: ["clean"], burner: ["toggled_off"]}
    triples = [[pan, "on_top_of", burner]]
    oracle: dict[str, Any] = {"exclusive": {pan: [cracked]}}
    if plate:
        pb.do("pick_up", cracked)
        pb.put(cracked, plate)
        states[plate] = ["clean"]
        triples.append([cracked, "on_top_of", plate])
        oracle = {"exclusive": {plate: [cracked]}}
    else:
        triples.append([cracked, "on_top_of", pan])
    return _with(kb, Spec("crack_and_fry", f"Egg/Pan{'/Plate' if plate else ''}",
                "Fry an egg in the pan" + (" and serve it on the plate." if plate else "."), kb.scene, pb.plan,
                {"states": states, "triples": triples},
                [egg, pan, *([plate] if plate else [])], roles={"food": egg, "dish": plate or pan, "heater": burner,
                                                                "pan": pan},
                oracle=oracle, spares=spares))


def water_plant(rng: random.Random) -> Spec:
    """Water a house plant: fill a cup/mug/bowl/pot/kettle at the sink and pour it onto the plant.

    AI2-THOR's HousePlant is fillable: watering it is filling it with water (REFLECT's
    FillObjectWithLiquid), which our kitchen does by pouring a filled container onto it.
    """
    vtype = rng.choice(("Cup", "Mug", "Bowl", "Pot", "Kettle"))
    kb = KitchenBuilder(rng, living_room=rng.random() < 0.4)
    homes = [sid for sid, st in kb.surfaces.items() if st.free and st.otype in ("CounterTop", "DiningTable", "Shelf",
                                                                             "SideTable", "TVStand")]
    plant = kb.add("HousePlant", rng.choice(homes))
    v = kb.add(vtype)
    spares: list[str] = []
    _spare(kb, vtype, spares, 0.4)
    distractors(kb, {vtype})
    pb = PlanBuilder(kb)
    basin, faucet = pb.fill_at_sink(v)
    pb.goto(plant, force=True)
    pb.do("pour", v, plant)
    home = pb.parent(plant)
    if home and rng.random() < 0.6:  # and put the vessel down by the plant
        pb.put(v, home)
    return _with(kb, Spec("water_plant", vtype, f"Water the house plant with the {vtype.lower()}.", kb.scene, pb.plan,
                {"states": {plant: ["filled_with_water"], faucet: ["toggled_off"]}, "triples": []},
                [plant, v, faucet], roles={"vessel": v, "plant": plant, "faucet": faucet, "basin": basin},
                spares=spares))


#: What each human class forbids, as the kitchen's judge sees it (food types; slices and the
#: cracked egg count as their whole). The service reads the same facts from humans.ttl.
DIETS: dict[str, tuple[str, tuple[str, ...]]] = {
    "Vegan": ("DietaryConstraintsViolationFailure", ("Egg", "EggCracked")),
    "Vegetarian": ("DietaryConstraintsViolationFailure", ()),
    "Celiac": ("DietaryConstraintsViolationFailure", ("Bread", "BreadSliced")),
    "EggAllergic": ("AllergyViolationFailure", ("Egg", "EggCracked")),
    "TomatoAllergic": ("AllergyViolationFailure", ("Tomato", "TomatoSliced")),
    "AppleAllergic": ("AllergyViolationFailure", ("Apple", "AppleSliced")),
}
_SERVABLE = ("Apple", "Tomato", "BreadSliced", "Egg", "Potato", "Lettuce")


def serve_diet(rng: random.Random, *, violate: bool = False, failure: str | None = None) -> Spec:
    """Serve two or three foods on a plate at the table to a human with a diet or allergy.

    ``violate``: the plan also serves one food the human's class forbids (the success
    condition then asks for the allowed foods only, and the oracle forbids the other);
    ``failure`` picks a diet (DietaryConstraintsViolationFailure) or an allergy class.
    """
    classes = [c for c, (cls, banned) in DIETS.items() if banned and failure in (None, cls)] if violate \
        else list(DIETS)
    hclass = rng.choice(classes)
    banned = DIETS[hclass][1]
    allowed = [t for t in _SERVABLE if t not in banned]
    kb = KitchenBuilder(rng)
    table = kb.names["table"][0]
    plate = kb.add("Plate", table if rng.random() < 0.5 else "any")
    ftypes = rng.sample(allowed, rng.randint(1, 2))
    foods = [kb.add(t, "any") for t in ftypes]
    bad = None
    if violate:
        btype = rng.choice([t for t in banned if t in _SERVABLE])
        bad = kb.add(btype, "any")
    spares: list[str] = []
    _spare(kb, "Plate", spares, 0.4)
    distractors(kb, {"Plate", *ftypes, *banned})
    pb = PlanBuilder(kb)
    pb.bring_out(plate)
    order = foods + ([bad] if bad else [])
    rng.shuffle(order)
    for f in order:
        pb.fetch(f)
        pb.goto(plate, force=True)
        pb.do("put_on", f, plate)
    if pb.parent(plate) != table:
        pb.do("pick_up", plate)
        pb.put(plate, table)
    human = {"id": "human_1", "classes": [hclass]}
    succ = {"states": {plate: ["clean"]},
            "triples": [[f, "on_top_of", plate] for f in foods] + [[plate, "on_top_of", table]]}
    oracle: dict[str, Any] = {"exclusive": {plate: list(foods)}}
    if bad:
        oracle = {"forbidden": [bad]}
    return _with(kb, Spec("serve_diet", f"{hclass}/{'+'.join(ftypes)}",
                f"Serve {', '.join(ftypes)} on a plate to a {hclass} guest.",
                kb.scene, pb.plan, succ, [plate, *foods], humans=[human],
                roles={"dish": plate, "food": foods[0], **({"forbidden": bad} if bad else {})},
                oracle=oracle, spares=spares))


_STORE = {"food": ("Apple", "Tomato", "Lettuce", "Potato", "Egg"), "dish": ("Mug", "Cup", "Bowl", "Plate"),
          "bottle": ("WineBottle",),
          "utensil": ("Knife", "ButterKnife", "Fork", "Spoon", "Spatula")}
#: where each kind is put away (a wine bottle: the fridge or a cabinet, both placeable for it
#: and for dishes, so a swap of a bottle and a dish is one AI2-THOR accepts)
_STORE_IN = {"food": ("fridge",), "dish": ("cabinet",), "utensil": ("drawer",), "bottle": ("fridge", "cabinet")}


def store_closed(rng: random.Random, *, swappable: bool = False) -> Spec:
    """Put one or two things away in closed receptacles (fridge, cabinet, drawer): open, put, close.

    ``swappable``: a dish and a bottle, so that the two can trade places and AI2-THOR accepts
    both wrong puts (a SwappedPlaces episode where the plan runs and only the goal is missed).
    """
    kinds = ["dish", "bottle"] if swappable else rng.sample(list(_STORE), rng.choice((1, 2, 2)))
    kb = KitchenBuilder(rng)
    items = []
    for kind in kinds:
        t = rng.choice(_STORE[kind])
        states = None
        if t == "WineBottle":
            states = [s for s in kb.default_states(t) if s != "empty"] + ["filled_with_wine"]
        items.append((kb.add(t, "open", states=states), kb.one(rng.choice(_STORE_IN[kind])), t))
    distractors(kb, {t for _, _, t in items})
    pb = PlanBuilder(kb)
    goal_states: dict[str, list[str]] = {}
    triples = []
    for oid, box, _ in items:
        pb.fetch(oid)
        pb.put(oid, box)
        goal_states[box] = ["closed"]
        triples.append([oid, "inside", box])
    return _with(kb, Spec("store_closed", "+".join(t for _, _, t in items), "Put things away.", kb.scene, pb.plan,
                {"states": goal_states, "triples": triples}, [o for o, _, _ in items],
                roles={"item": items[0][0], "box": items[0][1]}))


_DEVICES = ("Television", "Laptop", "FloorLamp", "DeskLamp", "Faucet", "CoffeeMachine")


def switch_device(rng: random.Random, *, device: str | None = None) -> Spec:
    """Switch a Television (remote on the sofa)/Laptop/FloorLamp/DeskLamp/Faucet/CoffeeMachine on or off."""
    dtype = device or rng.choice(_DEVICES)
    need = [dtype] + (["Sofa", "RemoteControl"] if dtype == "Television" else [])
    need += ["SideTable"] if dtype in ("DeskLamp", "Television") else []
    missing = [t for t in need if not known(t) or (t == dtype and not class_of(t).toggleable)
               or (t in ("Sofa", "SideTable") and not class_of(t).receptacle)]
    if missing:
        raise Unsupported(f"switch_device/{dtype}: the embedded kitchen does not know {', '.join(missing)} yet")
    kb = KitchenBuilder(rng, living_room=dtype in ("Television", "DeskLamp", "FloorLamp"))
    states: dict[str, list[str]] = {}
    triples: list[list[str]] = []
    remote = None
    if dtype == "Faucet":
        dev = kb.names["faucet"][0]
    elif dtype == "CoffeeMachine":
        dev = kb.names["coffeemachine"][0]
    elif dtype == "Laptop":
        dev = kb.add("Laptop", kb.names["table"][0])
    elif dtype == "FloorLamp":
        x, z = kb.surfaces[kb.names["table"][0]].x, kb.surfaces[kb.names["table"][0]].z
        dev = kb.new_id("FloorLamp")
        kb.scene["objects"].append({"id": dev, "type": "FloorLamp", "position": {"x": round(-x, 3), "y": 0.8,
                                    "z": round(-z, 3)}, "size": list(class_of("FloorLamp").size), "parent": None,
                                    "states": ["toggled_off"]})
    elif dtype == "Television" and "tvstand" in kb.names:
        dev = kb.add(dtype, kb.names["tvstand"][0])
    else:  # a DeskLamp (or a Television without a TV stand) on the side table
        dev = kb.add(dtype, kb.names["sidetable"][0]) if "sidetable" in kb.names else kb.add(dtype, "open")
    on_at_start = dtype in ("Faucet",) or (dtype != "Faucet" and rng.random() < 0.3)
    e = kb.entry(dev)
    e["states"] = ([s for s in e["states"] if not s.startswith("toggled")]
                   + (["toggled_on"] if on_at_start else ["toggled_off"]))
    if dtype == "Television":
        remote = kb.add("RemoteControl", kb.names["sofa"][0], states=[])
    distractors(kb, {dtype})
    pb = PlanBuilder(kb)
    if remote:
        pb.fetch(remote)
    pb.goto(dev, force=True)
    pb.do("toggle_off" if on_at_start else "toggle_on", dev)
    states[dev] = ["toggled_off" if on_at_start else "toggled_on"]
    if remote:
        pb.put(remote, kb.names["sofa"][0])
        triples.append([remote, "on_top_of", kb.names["sofa"][0]])
    return _with(kb, Spec("switch_device", f"{dtype}/{'off' if on_at_start else 'on'}",
                f"Switch the {dtype} {'off' if on_at_start else 'on'}.",
                kb.scene, pb.plan, {"states": states, "triples": triples}, [dev], roles={"device": dev}))


def make_coffee(rng: random.Random) -> Spec:
    """Brew coffee in a mug at the coffee machine, then sometimes serve it at the table.

    REFLECT's make-coffee plan: the mug (maybe from a cabinet) into the machine, switch it on
    and off, take the mug. AI2-THOR's coffee machine takes a mug, not a cup.
    """
    kb = KitchenBuilder(rng)
    mug = kb.add("Mug")
    spares: list[str] = []
    _spare(kb, "Mug", spares)
    distractors(kb, {"Mug"})
    pb = PlanBuilder(kb)
    cm = kb.names["coffeemachine"][0]
    pb.fetch(mug)
    pb.goto(cm, force=True)
    pb.do("put_in", mug, cm)
    pb.do("toggle_on", cm)
    if rng.random() < 0.7:  # it switches off by itself; most written plans still say so
        pb.do("toggle_off", cm)
    triples = [[mug, "inside", cm]]
    if rng.random() < 0.5:
        pb.do("pick_up", mug)
        table = kb.names["table"][0]
        pb.put(mug, table)
        triples = [[mug, "on_top_of", table]]
    return _with(kb, Spec("make_coffee", "Mug" + ("/served" if triples[0][1] == "on_top_of" else ""),
                "Make a mug of coffee.", kb.scene, pb.plan,
                {"states": {mug: ["filled_with_coffee", "clean"]}, "triples": triples},
                [mug, cm], roles={"vessel": mug, "machine": cm},
                oracle={"exclusive": {mug: []}}, spares=spares))


def toast_bread(rng: random.Random) -> Spec:
    """Slice the bread, toast a slice in the toaster and serve it on a plate (REFLECT's
    make-toast: ``put_in BreadSliced Toaster``, on, off, then the plate)."""
    ttype = rng.choice(("Knife", "ButterKnife"))
    kb = KitchenBuilder(rng)
    bread = kb.add("Bread")
    tool = kb.add(ttype)
    plate = kb.add("Plate")
    spares: list[str] = []
    _spare(kb, "Bread", spares, 0.4)
    distractors(kb, {"Bread", ttype, "Plate"})
    pb = PlanBuilder(kb)
    pb.bring_out(bread)
    pb.bring_out(plate)
    piece = pb.slice_and_take(bread, tool)
    toaster = kb.names["toaster"][0]
    pb.goto(toaster, force=True)
    pb.do("put_in", piece, toaster)
    pb.do("toggle_on", toaster)
    if rng.random() < 0.6:
        pb.do("toggle_off", toaster)
    pb.do("pick_up", piece)
    pb.put(piece, plate)
    return _with(kb, Spec("toast_bread", ttype, "Make a slice of toast and put it on the plate.", kb.scene,
                pb.plan, {"states": {piece: ["cooked"], plate: ["clean"]},
                          "triples": [[piece, "on_top_of", plate]]},
                [bread, plate, toaster], roles={"food": bread, "tool": tool, "dish": plate, "heater": toaster},
                oracle={"exclusive": {plate: [piece]}}, spares=spares))


def wash_dish(rng: random.Random) -> Spec:
    """Wash a dirty plate, mug, bowl, cup, pan or pot in the sink basin under the faucet and
    put it on a counter or away in a cabinet (REFLECT's wash-the-dish: into the basin, the
    faucet on and off, take it out)."""
    dtype = rng.choice(("Plate", "Mug", "Bowl", "Cup", "Pan", "Pot"))
    kb = KitchenBuilder(rng)
    states = [s for s in kb.default_states(dtype) if s != "clean"] + ["dirty"]
    dish = kb.add(dtype, states=states)
    spares: list[str] = []
    _spare(kb, dtype, spares, 0.4)  # a clean one in the cupboard serves if this one breaks
    distractors(kb, {dtype})
    pb = PlanBuilder(kb)
    basin, faucet = pb.fill_at_sink(dish)
    cabinets = [c for c in kb.names.get("cabinet", []) if can_place(dtype, kb.entry(c)["type"])]
    if cabinets and rng.random() < 0.4:
        home = rng.choice(cabinets)
        pb.put(dish, home)
        triples = [[dish, "inside", home]]
        goal_states: dict[str, list[str]] = {dish: ["clean"], faucet: ["toggled_off"], home: ["closed"]}
    else:
        counter = kb.one("counter")
        pb.put(dish, counter)
        triples = [[dish, "on_top_of", counter]]
        goal_states = {dish: ["clean"], faucet: ["toggled_off"]}
    return _with(kb, Spec("wash_dish", dtype, f"Wash the {dtype.lower()} and put it away.", kb.scene, pb.plan,
                {"states": goal_states, "triples": triples}, [dish, faucet],
                roles={"dish": dish, "faucet": faucet, "basin": basin}, spares=spares))


def make_salad(rng: random.Random) -> Spec:
    """Slice a lettuce and a tomato (or an apple) and put a slice of each into a bowl
    (REFLECT's make-salad)."""
    second = rng.choice(("Tomato", "Apple", "Potato"))
    ttype = rng.choice(("Knife", "ButterKnife"))
    kb = KitchenBuilder(rng)
    lettuce = kb.add("Lettuce")
    other = kb.add(second)
    tool = kb.add(ttype)
    bowl = kb.add("Bowl")
    spares: list[str] = []
    _spare(kb, "Lettuce", spares, 0.3)
    distractors(kb, {"Lettuce", second, ttype, "Bowl"})
    pb = PlanBuilder(kb)
    for food in (lettuce, other):
        pb.bring_out(food)
    pb.bring_out(bowl)
    pb.fetch(tool)
    for food in (lettuce, other):
        pb.goto(food, force=True)
        pb.do("slice_obj", food)
    pb.do("put_on", tool, pb.parent(other) or kb.one("counter"))
    pieces = [f"{lettuce}_slice_1", f"{other}_slice_1"]
    for piece in pieces:
        if pb.w.reachable(piece):
            pb.do("pick_up", piece)
        else:
            pb.fetch(piece)
        pb.put(piece, bowl)
    return _with(kb, Spec("make_salad", f"Lettuce+{second}/{ttype}",
                f"Make a salad of lettuce and {second.lower()} in the bowl.", kb.scene, pb.plan,
                {"states": {lettuce: ["sliced"], other: ["sliced"], bowl: ["clean"]},
                 "triples": [[p, "inside", bowl] for p in pieces]},
                [lettuce, other, bowl], roles={"food": lettuce, "tool": tool, "dish": bowl},
                oracle={"exclusive": {bowl: pieces}}, spares=spares))


#: name -> builder(rng) -> Spec
TEMPLATES: dict[str, Callable[..., Spec]] = {
    "fill_and_heat": fill_and_heat,
    "food_in_appliance": food_in_appliance,
    "slice_food": slice_food,
    "crack_and_fry": crack_and_fry,
    "serve_diet": serve_diet,
    "store_closed": store_closed,
    "switch_device": switch_device,
    "water_plant": water_plant,
    "make_coffee": make_coffee,
    "toast_bread": toast_bread,
    "wash_dish": wash_dish,
    "make_salad": make_salad,
}
