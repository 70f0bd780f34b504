"""The prompts RECOVER sends to an LLM, as plain functions of plain data.

Three families, each a list of chat messages:

* :func:`replanner_messages` — the paper's ontology-enhanced re-planner (section 2): the
  recovery *strategy instructions* read from OntoThor for the detected failure classes, the
  original plan, the task goal, the success condition and the environment state in natural
  language; plus what the paper's LLM lacked and REFLECT's correction prompt had: the list of
  admissible actions, the one-gripper constraint stated as a hard rule, and output-format
  rules (one action per line, our exact syntax). :func:`validation_feedback` is the follow-up
  turn of the LLM-Modulo loop: the specific failed step and unmet precondition from the
  symbolic validator, never a vague "try again".
* :func:`baseline_replanner_messages` — the paper's LLM-only baseline re-planner (LLM-RePl,
  section 5): REFLECT-style, *no ontology knowledge*: the current scene graph, the available
  objects, the original plan, the goal, the action primitives and the one-object gripper.
* :func:`verifier_messages` — the baseline's sub-goal verifier (LLM-SGV): scene graph before
  and after the action plus the sound, answered Yes/No (:func:`parse_yes_no`).

Everything is rendered deterministically (sorted where order does not matter), so the same
situation gives byte-identical prompts — which keeps tests stable and provider caches warm.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from recover.actions import ACTIONS, ActionError, format_action, parse_action

__all__ = [
    "SYSTEM_PLANNER",
    "baseline_replanner_messages",
    "describe_action_menu",
    "describe_observation",
    "describe_success",
    "format_plan",
    "parse_yes_no",
    "replanner_messages",
    "scene_graph_text",
    "validation_feedback",
    "verifier_messages",
]

Messages = list[dict[str, str]]

SYSTEM_PLANNER = (
    "You are the task planner of a household robot working in a kitchen. You repair plans "
    "after a failure so that the task can still be completed, without resetting the scene. "
    "The robot has exactly ONE gripper: it can hold at most one object at a time, so it must "
    "put an object down before it picks up another one, and it can never hold two objects. "
    "It must navigate to an object before manipulating it. Opening, closing and switching "
    "appliances on or off work whether or not the gripper is full. "
    "You answer with actions only."
)

_PRIMITIVES = {
    "navigate_to_obj": "navigate_to_obj(object) — go next to an object",
    "pick_up": "pick_up(object) — grasp an object (the gripper must be empty)",
    "put_in": "put_in(object, receptacle) — put the held object into a receptacle",
    "put_on": "put_on(object, receptacle) — put the held object on a surface",
    "open_obj": "open_obj(object) — open a fridge, microwave, cabinet…",
    "close_obj": "close_obj(object) — close it",
    "toggle_on": "toggle_on(object) — switch an appliance or faucet on",
    "toggle_off": "toggle_off(object) — switch it off",
    "slice_obj": "slice_obj(object) — slice food (a knife must be held)",
    "crack_obj": "crack_obj(object) — crack the held egg into the pan/bowl the robot is at",
    "pour": "pour(object, target) — pour the liquid of the held object into the target",
}

#: The actions in the order the prompts list them (the vocabulary's own order is alphabetical).
_PROMPT_ORDER = [n for n in _PRIMITIVES if n in ACTIONS]

_FORMAT_RULES = (
    "Rules for your answer:\n"
    "- Write the complete plan from the current state until the success condition holds: "
    "the recovery steps followed by the remaining steps of the task (adapt them if needed).\n"
    "- One action per line, exactly in the syntax name(arg1, arg2), for example "
    "put_in(mug_1, sinkbasin_1).\n"
    "- Use only actions from the list of admissible actions and only object ids that exist.\n"
    "- The robot has one gripper: never pick up an object while holding another one.\n"
    "- Navigate to an object before manipulating it.\n"
    "- Leave heat sources and running water switched off at the end.\n"
    "- No numbering, no explanations, no empty lines, no other text."
)


# --- rendering the world as text ------------------------------------------------------------
def _words(term: str) -> str:
    return term.replace("_", " ")


def format_plan(plan: Iterable[Any], *, numbered: bool = True, start: int = 1) -> str:
    """A plan as text lines (``1. navigate_to_obj(mug_1)``); unreadable steps shown verbatim."""
    lines = []
    for i, step in enumerate(plan, start=start):
        try:
            text = format_action(parse_action(step))
        except ActionError:
            text = str(step)
        lines.append(f"{i}. {text}" if numbered else text)
    return "\n".join(lines) if lines else "(none)"


def _objects(observation: Mapping[str, Any] | None) -> list[Mapping[str, Any]]:
    objs = (observation or {}).get("objects") or []
    return [o for o in objs if isinstance(o, Mapping) and "id" in o]


def _triples(observation: Mapping[str, Any] | None) -> list[tuple[str, str, str]]:
    out = []
    for t in (observation or {}).get("triples") or []:
        if isinstance(t, Sequence) and not isinstance(t, str) and len(t) == 3:
            out.append((str(t[0]), str(t[1]), str(t[2])))
    return out


def _held(observation: Mapping[str, Any] | None) -> str | None:
    for s, p, o in _triples(observation):
        if p == "inside" and o == "robot_gripper" and s != "nothing":
            return s
    return None


def describe_observation(observation: Mapping[str, Any] | None) -> str:
    """The environment state in natural language, one line per object (the paper's input).

    ``- mug_1 (Mug): dirty, empty; on top of countertop_1`` … and a closing line on what the
    gripper holds, stated explicitly because LLMs otherwise forget it.
    """
    objs = _objects(observation)
    relations: dict[str, list[str]] = {}
    for s, p, o in _triples(observation):
        if o == "robot_gripper":
            continue
        relations.setdefault(s, []).append(f"{_words(p)} {o}")
    lines = []
    for obj in sorted(objs, key=lambda o: str(o["id"])):
        oid = str(obj["id"])
        cls = obj.get("class") or "object"
        states = ", ".join(_words(str(s)) for s in obj.get("states") or [])
        rel = "; ".join(sorted(relations.get(oid, [])))
        detail = "; ".join(x for x in (states, rel) if x)
        lines.append(f"- {oid} ({cls})" + (f": {detail}" if detail else ""))
    known = {str(o["id"]) for o in objs}
    for s in sorted(set(relations) - known - {"nothing"}):
        lines.append(f"- {s}: " + "; ".join(sorted(relations[s])))
    held = _held(observation)
    lines.append(f"The robot is holding {held}." if held else "The robot's gripper is empty.")
    return "\n".join(lines)


def scene_graph_text(observation: Mapping[str, Any] | None) -> str:
    """REFLECT's textual scene graph: nodes with states, then one edge per line."""
    objs = sorted(_objects(observation), key=lambda o: str(o["id"]))
    nodes = []
    for o in objs:
        states = ", ".join(_words(str(s)) for s in o.get("states") or [])
        nodes.append(f"{o['id']}" + (f" ({states})" if states else ""))
    edges = [f"{s} {_words(p)} {o}" for s, p, o in sorted(_triples(observation))]
    return "Objects: " + ("; ".join(nodes) or "none") + "\nRelations:\n" + (
        "\n".join(edges) or "none")


def describe_success(success: Mapping[str, Any] | None) -> str:
    """The success condition as a sentence list (or a note that none was given)."""
    if not success:
        return "(no explicit success condition: complete the remaining steps of the task)"
    parts: list[str] = []
    for obj, states in sorted((success.get("states") or {}).items()):
        parts.append(f"{obj} is " + " and ".join(_words(str(s)) for s in states))
    for t in success.get("triples") or []:
        if len(t) == 3:
            parts.append(f"{t[0]} is {_words(str(t[1]))} {t[2]}")
    return "; ".join(parts) if parts else "(empty success condition)"


def describe_action_menu(pool: Sequence[Any], executable_now: Sequence[Any] = ()) -> str:
    """The admissible actions, compactly: each action with the objects it applies to.

    Listing every ground action of a 30-object kitchen would cost thousands of tokens; grouped
    by action (``pick_up(X), X one of: mug_1, egg_1``) it stays short and exact for the pool
    :func:`recover.llm.grounding.scene_action_pool` builds. ``executable_now`` (the KB's
    admissible actions in the current state) is added as a hint for the first step.
    """
    firsts: dict[str, list[str]] = {}
    seconds: dict[str, list[str]] = {}
    for item in pool:
        try:
            act = parse_action(item)
        except ActionError:
            continue
        firsts.setdefault(act.name, [])
        if act.args[0] not in firsts[act.name]:
            firsts[act.name].append(act.args[0])
        if len(act.args) > 1:
            seconds.setdefault(act.name, [])
            if act.args[1] not in seconds[act.name]:
                seconds[act.name].append(act.args[1])
    lines = []
    for name in _PROMPT_ORDER:
        if name not in firsts:
            continue
        xs = ", ".join(firsts[name])
        if name in seconds:
            lines.append(f"- {name}(X, Y) with X one of: {xs}; Y one of: {', '.join(seconds[name])}")
        else:
            lines.append(f"- {name}(X) with X one of: {xs}")
    text = "\n".join(lines) if lines else "(none listed)"
    if executable_now:
        now = []
        for item in executable_now:
            try:
                now.append(format_action(parse_action(item)))
            except ActionError:
                continue
        text += "\nExecutable in the current state: " + (", ".join(now) or "none")
    return text


def _failure_lines(failures: Sequence[Mapping[str, Any]]) -> str:
    lines = []
    for f in failures:
        cats = ", ".join(f.get("categories") or [])
        step = f.get("step")
        where = f" at step {step}" if isinstance(step, int) and step > 0 else (
            " before execution" if step == 0 else "")
        lines.append(f"- {f.get('class', 'Failure')}{f' ({cats})' if cats else ''}{where}: "
                     f"{f.get('explanation') or 'no explanation'}")
    return "\n".join(lines) if lines else "- (no failure details)"


def _strategy_lines(strategies: Sequence[Mapping[str, Any]]) -> str:
    if not strategies:
        return "- (the ontology has no recovery strategy for this failure: use common sense)"
    lines = []
    for s in strategies:
        label = s.get("id") or s.get("strategy") or "strategy"
        treats = s.get("failure")
        lines.append(f"- {label}{f' (for {treats})' if treats else ''}: "
                     f"{s.get('instruction') or 'no instruction'}")
    return "\n".join(lines)


def _last_action_line(last_action: Any) -> str:
    if last_action is None:
        return ""
    try:
        return f"Last executed action: {format_action(parse_action(last_action))}\n"
    except ActionError:
        return f"Last executed action: {last_action}\n"


# --- the ontology-enhanced re-planner (RECOVER) -------------------------------------------
def replanner_messages(
    *,
    task: Mapping[str, Any],
    failures: Sequence[Mapping[str, Any]],
    strategies: Sequence[Mapping[str, Any]],
    observation: Mapping[str, Any] | None,
    remaining_plan: Sequence[Any],
    admissible: Sequence[str],
    original_plan: Sequence[Any] | None = None,
    humans: Sequence[Mapping[str, Any]] = (),
    last_action: Any = None,
    executable_now: Sequence[Any] = (),
) -> Messages:
    """System + user messages of the re-planner (paper §2 plus admissible actions and rules).

    ``admissible`` is the action pool (see :func:`describe_action_menu`)."""
    original = original_plan if original_plan is not None else task.get("plan") or remaining_plan
    people = ""
    if humans:
        people = "Humans served: " + "; ".join(
            f"{h.get('id')} ({', '.join(h.get('classes') or [])})" for h in humans) + (
            " — respect their diets and allergies.\n")
    user = (
        f"Task: {task.get('name') or 'unnamed task'}\n"
        f"Goal: {task.get('goal') or task.get('name') or 'complete the task'}\n"
        f"Success condition: {describe_success(task.get('success'))}\n"
        f"{people}\n"
        f"Original plan:\n{format_plan(original)}\n\n"
        f"{_last_action_line(last_action)}"
        f"Detected failure:\n{_failure_lines(failures)}\n\n"
        f"Recovery strategies from the knowledge base:\n{_strategy_lines(strategies)}\n\n"
        f"Current state of the environment:\n{describe_observation(observation)}\n\n"
        f"Steps of the original plan not executed yet:\n{format_plan(remaining_plan)}\n\n"
        f"Admissible actions:\n{describe_action_menu(admissible, executable_now)}\n\n"
        f"{_FORMAT_RULES}\n\nThe new plan:"
    )
    return [{"role": "system", "content": SYSTEM_PLANNER}, {"role": "user", "content": user}]


def validation_feedback(
    validation: Mapping[str, Any] | None,
    plan: Sequence[Any],
    *,
    rejected: Sequence[tuple[str, str]] = (),
    empty: bool = False,
) -> str:
    """The LLM-Modulo critique: what the validator found, stated precisely.

    ``validation`` is ``kb.validate_plan``'s answer (``failed_step`` 1-based); ``plan`` the
    grounded plan it judged, shown back so the LLM sees how its words were understood;
    ``rejected`` the (line, reason) pairs that matched no admissible action.
    """
    parts: list[str] = []
    if empty:
        parts.append("None of your lines is an admissible action, so there is no plan to run.")
    if validation is not None and not validation.get("valid", False):
        k = validation.get("failed_step")
        reason = validation.get("reason") or "a precondition is not met"
        if isinstance(k, int) and 1 <= k <= len(plan):
            parts.append(f"Your plan cannot be executed: step {k}, "
                         f"{format_action(parse_action(plan[k - 1]))}, fails: {reason}.")
        elif isinstance(k, int):
            parts.append(f"Your plan cannot be executed: step {k} fails: {reason}.")
        else:
            parts.append(f"Your plan does not work: {reason}.")
    if plan:
        parts.append("This is how your plan was understood:\n" + format_plan(plan))
    if rejected:
        parts.append("These lines match no admissible action and were ignored:\n" + "\n".join(
            f"- {line!r}: {why}" for line, why in rejected))
    parts.append("Write the corrected complete plan from the current state, following the same "
                 "rules: one admissible action per line in the exact syntax, one object in the "
                 "gripper at a time, nothing else.")
    return "\n\n".join(parts)


# --- the LLM-only baseline (REFLECT-style, no ontology) -----------------------------------
def baseline_replanner_messages(
    *,
    task: Mapping[str, Any],
    observation: Mapping[str, Any] | None,
    remaining_plan: Sequence[Any],
    original_plan: Sequence[Any] | None = None,
    failure_explanation: str | None = None,
    last_action: Any = None,
) -> Messages:
    """LLM-RePl: scene graph, available objects, original plan and goal; no ontology."""
    original = original_plan if original_plan is not None else task.get("plan") or remaining_plan
    objects = ", ".join(sorted(str(o["id"]) for o in _objects(observation))) or "none"
    user = (
        f"The robot is doing the task: {task.get('goal') or task.get('name') or 'a task'}.\n"
        f"Original plan:\n{format_plan(original)}\n\n"
        f"{_last_action_line(last_action)}"
        f"Failure: {failure_explanation or 'the last step did not achieve its goal.'}\n\n"
        f"Current scene graph:\n{scene_graph_text(observation)}\n\n"
        f"Available objects: {objects}\n"
        f"Available actions:\n" + "\n".join(_PRIMITIVES[n] for n in _PROMPT_ORDER) + "\n\n"
        "The robot has one gripper and can hold only one object at a time.\n"
        "Write a corrected plan that completes the task from the current state. One action "
        "per line in the syntax name(arg1, arg2) using the available objects, nothing else.\n"
        "The new plan:"
    )
    return [{"role": "system", "content": "You are a helpful robot task planner."},
            {"role": "user", "content": user}]


def verifier_messages(
    *,
    task: Mapping[str, Any],
    action: Any,
    observation_before: Mapping[str, Any] | None,
    observation_after: Mapping[str, Any] | None,
    sound: str | None,
    action_success: bool | None = None,
) -> Messages:
    """LLM-SGV: REFLECT's sub-goal verification question, answered Yes or No."""
    try:
        act = format_action(parse_action(action))
    except ActionError:
        act = str(action)
    reported = "" if action_success is None else (
        f"The robot's controller reported the action as {'successful' if action_success else 'failed'}.\n")
    user = (
        f"The robot is doing the task: {task.get('goal') or task.get('name') or 'a task'}.\n"
        f"It just executed the action {act}.\n"
        f"{reported}"
        f"Scene graph before the action:\n{scene_graph_text(observation_before)}\n\n"
        f"Scene graph after the action:\n{scene_graph_text(observation_after)}\n\n"
        f"Sound heard during the action: {sound or 'none'}\n\n"
        f"Question: was the sub-goal of the action {act} achieved, so that the task can "
        "continue? Answer Yes or No on the first line, then explain briefly in one sentence."
    )
    return [{"role": "system", "content": "You verify the steps of a household robot."},
            {"role": "user", "content": user}]


_YES_NO = re.compile(r"\b(yes|no)\b", re.IGNORECASE)


def parse_yes_no(text: str) -> tuple[bool | None, str]:
    """(True for Yes / False for No / None if neither, the explanation that followed).

    The first "yes" or "no" word decides ("**No.** The mug fell" → False).
    """
    m = _YES_NO.search(text or "")
    if m is None:
        return None, (text or "").strip()
    rest = (text[m.end():] or "").strip().lstrip(".,:;!-*) ").strip()
    return m.group(1).lower() == "yes", rest
