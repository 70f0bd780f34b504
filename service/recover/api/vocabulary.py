"""``GET /v1/ontology/actions``, ``/states`` and ``/relations``: the vocabulary in words.

A robot developer who writes a plan or an observation needs to know which names the
service accepts and what they mean. The *names* are the service's one
:class:`~recover.vocabulary.Vocabulary`, read from the knowledge base at start-up: exactly
what the validator accepts, DESIGN.md §4. The *meaning*
comes from OntoThor, the Turtle files, read with rdflib: each action class carries
``ot:actionName`` and an ``rdfs:comment``, each state individual ``ot:stateName`` and its
group class (``OpennessState``, ``FillState``, …), each relation ``ot:relationName``. A
lab's extra Turtle files (``RECOVER_ONTOLOGY_PATH``) are read too, so its own comments show.

The per-action ``preconditions`` and ``effects`` lists are the action model of
``prolog/action_model.pl`` (``unmet_precondition/3``, ``quality_violation/4``,
``apply_action/3``) written out in sentences for people: Prolog keeps deciding, this table
only explains. ``tests/api/test_api_vocabulary.py`` fails when the knowledge base accepts an
action this table does not describe, and checks some of the sentences against what the
knowledge base really predicts.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Depends, Request
from pydantic import BaseModel, Field
from rdflib import Graph, Literal, Namespace, URIRef
from rdflib.namespace import RDF, RDFS

from recover.api.deps import ServiceDep, require_api_key
from recover.api.routers import errors
from recover.vocabulary import Vocabulary

OT = Namespace("http://recover.dev/ontothor#")

router = APIRouter(prefix="/v1/ontology", tags=["ontology"],
                   dependencies=[Depends(require_api_key)], responses=errors(401, 503))

#: (preconditions, effects) of every action, in words; see the module docstring.
ACTION_WORDS: dict[str, tuple[list[str], list[str]]] = {
    "navigate_to_obj": (
        ["X is an object of the scene", "X is not the object the robot holds"],
        [("the robot is at X: it can reach X, what X is in or on, what is in or on X, and "
          "what the observation relates to X by near"), "a held object stays held"]),
    "pick_up": (
        ["the robot is near O", "the gripper is empty", "O is pickupable",
         "O is not inside a closed receptacle", "nothing is blocking O"],
        ["O is inside robot_gripper", "O is no longer in or on its receptacle"]),
    "put_in": (
        ["the robot holds O", "the robot is near R", "R is a receptacle that takes O's class",
         "R is not closed", "a single-slot R holds nothing else",
         ("food goes only into a clean dish, never into a dish of water, and only food the "
          "humans served may eat"), "nothing metal into a microwave that is on"],
        ["O is inside (or on top of, as the receptacle dictates) R", "the gripper is empty"]),
    "put_on": (
        ["the robot holds O", "the robot is near R", "R is a receptacle that takes O's class",
         "a single-slot R holds nothing else",
         "food goes only onto a clean dish, and only food the humans served may eat"],
        ["O is on top of (or inside, as the receptacle dictates) R", "the gripper is empty"]),
    "open_obj": (
        ["the robot is near O", "O is openable", "O is closed (not already open)"],
        ["O is open: what is inside it can be reached"]),
    "close_obj": (
        ["the robot is near O", "O is openable", "O is open (not already closed)"],
        ["O is closed"]),
    "toggle_on": (
        ["the robot is near O", "O is toggleable", "O is off (not already on)",
         "a heat source that opens (a microwave) is closed",
         "a coffee machine only fills a clean, empty cup", "nothing metal in a microwave"],
        ["O is toggled_on",
         ("an appliance acts on what is in or on it: a coffee machine fills "
          "the cup inside it with coffee, a faucet fills and washes what is in its sink basin, "
          "a burner, microwave or toaster heats and cooks")]),
    "toggle_off": (
        ["the robot is near O", "O is toggleable", "O is on (not already off)"],
        ["O is toggled_off"]),
    "slice_obj": (
        ["the robot holds a slicing tool (a knife)", "the robot is near O", "O is sliceable",
         "O is not already sliced"],
        ["O is sliced",
         ("slices of O's *Sliced class appear where O is (a plan may name them "
          "before they exist)")]),
    "crack_obj": (
        ["the robot holds O", "O is crackable (an egg)", "O is not broken"],
        [("O becomes a cracked egg (EggCracked) that stays in the gripper, to be put into a pan "
          "or bowl")]),
    "pour": (
        ["the robot holds O", "O holds a liquid", "the robot is near T",
         "a cup poured into is clean and not already full of another liquid"],
        ["O is empty", "T, when fillable, holds the liquid (a sink basin drains it)"]),
}


class ActionInfo(BaseModel):
    """One action the robot may execute, with what it needs and what it does."""

    name: str = Field(description="The action's name in plans, e.g. pick_up.")
    arity: int
    signature: str = Field(description="How it is written, e.g. put_in(O, R).")
    ontology_class: str | None = Field(description="Its OntoThor class, e.g. PutIn.")
    kind: str | None = Field(
        description="Its group: ObjectMovementAction, ActionWithHeldObject, "
                    "ActionWithoutHeldObject or NonInteractiveAction.")
    description: str | None = Field(description="The ontology's comment on the action.")
    preconditions: list[str] = Field(description="What must hold before it, in words.")
    effects: list[str] = Field(description="What holds after it, in words.")


class StateInfo(BaseModel):
    """One object state robots report."""

    name: str = Field(description="The state's name in observations, e.g. filled_with_water.")
    group: str | None = Field(description="Its group: OpennessState, FillState, ….")
    description: str | None
    liquid: str | None = Field(default=None, description="For filled_with_*: the liquid.")


class RelationInfo(BaseModel):
    """One spatial relation of scene-graph triples."""

    name: str = Field(description="The relation's name in triples, e.g. on_top_of.")
    description: str | None


class ActionsOut(BaseModel):
    actions: list[ActionInfo]


class StatesOut(BaseModel):
    states: list[StateInfo]


class RelationsOut(BaseModel):
    relations: list[RelationInfo]


# ------------------------------------------------------------------------------ Turtle
def ontology_files(settings: Any) -> tuple[Path, ...]:
    """OntoThor's Turtle files and the lab's extra ones (RECOVER_ONTOLOGY_PATH)."""
    from recover.compiler import default_paths, extra_source_files, source_files

    ttl_dir, _ = default_paths()
    extra = tuple(getattr(settings, "ontology_paths", ()) or ())
    return tuple(source_files(ttl_dir)) + tuple(
        extra_source_files([str(p) for p in extra]) if extra else ())


@functools.lru_cache(maxsize=4)
def _graph(files: tuple[Path, ...]) -> Graph:
    """The merged graph of ``files`` (parsed once per process and file list)."""
    from recover.compiler import BASE_IRI

    g = Graph()
    for f in files:
        g.parse(f, format="turtle", publicID=BASE_IRI)
    return g


def _local(node: Any) -> str | None:
    if isinstance(node, URIRef):
        return str(node).rsplit("#", 1)[-1]
    return None


def _comment(g: Graph, node: Any) -> str | None:
    c = g.value(node, RDFS.comment)
    return str(c) if c is not None else None


def _by_name(g: Graph, prop: URIRef) -> dict[str, URIRef]:
    out: dict[str, URIRef] = {}
    for s, o in g.subject_objects(prop):
        if isinstance(o, Literal) and isinstance(s, URIRef):
            out.setdefault(str(o), s)
    return out


def describe_actions(g: Graph, accepted: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Each action the KB accepts, with its OntoThor class, comment and words."""
    classes = _by_name(g, OT.actionName)
    out = []
    for a in accepted:
        name, arity = str(a["name"]), int(a["arity"])
        cls = classes.get(name)
        comment = _comment(g, cls) if cls is not None else None
        kinds = [_local(k) for k in g.objects(cls, RDFS.subClassOf)] if cls is not None else []
        head = comment.split(":", 1)[0] if comment else ""
        signature = head if head.startswith(f"{name}(") and head.endswith(")") else (
            f"{name}({', '.join(['O', 'R'][:arity] if arity <= 2 else ['X'] * arity)})")
        pre, eff = ACTION_WORDS.get(name, ([], []))
        out.append({"name": name, "arity": arity, "signature": signature,
                    "ontology_class": _local(cls), "kind": next((k for k in kinds if k), None),
                    "description": comment, "preconditions": list(pre), "effects": list(eff)})
    return out


def describe_states(g: Graph, accepted: Sequence[str]) -> list[dict[str, Any]]:
    """Each state the KB accepts, with its group and comment."""
    inds = _by_name(g, OT.stateName)
    out = []
    for name in accepted:
        ind = inds.get(str(name))
        group = next((_local(t) for t in g.objects(ind, RDF.type)), None) if ind else None
        liquid = _local(g.value(ind, OT.withLiquid)) if ind is not None else None
        out.append({"name": str(name), "group": group,
                    "description": _comment(g, ind) if ind is not None else None,
                    "liquid": liquid})
    return out


def describe_relations(g: Graph, accepted: Sequence[str]) -> list[dict[str, Any]]:
    """Each relation the KB accepts, with its comment."""
    inds = _by_name(g, OT.relationName)
    return [{"name": str(n), "description": _comment(g, inds[str(n)]) if str(n) in inds else None}
            for n in accepted]


def _vocab(request: Request, service: Any) -> tuple[Graph, Vocabulary]:
    """The Turtle graph (for the words) and the service's one vocabulary (for the names),
    read from the knowledge base at start-up."""
    return _graph(ontology_files(request.app.state.settings)), service.vocab


# ------------------------------------------------------------------------------ routes
@router.get("/actions", response_model=ActionsOut, operation_id="list_actions",
            summary="The actions a plan may use, with preconditions and effects in words")
def actions(request: Request, service: ServiceDep) -> dict[str, Any]:
    g, vocab = _vocab(request, service)
    return {"actions": describe_actions(
        g, [{"name": a.name, "arity": a.arity} for a in vocab.actions])}


@router.get("/states", response_model=StatesOut, operation_id="list_states",
            summary="The object states an observation may report")
def states(request: Request, service: ServiceDep) -> dict[str, Any]:
    g, vocab = _vocab(request, service)
    return {"states": describe_states(g, sorted(vocab.states))}


@router.get("/relations", response_model=RelationsOut, operation_id="list_relations",
            summary="The spatial relations of scene-graph triples")
def relations(request: Request, service: ServiceDep) -> dict[str, Any]:
    g, vocab = _vocab(request, service)
    return {"relations": describe_relations(g, sorted(vocab.relations))}
