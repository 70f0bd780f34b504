"""The client's response types (``recover_client.client`` TypedDicts) match the server's
response models (``recover.api.schemas``) field for field.

The shapes exist twice — pydantic models on the server, TypedDicts for the client's users —
and had drifted (``Failure`` lacked ``depth``). This walks every TypedDict of the client
module: each must be paired with its model below, and its keys must be exactly the JSON keys
the model produces (aliases such as ``class`` and computed fields such as ``created_at_iso``
included), so adding a field on one side only fails here.
"""

from __future__ import annotations

import typing
from typing import Any

import pytest
from pydantic import BaseModel

from recover.api import schemas
from recover_client import client

#: client TypedDict name → the response model it describes.
PAIRS: dict[str, type[BaseModel]] = {
    "Action": schemas.ActionOut,
    "Failure": schemas.FailureOut,
    "LLMUsage": schemas.LLMUsageOut,
    "Recovery": schemas.RecoveryOut,
    "PlanCheck": schemas.PlanCheckOut,
    "Session": schemas.SessionOut,
    "SessionDetail": schemas.SessionDetailOut,
    "Verdict": schemas.VerdictOut,
}


def _typed_dicts() -> dict[str, Any]:
    return {name: obj for name, obj in vars(client).items()
            if typing.is_typeddict(obj) and obj.__module__ == client.__name__}


def json_keys(model: type[BaseModel]) -> set[str]:
    """The keys of the model's JSON output: serialization aliases and computed fields."""
    return set(model.model_json_schema(mode="serialization")["properties"])


def test_every_client_typeddict_has_a_model() -> None:
    found = set(_typed_dicts())
    assert found == set(PAIRS), (
        f"TypedDicts without a model here: {sorted(found - set(PAIRS))}; "
        f"pairs without a TypedDict: {sorted(set(PAIRS) - found)}")


@pytest.mark.parametrize("name", sorted(PAIRS))
def test_client_typeddict_has_exactly_the_model_fields(name: str) -> None:
    td = _typed_dicts()[name]
    keys = set(typing.get_type_hints(td))
    expected = json_keys(PAIRS[name])
    assert keys == expected, (
        f"{name}: missing {sorted(expected - keys)}, extra {sorted(keys - expected)} "
        f"compared with {PAIRS[name].__name__}")


def test_the_check_fails_on_a_drifted_type() -> None:
    """The comparison itself can fail: a TypedDict without a model field is caught."""
    class Partial(typing.TypedDict):
        name: str
        args: list[str]

    assert set(typing.get_type_hints(Partial)) != json_keys(schemas.ActionOut)
