"""Parse, validate and format robot actions (DESIGN.md §4).

An action reaches the service in one of two JSON forms::

    "put_in(mug_1, coffeemachine_1)"
    {"name": "put_in", "args": ["mug_1", "coffeemachine_1"]}

Both become an :class:`Action` (a name and a tuple of object ids). Object ids are opaque
strings chosen by the client, so the *dict* form is the lossless one: it carries any id
verbatim. The string form is a convenience for readable plans; its arguments are split on
commas and stripped, so an id that contains a comma, a parenthesis or leading/trailing
blanks must be sent in the dict form (the parser says so instead of guessing).

Nothing here ever turns an id into code: ids stay Python strings and the knowledge base
receives them as data (INTERNALS.md §5).
"""

from __future__ import annotations

import functools
import json
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from recover.vocabulary import Vocabulary, current_vocabulary, ontology_vocabulary

#: The actions of DESIGN.md §4 with the role of each argument (REFLECT's primitives), as
#: OntoThor names them (``ot:actionName``, ``ot:argumentRoles``; see :mod:`recover.vocabulary`).
#: The service parses with the knowledge base's vocabulary instead (installed at start-up,
#: or passed as ``vocabulary=``), which also holds the actions of a lab's extra Turtle files.
ACTIONS: dict[str, tuple[str, ...]] = dict(ontology_vocabulary().action_roles)

ACTION_NAMES: tuple[str, ...] = tuple(ACTIONS)

#: Default longest id accepted when the caller does not pass its own limit.
DEFAULT_MAX_ID_LEN = 256

_CALL = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\((.*)\)\s*$", re.DOTALL)
_BARE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*$")
#: C0 control characters and DEL: no business in an id or a name (they break logs and
#: terminals). One regex search instead of a Python loop over the characters: validation
#: runs on every string of every observation.
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def has_control_chars(value: str) -> bool:
    """Whether ``value`` contains a C0 control character or DEL."""
    return _CONTROL.search(value) is not None


_STRING_UNSAFE = set(",()")


class ActionError(ValueError):
    """An action that cannot be parsed or does not match the action vocabulary.

    ``details`` is JSON-ready and names what was wrong and what is accepted, so the API
    can hand it to the user unchanged.
    """

    def __init__(self, message: str, *, details: dict[str, Any] | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.details: dict[str, Any] = details or {}


@dataclass(frozen=True, slots=True)
class Action:
    """One robot action: a name of :data:`ACTIONS` and its object ids, in order."""

    name: str
    args: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """The lossless JSON form ``{"name", "args"}`` (what the KB and the kitchen take)."""
        return {"name": self.name, "args": list(self.args)}

    def __str__(self) -> str:
        return format_action(self)


def _check_id(value: object, *, where: str, max_id_len: int) -> str:
    if not isinstance(value, str):
        raise ActionError(
            f"{where} must be a string (an object id), got {type(value).__name__}",
            details={"argument": where},
        )
    if value == "":
        raise ActionError(f"{where} is empty", details={"argument": where})
    if len(value) > max_id_len:
        raise ActionError(
            f"{where} is longer than {max_id_len} characters",
            details={"argument": where, "max_length": max_id_len, "length": len(value)},
        )
    if has_control_chars(value):
        raise ActionError(
            f"{where} contains control characters", details={"argument": where}
        )
    return value


def _check_name(name: object, *, max_id_len: int, actions: Mapping[str, tuple[str, ...]]) -> str:
    if not isinstance(name, str) or not name:
        raise ActionError(
            "the action name must be a non-empty string",
            details={"accepted": list(actions)},
        )
    if name not in actions:
        shown = name if len(name) <= max_id_len else name[:max_id_len] + "…"
        raise ActionError(
            f"unknown action {shown!r}",
            details={"action": shown, "accepted": list(actions)},
        )
    return name


def _check_arity(name: str, args: tuple[str, ...], actions: Mapping[str, tuple[str, ...]]) -> None:
    roles = actions[name]
    if len(args) != len(roles):
        raise ActionError(
            f"{name} takes {len(roles)} argument(s) ({', '.join(roles)}), got {len(args)}",
            details={"action": name, "expected": list(roles), "got": len(args)},
        )


def _parse_string(text: str, *, max_id_len: int, actions: Mapping[str, tuple[str, ...]]) -> Action:
    match = _CALL.match(text)
    if match is None:
        bare = _BARE.match(text)
        if bare is not None:
            name = _check_name(bare.group(1), max_id_len=max_id_len, actions=actions)
            _check_arity(name, (), actions)
        shown = text if len(text) <= 80 else text[:80] + "…"
        raise ActionError(
            f"cannot parse action {shown!r}: expected 'name(arg, ...)', e.g. "
            "'put_in(mug_1, coffeemachine_1)', or {\"name\": ..., \"args\": [...]}",
            details={"accepted": list(actions)},
        )
    name = _check_name(match.group(1), max_id_len=max_id_len, actions=actions)
    inner = match.group(2)
    if any(ch in "()" for ch in inner):
        raise ActionError(
            "an object id in the string form may not contain '(' or ')'; use the dict form "
            '{"name": ..., "args": [...]} for such ids',
            details={"action": name},
        )
    raw_args = [] if inner.strip() == "" else inner.split(",")
    args = tuple(
        _check_id(a.strip(), where=f"argument {i + 1} of {name}", max_id_len=max_id_len)
        for i, a in enumerate(raw_args)
    )
    _check_arity(name, args, actions)
    return Action(name, args)


def parse_action(value: object, *, max_id_len: int = DEFAULT_MAX_ID_LEN,
                 vocabulary: Vocabulary | None = None) -> Action:
    """Turn a string, a ``{"name", "args"}`` mapping or an :class:`Action` into an Action.

    Raises :class:`ActionError` with a message naming the problem (unknown action, wrong
    number of arguments, an id that is empty, too long or not a string) and, for unknown
    names, the list of accepted actions. A mapping may carry a ``text`` key (the display
    form the service returns); it is ignored, so a returned action can be posted back.
    ``vocabulary`` is the knowledge base's; without it the vocabulary in force is used
    (:func:`recover.vocabulary.current_vocabulary`: the service's once it started, else the
    compiled OntoThor's, :data:`ACTIONS`).
    """
    actions = (vocabulary or current_vocabulary()).action_roles
    if isinstance(value, Action):
        value = value.to_dict()
    if isinstance(value, str):
        return _parse_string(value, max_id_len=max_id_len, actions=actions)
    if isinstance(value, Mapping):
        unknown = set(value) - {"name", "args", "text"}
        if unknown:
            raise ActionError(
                f"unexpected key(s) in action: {', '.join(sorted(map(str, unknown)))}",
                details={"accepted_keys": ["name", "args"]},
            )
        name = _check_name(value.get("name"), max_id_len=max_id_len, actions=actions)
        raw = value.get("args", [])
        if not isinstance(raw, list | tuple):
            raise ActionError(
                "action args must be a list of object ids", details={"action": name}
            )
        args = tuple(
            _check_id(a, where=f"argument {i + 1} of {name}", max_id_len=max_id_len)
            for i, a in enumerate(raw)
        )
        _check_arity(name, args, actions)
        return Action(name, args)
    raise ActionError(
        "an action is a string like 'pick_up(mug_1)' or an object "
        '{"name": "pick_up", "args": ["mug_1"]}',
        details={"got": type(value).__name__, "accepted": list(actions)},
    )


def parse_plan(
    values: Iterable[object], *, max_id_len: int = DEFAULT_MAX_ID_LEN,
    vocabulary: Vocabulary | None = None,
) -> list[Action]:
    """Parse every action of a plan; an error names the (0-based) index of the bad step."""
    plan: list[Action] = []
    for index, value in enumerate(values):
        try:
            plan.append(parse_action(value, max_id_len=max_id_len, vocabulary=vocabulary))
        except ActionError as exc:
            raise ActionError(
                f"plan step {index}: {exc.message}", details={"index": index, **exc.details}
            ) from exc
    return plan


def string_safe(arg: str) -> bool:
    """Whether an id survives the string form unchanged (no ``,()``, no outer blanks)."""
    return arg == arg.strip() and not (_STRING_UNSAFE & set(arg)) and arg != ""


def format_action(action: Action | Mapping[str, Any]) -> str:
    """The readable form ``name(a, b)``.

    Ids that the string form cannot carry are shown JSON-quoted (``put_in("a,b", c)``), so
    the text stays unambiguous for a human; it is a display form, the dict form is the
    lossless one.
    """
    if isinstance(action, Mapping):
        return _text(str(action.get("name")), tuple(str(a) for a in action.get("args", [])))
    return _text(action.name, action.args)


@functools.lru_cache(maxsize=8192)
def _text(name: str, args: tuple[str, ...]) -> str:
    """The text of one action (cached: every answer renders the whole remaining plan)."""
    shown = [a if string_safe(a) else _json_quote(a) for a in args]
    return f"{name}({', '.join(shown)})"


def _json_quote(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)


def trusted_plan(values: Iterable[Any] | None) -> tuple[Action, ...]:
    """A plan the service itself produced (the knowledge base's answer, a grounded and
    checked recovery) as Actions: well-formed ``{"name", "args"}`` items are taken as they
    are, without :func:`parse_action`'s checks of client input (every step converts the
    whole remaining plan); anything else still goes through :func:`parse_action`."""
    return tuple(trusted_action(a) for a in values or ())


_ACTION_KEYS = frozenset({"name", "args", "text"})


def trusted_action(value: Any, vocabulary: Vocabulary | None = None) -> Action:
    """One action the service produced (see :func:`trusted_plan`)."""
    if isinstance(value, Action):
        return value
    if isinstance(value, Mapping):
        name, args = value.get("name"), value.get("args")
        if (isinstance(name, str) and isinstance(args, list | tuple)
                and all(isinstance(x, str) for x in args) and set(value) <= _ACTION_KEYS):
            return Action(name, tuple(args))
    return parse_action(value, max_id_len=10**6, vocabulary=vocabulary)


def action_view(action: Action | Mapping[str, Any],
                vocabulary: Vocabulary | None = None) -> dict[str, Any]:
    """What the API returns for an action: ``{"name", "args", "text"}``."""
    act = trusted_action(action, vocabulary)
    return {"name": act.name, "args": list(act.args), "text": format_action(act)}
