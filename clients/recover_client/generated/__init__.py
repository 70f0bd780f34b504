"""A generated episode suite: ``recover bench --generated N --seed S`` (issue #10 item 4).

Why: our 12 tasks and the 90 injected pairs score perfectly, because the people who wrote the
detector also wrote the tasks. This package builds N episodes nobody tuned, deterministically
from a seed: a task from a template over AI2-THOR types (:mod:`.templates`) in a randomized
kitchen (:mod:`.scene`), with one injected failure or none (:mod:`.failures`), AI2-THOR-style
ids in a share of them. The kitchen is the oracle: whether the failure really happened and
whether the task got done are read from the kitchen's world, never from the service's answers.
Products of actions are named in the kitchen's way (``egg_1_cracked``), AI2-THOR's
(``Egg|…|EggCracked_0``, with AI2-THOR ids) or, in a share of the episodes, by client-chosen
names the service binds (``eggcracked_1``, :mod:`.products`). :mod:`.runner` runs them
through the service and scores them.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Any

from recover_client.generated.failures import (
    EXTRA_FAMILIES,
    FAMILY_CLASSES,
    Made,
    make,
    shortage,
    simulate,
)
from recover_client.generated.products import readable_products
from recover_client.generated.scene import PlacementError, thor_ids
from recover_client.generated.templates import (
    TEMPLATES,
    TemplateError,
    Unsupported,
    serve_diet,
    store_closed,
    switch_device,
)
from recover_client.injection import FAILURE_ORDER

__all__ = ["CLEAN", "FAMILIES", "GenEpisode", "generate", "skipped_variants", "with_thor_ids"]

#: Every failure family the generator injects: the paper's 12, allergies, and the extras.
FAMILIES: tuple[str, ...] = (*FAILURE_ORDER, "AllergyViolationFailure", *EXTRA_FAMILIES)
CLEAN = "clean"
#: Share of clean episodes, and of episodes with AI2-THOR-style ids.
CLEAN_SHARE = 0.15
THOR_ID_SHARE = 0.3
#: Share of the episodes with products whose plan names them by client-chosen names.
READABLE_PRODUCT_SHARE = 0.5

#: Templates that can host a family (tried in random order; a maker that finds no way fails).
_HOSTS: dict[str, tuple[str, ...]] = {
    "EnclosedObjectFailure": ("fill_and_heat", "food_in_appliance", "slice_food", "crack_and_fry", "serve_diet",
                              "water_plant", "make_coffee", "toast_bread", "wash_dish", "make_salad"),
    "DroppingObjFailure": ("slice_food", "store_closed", "fill_and_heat", "water_plant", "make_coffee",
                           "toast_bread", "wash_dish", "make_salad"),
    "DroppingAndDirtyObjFailure": ("fill_and_heat", "food_in_appliance", "crack_and_fry", "serve_diet",
                                   "store_closed", "toast_bread", "make_salad"),
    "DroppingAndBreakingObjFailure": ("fill_and_heat", "food_in_appliance", "crack_and_fry", "serve_diet",
                                      "store_closed", "water_plant", "make_coffee", "wash_dish"),
    "DirtyObjFailure": ("fill_and_heat", "food_in_appliance", "slice_food", "crack_and_fry", "serve_diet",
                        "make_coffee", "toast_bread", "make_salad"),
    "OccupiedPutFailure": ("fill_and_heat", "food_in_appliance", "crack_and_fry", "make_coffee", "toast_bread"),
    "MissingStepFailure": tuple(TEMPLATES),
    "ActionExecutionFailure": tuple(TEMPLATES),
    "DietaryConstraintsViolationFailure": ("serve_diet", "serve_diet", "crack_and_fry", "slice_food",
                                           "food_in_appliance"),
    "WrongStepFailure": ("fill_and_heat", "food_in_appliance", "slice_food", "crack_and_fry", "serve_diet",
                         "store_closed", "make_coffee", "toast_bread", "wash_dish", "make_salad"),
    "OccupiedByLiquidFailure": ("fill_and_heat", "food_in_appliance", "water_plant", "make_coffee"),
    "MissingNavigationFailure": tuple(TEMPLATES),
    "AllergyViolationFailure": ("serve_diet",),
    "WrongObject": ("fill_and_heat", "food_in_appliance", "slice_food", "serve_diet", "store_closed",
                   "crack_and_fry", "water_plant", "make_coffee", "toast_bread", "wash_dish", "make_salad"),
    "WrongLiquid": ("fill_and_heat", "food_in_appliance", "water_plant", "make_coffee"),
    "ForeignObject": ("fill_and_heat", "food_in_appliance", "slice_food", "crack_and_fry", "serve_diet",
                      "make_coffee", "toast_bread", "make_salad"),
    "SwappedPlaces": ("store_closed",),
    "MissingOffOrCloseStep": ("fill_and_heat", "food_in_appliance", "crack_and_fry", "store_closed", "water_plant",
                              "wash_dish"),
    "ExtraStep": ("fill_and_heat", "food_in_appliance", "crack_and_fry", "store_closed", "slice_food", "water_plant",
                 "make_coffee", "toast_bread", "wash_dish"),
}
_ATTEMPTS = 12


@dataclass
class GenEpisode:
    """One generated episode: the task to run, its faults, and what the oracle knows."""

    eid: str
    index: int
    template: str
    variant: str
    family: str  # a FAMILIES name, or "clean"
    task: dict[str, Any]
    faults: list[dict[str, Any]] = field(default_factory=list)
    record: dict[str, Any] = field(default_factory=dict)
    oracle: dict[str, Any] = field(default_factory=dict)
    recoverable: bool = True
    unrecoverable_reason: str | None = None
    id_style: str = "simple"
    #: how the plan names products: "kitchen" (egg_1_cracked / Egg|…|EggCracked_0),
    #: "client" (eggcracked_1, bound by the service), or None (no product)
    product_names: str | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def failing(self) -> bool:
        """Whether a failure was injected."""
        return self.family != CLEAN

    def summary(self) -> dict[str, Any]:
        """The episode without its scene (for JSON rows)."""
        return {"episode": self.eid, "template": self.template, "variant": self.variant, "family": self.family,
                "injected": self.record.get("failure"), "mechanism": self.record.get("mechanism"),
                "expected_step": self.record.get("expected_step"), "id_style": self.id_style,
                "product_names": self.product_names,
                "family_classes": list(FAMILY_CLASSES.get(self.family, ())),
                "plan_length": len(self.task["plan"]), "recoverable": self.recoverable,
                "unrecoverable_reason": self.unrecoverable_reason, "plan": list(self.task["plan"]),
                "faults": [dict(f) for f in self.faults], "humans": self.task.get("humans", [])}


def skipped_variants() -> list[str]:
    """Template variants skipped because the kitchen does not know a type yet (with why)."""
    out = []
    for dev in ("Television", "Laptop", "FloorLamp", "DeskLamp", "Faucet", "CoffeeMachine"):
        try:
            switch_device(random.Random(0), device=dev)
        except Unsupported as exc:
            out.append(str(exc))
    return out


def _build(template: str, rng: random.Random, family: str | None) -> Any:
    if template == "serve_diet":
        violate = (family in ("DietaryConstraintsViolationFailure", "AllergyViolationFailure") and rng.random() < 0.8) \
            or family == "AllergyViolationFailure"
        return serve_diet(rng, violate=violate, failure=family if violate else None)
    if template == "store_closed" and family == "SwappedPlaces":
        return store_closed(rng, swappable=rng.random() < 0.5)
    return TEMPLATES[template](rng)


def _recoverability(made: Made) -> str | None:
    """Simulate the failing plan up to the failure; does the world still hold what the goal needs?"""
    step = made.record.get("expected_step") or 0
    _, _, k = simulate(made.task, made.faults, made.oracle, upto=step)
    return shortage(k, made.task)


def _episode(seed: int, i: int) -> GenEpisode:
    rng = random.Random(f"recover-generated:{seed}:{i}")
    eid = f"G{seed}-{i:04d}"
    wanted: str | None = None if rng.random() < CLEAN_SHARE else rng.choice(FAMILIES)
    notes: list[str] = []
    families = [wanted] + [f for f in rng.sample(FAMILIES, len(FAMILIES)) if f != wanted]
    for family in families:
        hosts = list(_HOSTS[family]) if family else list(TEMPLATES)
        for _ in range(_ATTEMPTS):
            template = rng.choice(hosts)
            try:
                spec = _build(template, rng, family)
            except Unsupported as exc:
                notes.append(str(exc))
                continue
            except (TemplateError, PlacementError) as exc:  # an unlucky layout: the template says so; draw again
                notes.append(f"{template}: {exc}")
                continue
            made = make(family, spec, eid, rng)
            if made is None:
                continue
            ep = GenEpisode(eid, i, spec.template, spec.variant, family or CLEAN, made.task, made.faults,
                            made.record, made.oracle, notes=notes)
            if family is not None:
                why = _recoverability(made)
                if why:
                    ep.recoverable, ep.unrecoverable_reason = False, why
            if rng.random() < THOR_ID_SHARE:
                thor_ids(ep.task, [ep.record, ep.oracle, *ep.faults])
                ep.id_style = "ai2thor"
            if _has_products(ep.task):
                ep.product_names = "kitchen"
                if rng.random() < READABLE_PRODUCT_SHARE:
                    readable_products(ep.task, [ep.record, ep.oracle])
                    ep.product_names = "client"
            if family != wanted:
                notes.append(f"{wanted} could not be injected in {_ATTEMPTS} draws; {family} instead")
            return ep
    raise RuntimeError(f"episode {eid}: no family could be injected")  # pragma: no cover


def _has_products(task: dict[str, Any]) -> bool:
    return any(a.startswith(("slice_obj(", "crack_obj(")) for a in task["plan"])


def with_thor_ids(ep: GenEpisode) -> GenEpisode:
    """A copy of ``ep`` with every id AI2-THOR-style (the same episode otherwise): an A/B on
    whether anything depends on our ``mug_1`` naming."""
    import copy

    out = copy.deepcopy(ep)
    if out.id_style != "ai2thor":
        thor_ids(out.task, [out.record, out.oracle, *out.faults])
        out.id_style = "ai2thor"
    return out


def generate(n: int, seed: int = 0) -> list[GenEpisode]:
    """N episodes, the same for the same seed (each drawn from its own seeded generator)."""
    return [_episode(seed, i) for i in range(n)]
