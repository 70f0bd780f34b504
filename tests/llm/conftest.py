"""Fixtures of the LLM tests: the fake KB, the fake LLM server, the (real) embedding model.

The embedding model is loaded once per test session (``embedder``) and shared: loading it costs
seconds (torch import), encoding a scene's actions a fraction of one. Tests that use it are
skipped with a clear reason when the ``llm`` extra is not installed.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
os.environ["LITELLM_LOCAL_MODEL_COST_MAP"] = "True"
sys.path.insert(0, str(Path(__file__).parent))

from llm_fakes import FakeKB
from recover.testing import FakeLLMServer


class ExplodingEmbedder:
    """An embedder that fails the test if anything asks it to encode."""

    calls = 0

    def encode(self, sentences: Any) -> Any:
        ExplodingEmbedder.calls += 1
        raise AssertionError(f"embeddings were used for {list(sentences)[:3]!r}")


@pytest.fixture(scope="session")
def embedder() -> Any:
    """The real all-MiniLM-L6-v2 model, loaded once for the whole test session."""
    pytest.importorskip("sentence_transformers", reason="the llm extra is not installed")
    from recover.llm.grounding import get_embedder

    return get_embedder()


@pytest.fixture
def kb() -> FakeKB:
    return FakeKB()


@pytest.fixture
def fake_llm() -> Iterator[FakeLLMServer]:
    with FakeLLMServer() as server:
        yield server


@pytest.fixture
def exploding_embedder() -> ExplodingEmbedder:
    return ExplodingEmbedder()


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Silence third-party import chatter that litellm triggers lazily inside a test.

    ``recover.llm.client`` installs the same filters process-wide, but pytest restores the
    warning filters after each test, so the test that first imports litellm would show them.
    """
    here = Path(__file__).parent
    for item in items:
        if here in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.filterwarnings(
                "ignore:The opentelemetry._logs module is deprecated:DeprecationWarning"))
            item.add_marker(pytest.mark.filterwarnings(
                "ignore:.*using the `ReadOnly` qualifier:UserWarning"))
