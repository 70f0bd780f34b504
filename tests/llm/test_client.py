"""The litellm client: text, usage, cost from the local price map, retries, timeouts, budget."""

from __future__ import annotations

import pytest

pytest.importorskip("litellm", reason="the llm extra is not installed")

import litellm

from recover.llm.client import (
    Budget,
    BudgetExceeded,
    LLMCallFailed,
    LLMClient,
    LLMConfig,
    UsageTotals,
)
from recover.testing import FakeLLMServer, FakeReply

MSGS = [{"role": "user", "content": "Say the plan."}]
pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # pydantic noise on garbage replies


def _price(model: str, prompt: int, completion: int) -> float:
    p, c = litellm.cost_per_token(model=model, prompt_tokens=prompt, completion_tokens=completion)
    return p + c


def test_mock_response_gives_text_usage_and_cost() -> None:
    client = LLMClient(LLMConfig(model="gpt-4o", mock_response="pick_up(mug_1)"))
    reply = client.complete(MSGS)
    assert reply.text == "pick_up(mug_1)"
    assert reply.usage.prompt_tokens > 0 and reply.usage.completion_tokens > 0
    assert reply.cost_known
    assert reply.cost_usd == pytest.approx(
        _price("gpt-4o", reply.usage.prompt_tokens, reply.usage.completion_tokens))
    assert client.budget.spent_usd == pytest.approx(reply.cost_usd)


def test_mock_response_sequence_and_callable() -> None:
    seq = LLMClient(LLMConfig(model="gpt-4o", mock_response=["a", "b"]))
    assert [seq.complete(MSGS).text for _ in range(3)] == ["a", "b", "b"]
    echo = LLMClient(LLMConfig(model="gpt-4o", mock_response=lambda m: m[-1]["content"].upper()))
    assert echo.complete(MSGS).text == "SAY THE PLAN."


def test_fake_server_request_shape_and_cost_from_local_map(fake_llm: FakeLLMServer) -> None:
    fake_llm.push("navigate_to_obj(mug_1)")
    client = LLMClient(LLMConfig(model="openai/gpt-4o", api_base=fake_llm.url, timeout_s=5))
    reply = client.complete(MSGS)
    req = fake_llm.completion_requests[0].json
    assert req is not None
    assert req["model"] == "gpt-4o" and req["temperature"] == 0 and req["messages"] == MSGS
    assert reply.text == "navigate_to_obj(mug_1)"
    assert reply.cost_known and reply.cost_usd > 0
    assert reply.cost_usd == pytest.approx(
        _price("gpt-4o", reply.usage.prompt_tokens, reply.usage.completion_tokens))


def test_unknown_model_costs_zero_and_says_so(fake_llm: FakeLLMServer) -> None:
    fake_llm.push("ok")
    client = LLMClient(LLMConfig(model="openai/my-local-llama", api_base=fake_llm.url))
    reply = client.complete(MSGS)
    assert reply.cost_usd == 0.0 and reply.cost_known is False
    assert reply.note is not None and "no price" in reply.note
    assert UsageTotals.of(client.records).unknown_cost


@pytest.mark.parametrize("error", [FakeReply.error(500), FakeReply.error(429),
                                   FakeReply.error(503), FakeReply.garbage()])
def test_transient_errors_are_retried(fake_llm: FakeLLMServer, error: FakeReply) -> None:
    fake_llm.push(error, "pick_up(mug_1)")
    client = LLMClient(LLMConfig(model="openai/gpt-4o", api_base=fake_llm.url, max_retries=2,
                                 retry_backoff_s=0))
    reply = client.complete(MSGS)
    assert reply.text == "pick_up(mug_1)" and reply.attempts == 2
    assert len(fake_llm.completion_requests) == 2, "exactly one visible retry, no hidden SDK retries"
    assert [r.ok for r in client.records] == [False, True]
    totals = UsageTotals.of(client.records)
    assert totals.calls == 1 and totals.failed_attempts == 1


def test_timeout_gives_up_after_the_retries(fake_llm: FakeLLMServer) -> None:
    fake_llm.push(FakeReply.timeout(3), FakeReply.timeout(3))
    client = LLMClient(LLMConfig(model="openai/gpt-4o", api_base=fake_llm.url, timeout_s=0.4,
                                 max_retries=1, retry_backoff_s=0))
    with pytest.raises(LLMCallFailed) as info:
        client.complete(MSGS)
    assert info.value.kind == "timeout" and info.value.attempts == 2
    assert client.cost_usd == 0.0


def test_auth_errors_are_not_retried(fake_llm: FakeLLMServer) -> None:
    fake_llm.push(FakeReply.error(401), "never sent")
    client = LLMClient(LLMConfig(model="openai/gpt-4o", api_base=fake_llm.url, max_retries=3,
                                 retry_backoff_s=0))
    with pytest.raises(LLMCallFailed) as info:
        client.complete(MSGS)
    assert info.value.kind == "auth" and len(fake_llm.completion_requests) == 1


def test_budget_refuses_calls_once_exceeded(fake_llm: FakeLLMServer) -> None:
    fake_llm.set_responder(lambda req: "pick_up(mug_1)")
    budget = Budget(limit_usd=0.0005)
    client = LLMClient(LLMConfig(model="openai/gpt-4o", api_base=fake_llm.url), budget=budget)
    calls = 0
    with pytest.raises(BudgetExceeded) as info:
        for _ in range(100):
            client.complete(MSGS)
            calls += 1
    assert calls >= 1
    assert budget.spent_usd >= budget.limit_usd
    assert len(fake_llm.completion_requests) == calls, "the refused call never reached the server"
    assert info.value.budget_usd == 0.0005
    # one call can overshoot the cap by at most its own price
    assert budget.spent_usd - budget.limit_usd <= max(r.cost_usd for r in client.records)


def test_budget_already_spent_makes_no_request(fake_llm: FakeLLMServer) -> None:
    client = LLMClient(LLMConfig(model="openai/gpt-4o", api_base=fake_llm.url),
                       budget=Budget(limit_usd=5.0, spent_usd=5.0))
    with pytest.raises(BudgetExceeded):
        client.complete(MSGS)
    assert fake_llm.requests == []


def test_config_from_settings() -> None:
    from recover.settings import Settings

    s = Settings(llm_model="openai/gpt-4o", llm_api_base="http://127.0.0.1:9/v1",
                 llm_budget_usd=1.5, llm_timeout_s=7)
    cfg = LLMConfig.from_settings(s, max_retries=0)
    assert (cfg.model, cfg.api_base, cfg.budget_usd, cfg.timeout_s, cfg.max_retries) == (
        "openai/gpt-4o", "http://127.0.0.1:9/v1", 1.5, 7.0, 0)
    assert cfg.temperature == 0.0
