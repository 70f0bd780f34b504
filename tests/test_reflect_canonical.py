"""REFLECT's ten task families, canonical plans, through the service: no false alarm, and done.

Issue #9, "What it must show", item 2. Each family's plan as REFLECT publishes it
(``tests/fixtures/reflect_canonical.json``, transcribed by hand) is imported with
:func:`recover_client.reflect_import.convert` onto a scene we build (the objects the plan needs
on plausible receptacles, plus distractors), once with readable ids and once with AI2-THOR-style
ids, and driven by the robot :class:`~recover_client.Controller` through the real service
(``RecoverClient(app=create_app(...))``: FastAPI, SQLite store, SWI-Prolog) over the embedded
kitchen. Two things must hold:

(a) no failure is reported — neither by the plan check at session creation nor at any step
    (a clean plan in a clean scene: any failure is a false alarm);
(b) the task completes in the kitchen, by the kitchen's own judge
    (:func:`recover_client.kitchen.success.evaluate_success`), with the plan's product names
    (``breadsliced_1``) read as their class (``task["products"]``): a product is judged by what
    it is, whichever id the kitchen gave it.

A family whose failure lies in a part another engineer owns (ontology, action model, service,
kitchen) is marked ``xfail`` with that reason (``strict=False``: it turns green by itself when
the part is fixed). The failure text is always in the assertion message.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from recover.api.app import create_app
from recover.settings import Settings
from recover_client import Controller, RecoverClient
from recover_client.kitchen import EmbeddedKitchen
from recover_client.kitchen.success import evaluate_success
from recover_client.reflect_import import convert

FIXTURE = Path(__file__).parent / "fixtures" / "reflect_canonical.json"
FAMILIES: dict[str, dict[str, Any]] = json.loads(FIXTURE.read_text(encoding="utf-8"))["families"]
_THOR_ID = re.compile(r"^[A-Za-z]+\|[+-]\d\d\.\d\d\|[+-]\d\d\.\d\d\|[+-]\d\d\.\d\d(\|.+)?$")

#: Families that fail on this branch's base (49e560b) for a reason owned by another part of the
#: project (issue #9; the lead fixes them after merging). Each reason names the component, the
#: input and the answer seen; where main (d7b4cba) was tried too, what it answers. Toast bread,
#: make salad and switch devices pass on main: their marks can go after the merge.
_BINDING = ("service (product bindings, DESIGN.md §4): a plan naming a product before it exists is "
            "flagged at the plan check and at every step, e.g. 'PerceptionFailure: Step 6 of the remaining plan, "
            "pick_up(breadsliced_1), cannot be executed: breadsliced_1 is not perceived in the scene.'; no step "
            "response carries `bindings`, so the robot is sent pick_up(breadsliced_1) and the kitchen answers "
            "'Object breadsliced_1 is not in the scene'")
KNOWN: dict[str, str] = {}


def _case(family: str, ids: str) -> Any:
    marks = [pytest.mark.xfail(reason=KNOWN[family], strict=False)] if family in KNOWN else []
    return pytest.param(family, ids, id=f"{family.replace(' ', '_')}-{ids}", marks=marks)


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RecoverClient]:
    """One in-process service (real KB, SQLite file) for the module."""
    db = tmp_path_factory.mktemp("reflect_canonical") / "recover.db"
    with RecoverClient(app=create_app(Settings(db=str(db)))) as c:
        yield c


def _failure_lines(where: str, failures: list[dict[str, Any]]) -> list[str]:
    return [f"{where}: {f.get('class')}: {f.get('explanation')}" for f in failures]


def test_the_fixture_has_the_ten_families_with_their_source() -> None:
    assert sorted(FAMILIES) == sorted(["boil water", "cook egg", "heat potato", "make coffee", "make salad",
                                       "store egg", "switch devices", "toast bread", "warm water", "water plant"])
    for fam, e in FAMILIES.items():
        assert e["actions"] and e["success_condition"] and e["source"], fam
        assert all(a.startswith("(") and a.endswith(")") for a in e["actions"]), fam


@pytest.mark.parametrize("ids", ["readable", "thor"])
def test_the_scenes_are_ours_and_the_ids_are_the_chosen_style(ids: str) -> None:
    """Not the service yet: the imported tasks are well formed in both id styles."""
    for fam, entry in FAMILIES.items():
        ep = convert(entry, ids=ids)
        t = ep.task
        scene_ids = {o["id"] for o in t["scene"]["objects"]}
        for a in t["plan"]:
            for x in a[a.index("(") + 1:-1].split(", "):
                assert x in scene_ids or x in t["products"], (fam, a)
        assert ep.record["failure"] is None and ep.faults == [], fam
        assert ep.record["distractors"], f"{fam}: no distractor"
        if ids == "thor":
            assert all(_THOR_ID.match(i) for i in scene_ids | set(t["products"])), fam


@pytest.mark.parametrize("family,ids", [_case(f, i) for f in FAMILIES for i in ("readable", "thor")])
def test_canonical_plan_runs_without_false_alarm_and_completes(client: RecoverClient, family: str,
                                                              ids: str) -> None:
    ep = convert(FAMILIES[family], ids=ids)
    task = ep.task
    env = EmbeddedKitchen()
    bindings: dict[str, str] = {}
    problems: list[str] = []

    def on_step(step: Any, i: int) -> None:
        bindings.update(step.response.get("bindings") or {})
        text = f"step {i} {step.action['name']}({', '.join(step.action['args'])})"
        problems.extend(_failure_lines(text, step.response.get("failures") or []))
        if not step.executed_ok:
            problems.append(f"{text}: the kitchen refused it: {step.error_message}")

    try:
        result = Controller(client, env, on_step=on_step).run(task, delete=True)
    except Exception as exc:  # noqa: BLE001 - the world or the service refused the episode outright
        pytest.fail(f"{family} ({ids} ids): the episode did not run: {type(exc).__name__}: {exc}")
    problems[:0] = _failure_lines("plan check", list(result.plan_check.get("failures") or []))
    report = evaluate_success(env.metadata(), task["success"],
                              known_types={**env.world.history, **task["products"]})
    if not report.success:
        problems.append(f"not completed in the kitchen: unmet {report.unmet}")
    assert not problems, (f"{family} ({ids} ids), stopped={result.stopped}, bindings={bindings}:\n  "
                          + "\n  ".join(problems))
    assert result.stopped == "done"
    made = {o["objectId"] for o in env.metadata()["objects"]}
    for name in task["products"]:
        # a name the world happened to use itself needs no binding; any other must be bound
        assert name in bindings or name in made, \
            f"{family}: the service never bound the plan's product {name}"
