"""One vocabulary: the action, state and relation names and the reserved ids, read once.

The names live in OntoThor (``ot:actionName`` with ``ot:arity`` and ``ot:argumentRoles``,
``ot:stateName``, ``ot:relationName``) and nowhere else. Two ways to read them, one object:

* :meth:`Vocabulary.from_kb` — what the service uses: the knowledge base's ``vocabulary``
  query (``prolog/recover.pl``), which derives the names from the compiled ontology the
  engine loaded (OntoThor plus a lab's extra Turtle files), plus the object, human and sound
  classes validation needs. Read once at start-up and handed to validation, action parsing,
  scene-graph parsing and LLM grounding.
* :func:`install_vocabulary` makes the service's vocabulary the process's: a process holds
  one Prolog engine with one ontology, so every parse in it (the service's own plan
  rewriting, the recovery orchestrator, explanations) accepts what the KB accepts, a lab's
  actions included, without each caller passing it along. :func:`current_vocabulary` is it.
* :func:`ontology_vocabulary` — for pure helpers that run before (or without) a knowledge
  base, e.g. ``recover.actions.parse_action`` in a client: the same names read straight from
  a compiled ontology file (``prolog/generated/ontothor.pl`` by default; it is plain
  ``ot(Subject, Predicate, Object).`` facts, so no Prolog is needed to read it).

The reserved ids (``nothing``, ``robot_gripper``, ``none``) are part of the contract, not of
the ontology's classes; the knowledge base owns them (``reserved_id/1``) and returns them,
and :data:`RESERVED_IDS` here is checked against it by ``tests/test_vocabulary_contract.py``.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["ActionSpec", "Vocabulary", "ontology_vocabulary", "read_compiled",
           "install_vocabulary", "current_vocabulary",
           "GRIPPER", "NOTHING", "NONE", "SPECIAL_IDS", "RESERVED_IDS"]

#: The robot's gripper: ``[X, inside, robot_gripper]`` says the robot holds X.
GRIPPER = "robot_gripper"
#: The placeholder of an empty gripper: ``[nothing, inside, robot_gripper]``.
NOTHING = "nothing"
#: The knowledge base's own "no object" inside its rules.
NONE = "none"
#: Ids the contract gives a meaning without a class (DESIGN.md §4).
SPECIAL_IDS = frozenset({NOTHING, GRIPPER})
#: Ids refused as object ids and action arguments (the KB's ``reserved_id/1``).
RESERVED_IDS = SPECIAL_IDS | {NONE}
#: State groups whose states add up instead of excluding each other: an object can be
#: broken, sliced and cooked at once. In every other OntoThor group (openness, toggle,
#: cleanliness, fill, temperature, and a lab's own) any two states contradict each other.
ACCUMULATING_STATE_GROUPS = frozenset({"TransformationState"})


@dataclass(frozen=True, slots=True)
class ActionSpec:
    """One action of the vocabulary: its name and the role of each argument, in order."""

    name: str
    roles: tuple[str, ...]

    @property
    def arity(self) -> int:
        return len(self.roles)


@dataclass(frozen=True)
class Vocabulary:
    """The accepted names. Empty ``classes``/``sounds``/``humans`` mean "not known here"
    (a vocabulary read from a file has no KB to ask) and accept any name."""

    actions: tuple[ActionSpec, ...]
    relations: frozenset[str]
    states: frozenset[str]
    reserved_ids: frozenset[str] = RESERVED_IDS
    classes: frozenset[str] = field(default_factory=frozenset)
    sounds: frozenset[str] = field(default_factory=frozenset)
    humans: frozenset[str] = field(default_factory=frozenset)
    #: Classes the ontology says cannot be picked up (no ``Pickupable`` property): one of
    #: them in the gripper is an impossible scene. Empty when unknown.
    not_pickupable: frozenset[str] = field(default_factory=frozenset)
    #: State group (``OpennessState``, ...) → its states, from the ontology.
    state_groups: Mapping[str, frozenset[str]] = field(default_factory=dict)

    @functools.cached_property
    def exclusive_states(self) -> tuple[frozenset[str], ...]:
        """The groups of states no object can report two of (open and closed, ...)."""
        return tuple(states for group, states in sorted(self.state_groups.items())
                     if group not in ACCUMULATING_STATE_GROUPS and len(states) > 1)

    @functools.cached_property
    def action_roles(self) -> dict[str, tuple[str, ...]]:
        """Action name → argument roles, in the vocabulary's order."""
        return {a.name: a.roles for a in self.actions}

    @property
    def action_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.actions)

    @classmethod
    def from_kb(cls, vocabulary: Mapping[str, Any]) -> Vocabulary:
        """Build from ``kb.vocabulary()``: exactly the keys ``recover.pl`` returns
        (``actions`` with ``name``/``arity``/``roles``, ``relations``, ``states``,
        ``state_groups``, ``reserved_ids``, ``object_classes``, ``human_classes``,
        ``sounds``, ``not_pickupable``)."""
        # by name, as the file loader has them (one order wherever a list is shown)
        actions = tuple(sorted((_action_spec(a) for a in vocabulary["actions"]),
                               key=lambda a: a.name))
        return cls(
            actions=actions,
            relations=frozenset(map(str, vocabulary["relations"])),
            states=frozenset(map(str, vocabulary["states"])),
            reserved_ids=frozenset(map(str, vocabulary["reserved_ids"])),
            classes=frozenset(map(str, vocabulary["object_classes"])),
            sounds=frozenset(map(str, vocabulary["sounds"])),
            humans=frozenset(map(str, vocabulary["human_classes"])),
            not_pickupable=frozenset(map(str, vocabulary["not_pickupable"])),
            state_groups={str(g["group"]): frozenset(map(str, g["states"]))
                          for g in vocabulary["state_groups"]},
        )


def _action_spec(entry: Mapping[str, Any]) -> ActionSpec:
    name, arity = str(entry["name"]), int(entry["arity"])
    roles = tuple(str(r) for r in entry.get("roles") or ())
    if len(roles) != arity:  # an action the ontology gives no roles: say "object" for each
        roles = ("object",) * arity
    return ActionSpec(name, roles)


# ------------------------------------------------------------------ the compiled ontology
_FACT = re.compile(
    r"^ot\((?P<s>'(?:[^'\\]|\\.)*'|[a-z][A-Za-z0-9_]*), "
    r"(?P<p>actionName|arity|argumentRoles|stateName|relationName|type), "
    r"(?P<o>\"(?:[^\"\\]|\\.)*\"|'(?:[^'\\]|\\.)*'|[a-z][A-Za-z0-9_]*|-?\d+)\)\.$",
    re.MULTILINE)


def _unquote(text: str) -> str:
    if text[:1] in "'\"":
        return text[1:-1].replace("\\'", "'").replace('\\"', '"').replace("\\\\", "\\")
    return text


def read_compiled(path: Path) -> Vocabulary:
    """The action, state and relation names of one compiled ontology file.

    Actions of arity 0 (``observe``: the action of an observation event) are not actions a
    plan may name, so they are left out, as the knowledge base's ``action_name/2`` does.
    """
    by_subject: dict[str, dict[str, str]] = {}
    types: dict[str, set[str]] = {}
    for m in _FACT.finditer(path.read_text(encoding="utf-8")):
        subject, value = _unquote(m["s"]), _unquote(m["o"])
        if m["p"] == "type":
            types.setdefault(subject, set()).add(value)
        else:
            by_subject.setdefault(subject, {})[m["p"]] = value
    actions, states, relations = [], set(), set()
    groups: dict[str, set[str]] = {}
    for subject, props in by_subject.items():
        if "stateName" in props:
            states.add(props["stateName"])
            # its group: the class it is an individual of (OntoThor's are all below ot:State)
            for group in types.get(subject, ()):
                if group != "State" and ":" not in group:
                    groups.setdefault(group, set()).add(props["stateName"])
        if "relationName" in props:
            relations.add(props["relationName"])
        if "actionName" in props and int(props.get("arity", "0")) > 0:
            arity = int(props["arity"])
            roles = tuple(props.get("argumentRoles", "").split())
            actions.append(ActionSpec(props["actionName"],
                                      roles if len(roles) == arity else ("object",) * arity))
    actions.sort(key=lambda a: a.name)
    return Vocabulary(actions=tuple(actions), relations=frozenset(relations),
                      states=frozenset(states),
                      state_groups={g: frozenset(s) for g, s in groups.items()})


def _default_compiled() -> Path:
    from recover.bridge import PROLOG_DIR

    return Path(PROLOG_DIR) / "generated" / "ontothor.pl"


@functools.lru_cache(maxsize=8)
def ontology_vocabulary(path: Path | None = None) -> Vocabulary:
    """The vocabulary of the compiled ontology file ``path`` (OntoThor's by default), read
    once per process and file."""
    return read_compiled(path or _default_compiled())


_installed: Vocabulary | None = None


def install_vocabulary(vocabulary: Vocabulary) -> Vocabulary:
    """Make ``vocabulary`` (the knowledge base's, read at start-up) the one
    :func:`current_vocabulary` returns in this process; returns it."""
    global _installed
    _installed = vocabulary
    return vocabulary


def current_vocabulary() -> Vocabulary:
    """The vocabulary in force: the service's once it started, else the compiled OntoThor's."""
    return _installed if _installed is not None else ontology_vocabulary()

