"""schemathesis against /openapi.json: whatever it generates, never a 5xx.

A small bounded run stays in the default suite (a few examples per operation, no shrinking
beyond a bound); ``-m heavy`` runs a longer one.
"""

from __future__ import annotations

import atexit
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
import schemathesis
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, Phase, settings
from schemathesis.checks import not_a_server_error

from api_support import make_settings
from recover.api.app import create_app

_TMP = Path(tempfile.mkdtemp(prefix="recover-fuzz-"))
atexit.register(shutil.rmtree, _TMP, True)
APP = create_app(make_settings(_TMP))
schema = schemathesis.openapi.from_asgi("/openapi.json", APP)


@pytest.fixture(scope="module", autouse=True)
def _lifespan() -> Iterator[None]:
    """Start the app's lifespan (KB, store) once; schemathesis then calls the same app."""
    with TestClient(APP):
        yield


_COMMON = {"deadline": None, "derandomize": True, "database": None,
           "suppress_health_check": list(HealthCheck),
           "phases": [Phase.explicit, Phase.generate]}


@schema.parametrize()
@settings(max_examples=8, **_COMMON)  # type: ignore[arg-type]
def test_no_server_errors(case: schemathesis.Case) -> None:
    case.call_and_validate(checks=[not_a_server_error])


@pytest.mark.heavy
@schema.parametrize()
@settings(max_examples=200, **_COMMON)  # type: ignore[arg-type]
def test_no_server_errors_long(case: schemathesis.Case) -> None:
    case.call_and_validate(checks=[not_a_server_error])
