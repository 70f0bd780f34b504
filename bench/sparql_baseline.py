"""The paper's own detection engine, rebuilt as a baseline: OntoThor in OwlReady2 + SPARQL rules.

Why this exists: the paper (section 4.1, "Failure detection") stores the ontology and every
observation in OwlReady2 and applies its failure rules as SPARQL queries after each observation.
RECOVER replaces that with SWI-Prolog; to claim the replacement is faster *and* says the same
thing we need the paper's engine next to ours, on the same episodes, in the same process.
The paper's code was never published, so this is our reading of it:

* **Ontology.** OntoThor is loaded from ``ontology_ttl/*.ttl`` (rdflib parses the Turtle and
  hands OwlReady2 RDF/XML, which it reads); without the TTL a small built-in subset is used.
  Physical properties are class-level facts (``ot:Mug ot:hasProperty ot:Fillable``), reached by
  the rules through ``?o a/rdfs:subClassOf* ?k . ?k ot:hasProperty ot:P`` and cancelled by
  ``ot:lacksProperty`` — the ontology does the classification work, as in the paper.
* **Events as in the paper's figure 2.** Observation events alternate with action events. An
  action event has ``ot:hasAction`` (an individual of the OntoThor action class named by
  ``ot:actionName``, with its arguments ``d:arg1``/``d:arg2``), ``ot:hasPreconditions`` (the
  observation event before) and ``ot:hasPostconditions`` (the one after); an observation event
  ``ot:hasTriple`` reified triples (``ot:hasSubject``/``ot:hasPredicate``/``ot:hasObject``).
  Object states are triples too (predicate ``d:hasState``), and so is the robot's location
  (``robot at X``): the Prolog world keeps it as session state, set by every navigation the
  executor did not report failed (``world.pl``), and here the store does the same and writes it
  into each observation — otherwise a rule would need "the latest navigation before this
  event", which SPARQL can only say with an aggregate over the whole history.
* **The next planned action** is stored with each action event (``d:hasNextAction``): the
  Prolog rules look ahead along the remaining plan (``failure_rules.pl``, "projection rules")
  and report a failure as soon as it is knowable; the SPARQL rules can look one step ahead,
  and the detection benchmark gives Prolog the same one-step plan so both answer the same
  question.

**Rules** (mirroring ``prolog/failure_rules.pl`` and ``prolog/action_model.pl`` for five
classes; the numbers are the clause groups there):

* *event rules* — about the action just executed, over its pre/postconditions:
  DroppingObjFailure (the paper's rule: something held before, nothing after, the action not an
  ``ot:ObjectMovementAction``; we add "the held object is still perceived", since a cracked egg
  is used up, not dropped), and EnclosedObjectFailure / OccupiedPutFailure /
  MissingNavigationFailure when the executed action's first unmet precondition was an enclosed
  object, an occupied single-slot receptacle or an unreachable target and its effect is
  missing (or the executor reported failure) without a drop;
* *look-ahead rules* — about the next planned action in the newest observation, only when no
  event rule fired (as in Prolog): EnclosedObjectFailure, OccupiedPutFailure,
  MissingNavigationFailure (preconditions met up to that one), and DirtyObjFailure (all
  preconditions met, but OntoThor's quality conditions forbid it: food into a dirty dish, coffee
  into a dirty mug, pouring into a dirty container, cracking an egg into a dirty pan, serving
  dirty food).

Each rule runs in two **forms**: ``whole`` — as the paper describes, the rule over the whole
ontology after each observation (every event of the history is re-derived; the newest one's
classes are the verdict), and ``newest`` — the same rule bound to the newest event (its
individuals passed as parameters of a prepared query), the fairest SPARQL can do online.
Queries are prepared once per detector, so what is timed is execution, not parsing.

Limits of OwlReady2 0.51's SPARQL engine shape the text (found while writing this, each
reproducible with a three-triple ontology):

* ``FILTER NOT EXISTS { A UNION B }`` is translated as ``NOT (A AND B)``: negated alternatives
  are written as one ``FILTER NOT EXISTS`` each (De Morgan);
* a variable shared by two ``FILTER NOT EXISTS`` blocks is joined between them (SQLite then
  fails with "no such column"): every block gets its own variables;
* a property path (``a/rdfs:subClassOf*``) inside a UNION branch crashes the translator, and so
  does a branch made of a FILTER alone: class tests sit outside the UNIONs, or the rule is split
  into one rule per case (DirtyObjFailure has nine);
* each UNION becomes a separately computed SQL table, uncorrelated with the rest of the query:
  over the whole history those tables are large and get joined without an index, which is why
  the newest-bound form binds the event *and* its action, observations and next action as
  parameters (a FILTER on ``?e`` alone measured 51 s per step at 100 events; bound, ~50 ms).

The quadstore's SQLite statistics are refreshed (``ANALYZE``) each time the history doubles;
without them the planner picks join orders that scan the whole history (see
``refresh_statistics``). Transitive support chains (an egg in a bowl in a fridge) cannot be followed through reified
triples with a property path, so they are unrolled to depth 3, which covers every kitchen
scene (Prolog follows up to 6). ``ot:lacksProperty`` is applied only where it can matter
(Crackable: a cracked egg cannot be cracked again): with it everywhere, SQLite builds an
automatic index over the whole store on every query.
"""

from __future__ import annotations

import io
import itertools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import owlready2 as owl

__all__ = [
    "FIVE_CLASSES",
    "RULES",
    "RecordedEpisode",
    "RecordedStep",
    "Rule",
    "SparqlDetector",
]

OT = "http://recover.dev/ontothor#"
DATA = "http://recover.dev/bench/data#"
RDFS = "http://www.w3.org/2000/01/rdf-schema#"

FIVE_CLASSES: tuple[str, ...] = (
    "DroppingObjFailure",
    "EnclosedObjectFailure",
    "OccupiedPutFailure",
    "DirtyObjFailure",
    "MissingNavigationFailure",
)

Form = Literal["whole", "newest"]
FORMS: tuple[Form, ...] = ("whole", "newest")

SPATIAL_RELATIONS: tuple[str, ...] = (
    "inside", "on_top_of", "above", "under", "left_of", "right_of", "near", "blocking",
)
STATES: tuple[str, ...] = (
    "open", "closed", "toggled_on", "toggled_off", "dirty", "clean", "broken", "sliced", "cooked",
    "filled_with_water", "filled_with_coffee", "filled_with_wine", "empty", "hot", "cold",
)

ROOT = Path(__file__).resolve().parent.parent


# --------------------------------------------------------------------------------------------
# Recorded episodes (the input shared by every engine of the detection benchmark)


@dataclass(frozen=True)
class RecordedStep:
    """One executed action, what the robot perceived after it, and the plan's next action."""

    action: Mapping[str, Any]  # {"name": "pick_up", "args": ["mug_1"]}
    observation: Mapping[str, Any]  # {"objects": [...], "triples": [...]}
    sound: str | None = None
    action_success: bool | None = None
    next_action: Mapping[str, Any] | None = None


@dataclass(frozen=True)
class RecordedEpisode:
    """An initial observation and the steps after it; replayable into any detector."""

    name: str
    initial: Mapping[str, Any]
    steps: tuple[RecordedStep, ...]
    labels: Mapping[int, frozenset[str]] = field(default_factory=dict)  # step -> expected classes


# --------------------------------------------------------------------------------------------
# The ontology: OntoThor from the TTL when present, else a built-in subset

# Built-in fallback (used only without ontology_ttl/): the kitchen classes the rules read.
_BUILTIN_CLASSES: dict[str, tuple[str, ...]] = {
    "Fridge": ("Receptacle", "Openable", "ColdSource"),
    "Microwave": ("Receptacle", "Openable", "Toggleable", "HeatSource", "SingleSlot"),
    "Cabinet": ("Receptacle", "Openable"),
    "Drawer": ("Receptacle", "Openable"),
    "CoffeeMachine": ("Receptacle", "Toggleable", "CoffeeSource", "SingleSlot"),
    "Toaster": ("Receptacle", "Toggleable", "HeatSource", "SingleSlot"),
    "StoveBurner": ("Receptacle", "Toggleable", "HeatSource", "SingleSlot"),
    "CounterTop": ("Receptacle",),
    "DiningTable": ("Receptacle",),
    "SinkBasin": ("Receptacle",),
    "Sink": ("Receptacle",),
    "Faucet": ("Toggleable", "WaterSource"),
    "GarbageCan": ("Receptacle",),
    "Floor": ("Receptacle",),
    "Mug": ("Pickupable", "Receptacle", "Fillable", "Dirtyable", "Breakable"),
    "Cup": ("Pickupable", "Receptacle", "Fillable", "Dirtyable", "Breakable"),
    "Bowl": ("Pickupable", "Receptacle", "Fillable", "Dirtyable", "Breakable"),
    "Plate": ("Pickupable", "Receptacle", "Dirtyable", "Breakable"),
    "Pot": ("Pickupable", "Receptacle", "Fillable", "Dirtyable"),
    "Pan": ("Pickupable", "Receptacle", "Dirtyable"),
    "Knife": ("Pickupable", "SlicingTool"),
    "Egg": ("Pickupable", "Crackable", "Breakable", "Food", "Dirtyable"),
    "Bread": ("Pickupable", "Sliceable", "Food", "Dirtyable"),
    "Tomato": ("Pickupable", "Sliceable", "Food", "Dirtyable"),
    "Apple": ("Pickupable", "Sliceable", "Food", "Dirtyable"),
}

# Action name -> (OntoThor class, category) as in ontology_ttl/core.ttl.
_BUILTIN_ACTIONS: dict[str, tuple[str, str]] = {
    "navigate_to_obj": ("NavigateToObj", "NonInteractiveAction"),
    "pick_up": ("PickUp", "ObjectMovementAction"),
    "put_in": ("PutIn", "ObjectMovementAction"),
    "put_on": ("PutOn", "ObjectMovementAction"),
    "open_obj": ("OpenObj", "ActionWithoutHeldObject"),
    "close_obj": ("CloseObj", "ActionWithoutHeldObject"),
    "toggle_on": ("ToggleOn", "ActionWithoutHeldObject"),
    "toggle_off": ("ToggleOff", "ActionWithoutHeldObject"),
    "slice_obj": ("SliceObj", "ActionWithHeldObject"),
    "crack_obj": ("CrackObj", "ActionWithHeldObject"),
    "pour": ("Pour", "ActionWithHeldObject"),
}

# Which argument an action must be able to reach (action_model.pl reach_target/2); stored in
# the TBox as a class-level fact (d:reachArgument) so the rules read it from the ontology.
REACH_ARG: dict[str, int] = {
    "pick_up": 1, "put_in": 2, "put_on": 2, "open_obj": 1, "close_obj": 1,
    "toggle_on": 1, "toggle_off": 1, "slice_obj": 1, "pour": 2,
}


def _ttl_as_rdfxml(ttl_dir: Path) -> bytes | None:
    """OntoThor's Turtle as RDF/XML for OwlReady2 (which does not read Turtle); None if absent."""
    files = sorted(ttl_dir.glob("*.ttl")) if ttl_dir.is_dir() else []
    if not files:
        return None
    import rdflib

    g = rdflib.Graph()
    for f in files:
        g.parse(f, format="turtle")
    return g.serialize(format="xml").encode("utf-8")


# --------------------------------------------------------------------------------------------
# The rules, in SPARQL


@dataclass(frozen=True)
class Rule:
    """One SPARQL rule: the class it infers, whether it is an event or look-ahead rule, its text.

    ``text`` contains ``{E}`` where the newest-bound form inserts its filter on ``?e``, and
    ``<{act:NAME}>`` placeholders for the action classes the ontology names ``NAME``.
    """

    cls: str
    kind: Literal["event", "lookahead"]
    text: str


# Alternatives are written as markers ⟪a‖b‖c⟫ (never nested, never inside a FILTER) and
# rendered as SPARQL UNIONs; the markers keep the rule builders readable.
_ALT = re.compile(r"⟪([^⟪⟫]*)⟫")


def _alts(alternatives: Sequence[str]) -> str:
    return "⟪" + "‖".join(alternatives) + "⟫ "


def union_text(text: str) -> str:
    """The rule with its alternatives as SPARQL UNIONs."""
    return _ALT.sub(lambda m: " UNION ".join(f"{{ {a} }}" for a in m.group(1).split("‖")), text)


class _P:
    """Fresh variables and graph patterns over reified scene-graph triples."""

    def __init__(self) -> None:
        self.n = 0

    def v(self, base: str) -> str:
        self.n += 1
        return f"?{base}{self.n}"

    def tri(self, obs: str, s: str, p: str, o: str) -> str:
        t = self.v("t")
        return f"{obs} ot:hasTriple {t} . {t} ot:hasSubject {s} ; ot:hasPredicate {p} ; ot:hasObject {o} . "

    def held(self, obs: str, o: str) -> str:
        pat = self.tri(obs, o, "d:inside", "d:robot_gripper")
        return pat + (f"FILTER({o} != d:nothing) " if o.startswith("?") else "")

    def empty(self, obs: str) -> str:
        return self.tri(obs, "d:nothing", "d:inside", "d:robot_gripper")

    def state(self, obs: str, o: str, st: str) -> str:
        return self.tri(obs, o, "d:hasState", f"d:state_{st}")

    def known(self, obs: str, o: str) -> str:
        return f"{obs} d:perceives {o} . "

    def prop(self, o: str, p: str, *, lacks: bool = False) -> str:
        """``o`` has physical property ``p`` by its class (inherited down rdfs:subClassOf).

        ``lacks=True`` also honours ``ot:lacksProperty`` (a slice is not Sliceable again), as
        prolog/ontology.pl does; it is off by default because, of the properties the five rules
        read, only Crackable is ever cancelled (EggCracked), and the check costs an automatic
        SQLite index over the whole store per query.
        """
        k = self.v("k")
        pat = f"{o} a/rdfs:subClassOf* {k} . {k} ot:hasProperty ot:{p} . "
        if lacks:
            lk = self.v("lk")
            pat += f"FILTER NOT EXISTS {{ {o} a/rdfs:subClassOf* {lk} . {lk} ot:lacksProperty ot:{p} . }} "
        return pat

    def support(self, obs: str, o: str, r: str) -> str:
        """``o`` stands inside or on top of ``r`` (scene_state.pl support/3)."""
        p = self.v("sp")
        return self.tri(obs, o, p, r) + f"FILTER({p} = d:inside || {p} = d:on_top_of) "

    def reach_alternatives(self, obs: str, o: str) -> list[str]:
        """The ways ``o`` is reachable (scene_state.pl reachable/2), one pattern each."""
        # Each alternative gets its own variables: OwlReady2 wrongly joins a variable shared by
        # two FILTER NOT EXISTS blocks.
        alts = [self.held(obs, o), self.tri(obs, "d:robot", "d:at", o)]
        x = self.v("x")
        alts.append(self.tri(obs, "d:robot", "d:at", x) + self.support(obs, o, x))
        x, m1 = self.v("x"), self.v("m")
        alts.append(self.tri(obs, "d:robot", "d:at", x) + self.support(obs, o, m1) + self.support(obs, m1, x))
        x, m2, m3 = self.v("x"), self.v("m"), self.v("m")
        alts.append(
            self.tri(obs, "d:robot", "d:at", x) + self.support(obs, o, m2) + self.support(obs, m2, m3)
            + self.support(obs, m3, x)
        )
        x = self.v("x")
        alts.append(self.tri(obs, "d:robot", "d:at", x) + self.support(obs, x, o))
        x = self.v("x")
        alts.append(self.tri(obs, "d:robot", "d:at", x) + self.tri(obs, o, "d:near", x))
        x = self.v("x")
        alts.append(self.tri(obs, "d:robot", "d:at", x) + self.tri(obs, x, "d:near", o))
        return alts

    def reachable(self, obs: str, o: str) -> str:
        return _alts(self.reach_alternatives(obs, o))

    def not_reachable(self, obs: str, o: str) -> str:
        # One FILTER NOT EXISTS per alternative: OwlReady2 mistranslates NOT EXISTS { A UNION B }.
        return "".join(f"FILTER NOT EXISTS {{ {a} }} " for a in self.reach_alternatives(obs, o))

    def enclosed(self, obs: str, o: str) -> str:
        """``o`` is (transitively) inside a closed openable receptacle (enclosing_closed/3).

        The alternatives only bind the receptacle; its property and state are checked after the
        UNION, because OwlReady2 cannot translate a property path inside a UNION branch.
        """
        r = self.v("r")
        alts = []
        for depth in range(3):
            pat, cur = "", o
            for _ in range(depth):
                nxt = self.v("m")
                pat += self.support(obs, cur, nxt)
                cur = nxt
            alts.append(pat + self.tri(obs, cur, "d:inside", r))
        return (
            _alts(alts)
            + self.prop(r, "Openable") + self.state(obs, r, "closed")
        )

    def contents(self, obs: str, c: str, r: str) -> str:
        """``c`` stands in/on ``r`` or in/on something in/on it (contents/3, two levels)."""
        m = self.v("m")
        return _alts([self.support(obs, c, r), self.support(obs, c, m) + self.support(obs, m, r)])


def _head(form_slot: bool = True) -> str:
    return (
        "?e a ot:ActionEvent ; ot:hasAction ?a ; ot:hasPreconditions ?pre ; ot:hasPostconditions ?post . "
        + ("{E} " if form_slot else "")
    )


def _is_put(var: str) -> str:
    return _alts([f"{var} a <{{act:put_in}}> . ", f"{var} a <{{act:put_on}}> . "])


def _effect_missing_or_reported(p: _P, target_var: str, kinds: Sequence[str] | None = None) -> str:
    """The executed action's primary effect is missing after it, or the executor said it failed.

    ``primary_effect_missing/4`` of action_model.pl, per action class; ``kinds`` limits it to
    the action names a rule can apply to (pour and crack, whose effects the five rules never
    need, are left to the executor's report).
    """
    t = target_var
    o = p.v("o")
    branches = {
        "pick_up": f"?a a <{{act:pick_up}}> ; d:arg1 {o} . FILTER NOT EXISTS {{ {p.held('?post', o)} }} ",
        "put_in": (f"?a a <{{act:put_in}}> ; d:arg1 {o} ; d:arg2 {t} . "
                   f"FILTER NOT EXISTS {{ {p.support('?post', o, t)} }} "),
        "put_on": (f"?a a <{{act:put_on}}> ; d:arg1 {o} ; d:arg2 {t} . "
                   f"FILTER NOT EXISTS {{ {p.support('?post', o, t)} }} "),
    }
    for name, st in (("open_obj", "open"), ("close_obj", "closed"), ("toggle_on", "toggled_on"),
                     ("toggle_off", "toggled_off"), ("slice_obj", "sliced")):
        branches[name] = f"?a a <{{act:{name}}}> ; d:arg1 {o} . FILTER NOT EXISTS {{ {p.state('?post', o, st)} }} "
    chosen = [b for k, b in branches.items() if kinds is None or k in kinds]
    return _alts(["?e d:reportedSuccess false . ", *chosen])


def _not_dropped(p: _P) -> str:
    h = p.v("h")
    return f"FILTER NOT EXISTS {{ {p.held('?pre', h)}{p.empty('?post')} }} "


def _build_rules() -> list[Rule]:
    rules: list[Rule] = []
    sel = "SELECT DISTINCT ?e WHERE { "

    # -- DroppingObjFailure: the paper's rule (section 3.1).
    p = _P()
    rules.append(Rule("DroppingObjFailure", "event", sel + _head() + (
        "FILTER NOT EXISTS { ?a a/rdfs:subClassOf* ot:ObjectMovementAction . } "
        "?pre ot:hasTriple ?t1 . ?t1 ot:hasSubject ?held ; ot:hasPredicate d:inside ; ot:hasObject ?rg . "
        "?rg a ot:RobotGripper . FILTER NOT EXISTS { ?held a ot:Nothing . } "
        "?post ot:hasTriple ?t2 . ?t2 ot:hasSubject ?none ; ot:hasPredicate d:inside ; ot:hasObject ?rg . "
        "?none a ot:Nothing . "
        "?post d:perceives ?held . "
    ) + "}"))

    # -- EnclosedObjectFailure, event form: pick_up(O) failed, its first unmet precondition
    #    being "O is inside a closed receptacle" (reachable, gripper empty, pickupable before).
    p = _P()
    rules.append(Rule("EnclosedObjectFailure", "event", sel + _head() + (
        "?a a <{act:pick_up}> ; d:arg1 ?o . "
        + p.known("?pre", "?o") + p.reachable("?pre", "?o") + p.empty("?pre") + p.prop("?o", "Pickupable")
        + p.enclosed("?pre", "?o") + _effect_missing_or_reported(p, "?tgt", ["pick_up"])
    ) + "}"))

    # -- OccupiedPutFailure, event form: put(O, R) failed because the single-slot R held another.
    p = _P()
    rules.append(Rule("OccupiedPutFailure", "event", sel + _head() + _is_put("?a") + (
        "?a d:arg1 ?o ; d:arg2 ?r . "
        + p.known("?pre", "?o") + p.known("?pre", "?r") + p.reachable("?pre", "?r") + p.held("?pre", "?o")
        + p.prop("?r", "Receptacle") + p.prop("?r", "SingleSlot") + p.support("?pre", "?occ", "?r")
        + "FILTER(?occ != ?o) " + _effect_missing_or_reported(p, "?r", ["put_in", "put_on"]) + _not_dropped(p)
    ) + "}"))

    # -- MissingNavigationFailure, event form: the action's target was out of reach. One rule
    #    per reach argument (the ontology says which argument an action must reach).
    for k in (1, 2):
        p = _P()
        rules.append(Rule("MissingNavigationFailure", "event", sel + _head() + (
            f"?a a ?ac . ?ac d:reachArgument {k} . ?a d:arg1 ?o1 ; d:arg{k} ?t . "
            + p.known("?pre", "?o1") + p.known("?pre", "?t") + p.not_reachable("?pre", "?t")
            + _effect_missing_or_reported(p, "?t") + _not_dropped(p)
        ) + "}"))

    la = "?e a ot:ActionEvent ; ot:hasPostconditions ?post ; d:hasNextAction ?n . {E} "

    # -- EnclosedObjectFailure, look-ahead: the next pick_up's object is enclosed.
    p = _P()
    rules.append(Rule("EnclosedObjectFailure", "lookahead", sel + la + (
        "?n a <{act:pick_up}> ; d:arg1 ?o . "
        + p.known("?post", "?o") + p.reachable("?post", "?o") + p.empty("?post") + p.prop("?o", "Pickupable")
        + p.enclosed("?post", "?o")
    ) + "}"))

    # -- OccupiedPutFailure, look-ahead: the next put's single-slot receptacle is taken.
    p = _P()
    rules.append(Rule("OccupiedPutFailure", "lookahead", sel + la + _is_put("?n") + (
        "?n d:arg1 ?o ; d:arg2 ?r . "
        + p.known("?post", "?o") + p.known("?post", "?r") + p.reachable("?post", "?r") + p.held("?post", "?o")
        + p.prop("?r", "Receptacle") + p.prop("?r", "SingleSlot") + p.support("?post", "?occ", "?r")
        + "FILTER(?occ != ?o) "
    ) + "}"))

    # -- MissingNavigationFailure, look-ahead: the next action's target is out of reach.
    for k in (1, 2):
        p = _P()
        rules.append(Rule("MissingNavigationFailure", "lookahead", sel + la + (
            f"?n a ?ac . ?ac d:reachArgument {k} . ?n d:arg1 ?o1 ; d:arg{k} ?t . "
            + p.known("?post", "?o1") + p.known("?post", "?t") + p.not_reachable("?post", "?t")
        ) + "}"))

    # -- DirtyObjFailure, look-ahead: the next action can run but OntoThor's quality conditions
    #    forbid it (action_model.pl quality_violation/4, the dirty cases).
    p = _P()
    occ = p.v("occ")
    put_ok = (
        "?n d:arg1 ?o ; d:arg2 ?r . " + p.known("?post", "?o") + p.known("?post", "?r")
        + p.reachable("?post", "?r") + p.held("?post", "?o") + p.prop("?r", "Receptacle")
        + f"FILTER NOT EXISTS {{ {p.prop('?r', 'SingleSlot', lacks=False)}"
        + f"{p.support('?post', occ, '?r')}FILTER({occ} != ?o) }} "
    )
    put_in_open = f"FILTER NOT EXISTS {{ {p.state('?post', '?r', 'closed')} }} "
    dirty_container = p.prop("?o", "Food") + p.prop("?r", "Dirtyable") + p.state("?post", "?r", "dirty")
    dirty_food = p.prop("?o", "Food") + p.state("?post", "?o", "dirty")  # + a serving place
    put_in_branch = "?n a <{act:put_in}> . " + put_ok + put_in_open
    put_on_branch = "?n a <{act:put_on}> . " + put_ok
    toggle_branch = (
        "?n a <{act:toggle_on}> ; d:arg1 ?m . " + p.known("?post", "?m") + p.reachable("?post", "?m")
        + p.prop("?m", "Toggleable") + f"FILTER NOT EXISTS {{ {p.state('?post', '?m', 'toggled_on')} }} "
        + f"FILTER NOT EXISTS {{ {p.prop('?m', 'Openable', lacks=False)}"
        + f"{p.prop('?m', 'HeatSource', lacks=False)}{p.state('?post', '?m', 'open')} }} "
        + p.prop("?m", "CoffeeSource") + p.contents("?post", "?c", "?m") + p.prop("?c", "Fillable")
        + p.state("?post", "?c", "dirty")
    )
    liquid = p.v("lq")
    pour_branch = (
        "?n a <{act:pour}> ; d:arg1 ?o ; d:arg2 ?tg . " + p.known("?post", "?o") + p.known("?post", "?tg")
        + p.reachable("?post", "?tg") + p.held("?post", "?o")
        + p.tri("?post", "?o", "d:hasState", liquid)
        + f"FILTER({liquid} = d:state_filled_with_water || {liquid} = d:state_filled_with_coffee"
        + f" || {liquid} = d:state_filled_with_wine) "
        + p.prop("?tg", "Fillable")
        + "FILTER NOT EXISTS { ?tg a/rdfs:subClassOf* ot:SinkBasin . } "
        + "FILTER NOT EXISTS { ?tg a/rdfs:subClassOf* ot:Sink . } "
        + p.state("?post", "?tg", "dirty")
    )
    at = p.v("at")
    crack_branch = (
        "?n a <{act:crack_obj}> ; d:arg1 ?o . " + p.known("?post", "?o") + p.held("?post", "?o")
        + p.prop("?o", "Crackable", lacks=True) + p.tri("?post", "d:robot", "d:at", at) + p.prop(at, "Receptacle")
        + p.state("?post", at, "dirty")
    )
    # One rule per case: OwlReady2 cannot translate property paths inside UNION branches.
    for body in (
        put_in_branch + dirty_container, put_on_branch + dirty_container,
        put_in_branch + dirty_food + p.prop("?r", "Dirtyable"),
        put_on_branch + dirty_food + p.prop("?r", "Dirtyable"),
        put_in_branch + dirty_food + p.prop("?r", "HeatSource"),
        put_on_branch + dirty_food + p.prop("?r", "HeatSource"),
        toggle_branch, pour_branch, crack_branch,
    ):
        rules.append(Rule("DirtyObjFailure", "lookahead", sel + la + body + "}"))
    return rules


RULES: tuple[Rule, ...] = tuple(_build_rules())
PREFIXES = f"PREFIX ot: <{OT}>\nPREFIX d: <{DATA}>\nPREFIX rdfs: <{RDFS}>\n"


# --------------------------------------------------------------------------------------------
# The detector


class SparqlDetector:
    """One OwlReady2 world holding OntoThor and one episode's events, plus the prepared rules.

    ``step()`` is what the benchmark times: store the action event and its observation (the
    paper's "the observation is stored in the ontology"), then apply the rules in one form.
    Both forms are prepared on the same store, so they are measured on identical data.
    """

    def __init__(self, *, ttl_dir: Path | None = None, classes: Iterable[str] | None = None) -> None:
        self.world = owl.World()
        self.onto = self.world.get_ontology(OT)
        self.data = self.world.get_ontology(DATA)
        self._objects: dict[str, Any] = {}
        self._states: dict[str, Any] = {}
        self._predicates: dict[str, Any] = {}
        self._ttl_loaded = self._load_ontology(ttl_dir if ttl_dir is not None else ROOT / "ontology_ttl")
        self._declare_vocabulary()
        self._seq = itertools.count(1)
        self._latest_obs: Any = None
        self._robot_at: str | None = None
        self.newest: Any = None
        self.events = 0
        wanted = set(classes) if classes is not None else set(FIVE_CLASSES)
        self.rules = [r for r in RULES if r.cls in wanted]
        self._queries: dict[Form, list[tuple[Rule, list[Any]]]] = {
            form: [(r, self._prepare(r, form)) for r in self.rules] for form in FORMS
        }

    # ---------------------------------------------------------------- ontology

    @property
    def uses_ttl(self) -> bool:
        """True when the classes came from ontology_ttl/ rather than the built-in subset."""
        return self._ttl_loaded

    def _load_ontology(self, ttl_dir: Path) -> bool:
        xml = _ttl_as_rdfxml(ttl_dir)
        if xml is None:
            return False
        self.world.get_ontology(OT).load(fileobj=io.BytesIO(xml))
        return True

    def _cls(self, name: str, parent: Any, ns: Any = None) -> Any:
        ns = ns or self.onto
        existing = self.world[ns.base_iri + name]
        if isinstance(existing, owl.ThingClass):
            return existing
        with ns:
            return owl.types.new_class(name, (parent,))

    def _prop(self, name: str, kind: type, ns: Any = None) -> Any:
        ns = ns or self.onto
        existing = self.world[ns.base_iri + name]
        if existing is not None:
            return existing
        with ns:
            return owl.types.new_class(name, (kind,))

    def _declare_vocabulary(self) -> None:
        """The event vocabulary of the paper, added where the ontology lacks it."""
        thing = owl.Thing
        c = self._cls
        self.ActionEvent = c("ActionEvent", c("Event", thing))
        self.ObservationEvent = c("ObservationEvent", c("Event", thing))
        self.Triple = c("Triple", thing)
        self.Action = c("Action", thing)
        self.PhysicalObject = c("PhysicalObject", thing)
        self.Nothing = c("Nothing", thing)
        self.RobotGripper = c("RobotGripper", self.PhysicalObject)
        self.Robot = c("Robot", c("Agent", thing))
        self.State = c("State", thing)
        self.SpatialRelation = c("SpatialRelation", thing)
        self.Sound = c("Sound", thing)
        op, dp, ap = owl.ObjectProperty, owl.DataProperty, owl.AnnotationProperty
        self._props = {
            name: self._prop(name, op)
            for name in ("hasAction", "hasPreconditions", "hasPostconditions", "hasTriple", "hasSubject",
                         "hasPredicate", "hasObject", "hasSound")
        }
        self.has_property = self._prop("hasProperty", ap)
        self._prop("lacksProperty", ap)
        for name in ("arg1", "arg2", "hasNextAction", "perceives"):
            self._prop(name, op, self.data)
        for name in ("reportedSuccess", "hasIndex"):
            self._prop(name, dp, self.data)
        reach_arg = self._prop("reachArgument", ap, self.data)
        # Action classes: the ontology's ot:actionName when it has them, else built in.
        self.action_classes: dict[str, Any] = {}
        if self._ttl_loaded:
            for cls, name in self.world.sparql(f"SELECT ?c ?n WHERE {{ ?c <{OT}actionName> ?n }}"):
                self.action_classes[str(name)] = cls
        for name, (cls_name, category) in _BUILTIN_ACTIONS.items():
            if name not in self.action_classes:
                self.action_classes[name] = c(cls_name, c(category, self.Action))
        for name, k in REACH_ARG.items():
            self.onto._add_data_triple_spod(
                self.action_classes[name].storid, reach_arg.storid, *owl.to_literal(k)
            )
        if not self._ttl_loaded:
            props: dict[str, Any] = {}
            pp = c("PhysicalProperty", thing)
            for cname, ps in _BUILTIN_CLASSES.items():
                k = c(cname, self.PhysicalObject)
                for pname in ps:
                    if pname not in props:
                        with self.onto:
                            props[pname] = pp(pname)
                    self.onto._add_obj_triple_spo(k.storid, self.has_property.storid, props[pname].storid)
            c("SinkBasin", self.PhysicalObject)
            c("Sink", self.PhysicalObject)
        with self.data:
            self.nothing = self.Nothing("nothing")
            self.gripper = self.RobotGripper("robot_gripper")
            self.robot = self.Robot("robot")
        # The vocabulary the rules name must exist before the queries are prepared.
        for rel in SPATIAL_RELATIONS + ("hasState", "at"):
            self._predicate(rel)
        for st in STATES:
            self._state(st)

    # In the newest-bound form the event and what it links to (its action, pre- and
    # postconditions, next action) are parameters: OwlReady2 turns each UNION into a separately
    # computed SQL table, so a FILTER on ?e alone would still evaluate every UNION over the whole
    # history (measured: 51 s per step at 100 events; bound like this, flat at ~50 ms).
    _BOUND = ("?e", "?pre", "?post", "?a", "?n")

    def _bound_vars(self, rule: Rule) -> tuple[str, ...]:
        return tuple(v for v in self._BOUND if re.search(re.escape(v) + r"(?![A-Za-z0-9_])", rule.text))

    def _texts(self, rule: Rule, form: Form) -> list[str]:
        """The prepared SPARQL of one rule in one form (a list, for rules split in variants)."""
        text = union_text(rule.text.replace("{E}", ""))
        if form == "newest":
            _, body = text.split(" WHERE ", 1)
            for k, var in enumerate(self._bound_vars(rule), start=1):
                body = re.sub(re.escape(var) + r"(?![A-Za-z0-9_])", f"??{k}", body)
            text = "SELECT DISTINCT ?bound WHERE " + body.replace("{ ", "{ BIND(1 AS ?bound) ", 1)
        for name, cls in self.action_classes.items():
            text = text.replace(f"{{act:{name}}}", cls.iri)
        return [PREFIXES + text]

    def _prepare(self, rule: Rule, form: Form) -> list[Any]:
        return [self.world.prepare_sparql(t, error_on_undefined_entities=False) for t in self._texts(rule, form)]

    def _params(self, rule: Rule) -> tuple[Any, ...] | None:
        """The newest event's individuals for the rule's bound variables (None: not applicable)."""
        ev = self.newest
        values = {
            "?e": ev,
            "?pre": ev.hasPreconditions[0] if ev.hasPreconditions else None,
            "?post": ev.hasPostconditions[0],
            "?a": ev.hasAction[0],
            "?n": ev.hasNextAction[0] if ev.hasNextAction else None,
        }
        out = tuple(values[v] for v in self._bound_vars(rule))
        return None if any(x is None for x in out) else out

    def sparql_text(self, cls: str, form: Form = "newest") -> list[str]:
        """The SPARQL text of the rules for ``cls`` as prepared (for the README and reviewers)."""
        return [t for r in self.rules if r.cls == cls for t in self._texts(r, form)]

    # ---------------------------------------------------------------- storing

    def _object(self, oid: str, cls_name: str | None = None) -> Any:
        """The individual for an object id, typed by its class the first time it is seen."""
        ind = self._objects.get(oid)
        if ind is None:
            if oid == "nothing":
                ind = self.nothing
            elif oid == "robot_gripper":
                ind = self.gripper
            else:
                cls = self.world[OT + cls_name] if cls_name else None
                if not isinstance(cls, owl.ThingClass):
                    cls = self.PhysicalObject
                with self.data:
                    ind = cls(_safe_name("o", oid, len(self._objects)))
            self._objects[oid] = ind
        return ind

    def _predicate(self, name: str) -> Any:
        ind = self._predicates.get(name)
        if ind is None:
            local = name if name.isidentifier() else _safe_name("rel", name, len(self._predicates))
            with self.data:
                ind = self.SpatialRelation(local)
            self._predicates[name] = ind
        return ind

    def _state(self, name: str) -> Any:
        ind = self._states.get(name)
        if ind is None:
            local = "state_" + name if name.isidentifier() else _safe_name("state", name, len(self._states))
            with self.data:
                ind = self.State(local)
            self._states[name] = ind
        return ind

    def _observation(self, observation: Mapping[str, Any]) -> Any:
        """Store one observation event: its perceived objects and reified triples."""
        n = next(self._seq)
        with self.data:
            obs = self.ObservationEvent(f"obs{n}")
        objects = list(observation.get("objects", ()) or ())
        classes = {str(o["id"]): o.get("class") for o in objects}
        obs.perceives = [self._object(oid, cname) for oid, cname in classes.items()]
        # Triples are written straight into the quadstore (the same RDF as creating Triple
        # individuals through the Python API, five times faster): storing is part of what is
        # timed, and the baseline should not pay for OwlReady2's object layer.
        graph = self.data
        add_spo = graph._add_obj_triple_raw_spo
        abbreviate = self.world._abbreviate
        sid = {k: v.storid for k, v in self._props.items()}
        triple_cls, obs_id = self.Triple.storid, obs.storid
        base = f"{DATA}t{n}_"
        counter = itertools.count()

        def add(s: Any, p: Any, o: Any) -> None:
            t = abbreviate(f"{base}{next(counter)}")
            add_spo(t, owl.rdf_type, triple_cls)
            add_spo(obs_id, sid["hasTriple"], t)
            add_spo(t, sid["hasSubject"], s.storid)
            add_spo(t, sid["hasPredicate"], p.storid)
            add_spo(t, sid["hasObject"], o.storid)

        gripper_edge = False
        for s, p, o in observation.get("triples", ()) or ():
            if str(o) == "robot_gripper" and str(p) == "inside":
                gripper_edge = True
            add(self._object(str(s), classes.get(str(s))), self._predicate(str(p)),
                self._object(str(o), classes.get(str(o))))
        if not gripper_edge:  # the service infers an empty gripper (DESIGN.md §4)
            add(self.nothing, self._predicate("inside"), self.gripper)
        has_state = self._predicate("hasState")
        for o in objects:
            for st in o.get("states", ()) or ():
                add(self._object(str(o["id"])), has_state, self._state(str(st)))
        if self._robot_at is not None:
            add(self.robot, self._predicate("at"), self._object(self._robot_at))
        return obs

    def observe(self, observation: Mapping[str, Any]) -> None:
        """Store an observation with no action (the initial one)."""
        self._latest_obs = self._observation(observation)

    def _action(self, action: Mapping[str, Any], local: str) -> Any:
        name = str(action["name"])
        with self.data:
            a = self.action_classes.get(name, self.Action)(local)
        args = [str(x) for x in action.get("args", ())]
        if args:
            a.arg1 = [self._object(args[0])]
        if len(args) > 1:
            a.arg2 = [self._object(args[1])]
        return a

    def store(
        self,
        action: Mapping[str, Any],
        observation: Mapping[str, Any],
        *,
        sound: str | None = None,
        action_success: bool | None = None,
        next_action: Mapping[str, Any] | None = None,
    ) -> Any:
        """Store an action event with its pre/postconditions; returns the event individual."""
        args = [str(x) for x in action.get("args", ())]
        if action["name"] == "navigate_to_obj" and args and action_success is not False:
            self._robot_at = args[0]  # as world.pl record_action/6
        idx = next(self._seq)
        with self.data:
            ev = self.ActionEvent(f"e{idx}")
        ev.hasAction = [self._action(action, f"a{idx}")]
        ev.hasIndex = [idx]
        if action_success is not None:
            ev.reportedSuccess = [bool(action_success)]
        if sound:
            with self.data:
                ev.hasSound = [self.Sound(_safe_name("snd", sound, idx))]
        if next_action is not None:
            ev.hasNextAction = [self._action(next_action, f"n{idx}")]
        if self._latest_obs is not None:
            ev.hasPreconditions = [self._latest_obs]
        post = self._observation(observation)
        ev.hasPostconditions = [post]
        self._latest_obs = post
        self.newest = ev
        self.events += 1
        if self.events >= 8 and self.events & (self.events - 1) == 0:
            self.refresh_statistics()
        return ev

    def refresh_statistics(self) -> None:
        """``ANALYZE`` the quadstore, as any SQLite deployment does when a table has grown.

        Without statistics SQLite often starts a rule's join from a constant such as
        ``d:robot`` or ``d:nothing`` — matching one triple per observation of the whole
        history — instead of from the bound event; measured at 3,000 events, ANALYZE cut the
        newest-bound look-ahead rules from 76 ms to 5 ms and the whole-ontology rules at 20
        events from ~1.5 s to 0.2 s. It runs each time the history doubles (inside the timed
        step that triggers it).
        """
        self.world.graph.db.execute("ANALYZE")

    # ---------------------------------------------------------------- detection

    def detect(self, form: Form = "newest", *, only: Iterable[str] | None = None) -> set[str]:
        """Apply the rules; the failure classes inferred for the newest event.

        ``whole``: every rule over all events, the newest one's answers kept afterwards (the
        paper's way). ``newest``: the queries themselves are bound to the newest event. In both,
        look-ahead rules count only when no event rule fired (as in failure_rules.pl).
        ``only`` restricts the rules applied to some classes (the benchmark times the paper's
        drop rule alone).
        """
        if self.newest is None:
            return set()
        found: dict[str, set[str]] = {"event": set(), "lookahead": set()}
        ev = self.newest
        wanted = set(only) if only is not None else None
        for rule, queries in self._queries[form]:
            if wanted is not None and rule.cls not in wanted:
                continue
            if form == "newest":
                params = self._params(rule)
                if params is not None and any(True for _ in queries[0].execute(params)):
                    found[rule.kind].add(rule.cls)
            else:
                for q in queries:
                    if any(row[0] is ev for row in q.execute()):
                        found[rule.kind].add(rule.cls)
                        break
        return found["event"] or found["lookahead"]

    def detect_history(self) -> dict[str, set[str]]:
        """Every event of the history with the classes the rules derive for it (diagnostics)."""
        per: dict[str, dict[str, set[str]]] = {}
        for rule, queries in self._queries["whole"]:
            for q in queries:
                for row in q.execute():
                    per.setdefault(row[0].name, {"event": set(), "lookahead": set()})[rule.kind].add(rule.cls)
        return {e: v["event"] or v["lookahead"] for e, v in per.items()}

    def step(
        self,
        step: RecordedStep,
        *,
        form: Form = "newest",
        only: Iterable[str] | None = None,
    ) -> set[str]:
        """Store one step and detect: the unit of work the benchmark times."""
        self.store(step.action, step.observation, sound=step.sound, action_success=step.action_success,
                   next_action=step.next_action)
        return self.detect(form, only=only)

    def replay(self, episode: RecordedEpisode, *, form: Form = "newest") -> list[set[str]]:
        """Run a recorded episode; the classes found at each step (list index = step - 1).

        A detector can replay several episodes one after the other: each starts from its own
        initial observation with the robot nowhere; earlier episodes stay in the store (the
        whole-ontology form re-derives them too, as the paper's would) but never in a verdict.
        """
        self._robot_at = None
        self.observe(episode.initial)
        return [self.step(s, form=form) for s in episode.steps]


def _safe_name(prefix: str, raw: str, n: int) -> str:
    """An IRI-safe local name for an opaque client id (ids may hold any character)."""
    cleaned = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in raw)
    return f"{prefix}{n}_{cleaned}"[:120]
