"""Fixtures for the kitchen tests."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import pytest

from kitchen_helpers import scene_with
from recover_client.kitchen import EmbeddedKitchen


@pytest.fixture
def kitchen() -> Callable[..., EmbeddedKitchen]:
    """``kitchen(*items, overrides=..., faults=...)``: a reset EmbeddedKitchen on such a scene."""

    def make(*items: tuple[Any, ...], overrides: dict[str, Iterable[str]] | None = None,
             faults: list[dict[str, Any]] | None = None) -> EmbeddedKitchen:
        k = EmbeddedKitchen(faults=faults)
        k.reset({"id": "test", "scene": scene_with(*items, overrides=overrides)})
        return k

    return make
