"""Steps and observations: the remaining plan, recoveries adopted, done, deviations."""

from __future__ import annotations

from fastapi.testclient import TestClient

from api_support import CupWorld, run_episode, scene, task


def test_a_clean_episode_succeeds_step_by_step(post) -> None:  # type: ignore[no-untyped-def]
    _, verdicts = run_episode(post, CupWorld())
    assert [v["step"] for v in verdicts] == [1, 2, 3, 4]
    assert all(v["status"] == "success" and v["failures"] == [] for v in verdicts)
    assert [len(v["remaining_plan"]) for v in verdicts] == [3, 2, 1, 0]
    assert [v["done"] for v in verdicts] == [False, False, False, True]
    assert verdicts[-1]["next_action"] is None


def test_a_drop_is_detected_and_the_recovery_becomes_the_plan(post) -> None:  # type: ignore[no-untyped-def]
    _, verdicts = run_episode(post, CupWorld(drop_at=3))
    drop = verdicts[2]
    assert drop["status"] == "failure" and not drop["done"]
    f = drop["failures"][0]
    assert f["class"] == "DroppingObjFailure" and "AgentFailure" in f["categories"]
    assert "cup_4" in f["explanation"] and f["evidence"]
    rec = drop["recovery"]
    assert rec["source"] == "symbolic" and rec["validated"] and rec["adopted"]
    assert rec["plan"] == drop["remaining_plan"]  # the recovery *is* the remaining plan
    assert drop["next_action"] == rec["plan"][0]
    assert verdicts[-1]["done"] and all(v["status"] == "success" for v in verdicts[3:])


def test_an_action_off_the_plan_is_a_deviation(client: TestClient, post) -> None:  # type: ignore[no-untyped-def]
    s = post("/v1/sessions", {"task": task(), "observation": CupWorld().observation()})
    v = post(f"/v1/sessions/{s['id']}/steps", {
        "action": "navigate_to_obj(sinkbasin_1)", "action_success": True,
        "observation": CupWorld().observation()})
    assert v["deviated"] is True and v["step"] == 1
    assert v["remaining_plan"] == s["remaining_plan"]  # nothing popped


def test_the_action_may_be_sent_in_either_form(post) -> None:  # type: ignore[no-untyped-def]
    s = post("/v1/sessions", {"task": task(), "observation": CupWorld().observation()})
    v = post(f"/v1/sessions/{s['id']}/steps", {"action": s["next_action"],  # as returned
                                               "observation": CupWorld().observation()})
    assert v["deviated"] is False and len(v["remaining_plan"]) == 3


def test_observations_answer_with_the_same_verdict_shape(post) -> None:  # type: ignore[no-untyped-def]
    s = post("/v1/sessions", {"task": task(), "observation": CupWorld().observation()})
    v = post(f"/v1/sessions/{s['id']}/observations", {"observation": CupWorld().observation()})
    assert set(v) >= {"step", "status", "failures", "recovery", "next_action", "remaining_plan",
                      "done"}
    assert v["step"] == 0 and v["status"] == "success"
    assert v["remaining_plan"] == s["remaining_plan"]


def test_an_observation_can_reveal_a_failure(post) -> None:  # type: ignore[no-untyped-def]
    world = CupWorld()
    sid, _ = run_episode(post, world, stop_after=2)  # the cup is held
    v = post(f"/v1/sessions/{sid}/observations",
             {"observation": scene("cup_4", ["on_top_of", "floor_1"], None),
              "sound": "ObjectDropSound"})
    assert v["status"] == "failure" and v["failures"]
    assert v["step"] == 2


def test_metrics_count_steps_failures_and_recoveries(client: TestClient, post) -> None:  # type: ignore[no-untyped-def]
    run_episode(post, CupWorld(drop_at=3))
    text = client.get("/metrics").text
    assert 'recover_failures_total{failure_class="DroppingObjFailure"}' in text
    assert 'recover_recoveries_total{source="symbolic",validated="true"}' in text
    assert 'recover_steps_total{kind="step"}' in text
    assert "recover_step_latency_seconds_bucket" in text and "recover_llm_cost_usd_total" in text


def test_llm_mode_without_an_llm_configured_falls_back_to_symbolic(post) -> None:  # type: ignore[no-untyped-def]
    """No RECOVER_LLM_MODEL / API base: the recovery is the symbolic one, and says why."""
    world = CupWorld(drop_at=3)
    s = post("/v1/sessions", {"task": task(), "observation": world.observation(), "mode": "llm"})
    assert s["mode"] == "llm"
    _, verdicts = run_episode(post, world, start=s)
    rec = verdicts[2]["recovery"]
    assert rec["source"] == "symbolic" and rec["validated"] and rec["plan"] and rec["adopted"]
    assert rec["reason"] and rec["llm"] == {"calls": 0, "tokens": 0, "cost_usd": 0.0}
    assert verdicts[-1]["done"]


def test_llm_mode_with_an_unreachable_llm_falls_back_to_symbolic(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """An LLM that does not answer (a dead loopback port) costs the robot nothing but time."""
    from api_support import make_settings
    from recover.api.app import create_app

    settings = make_settings(tmp_path, llm_api_base="http://127.0.0.1:9", llm_timeout_s=1,
                             llm_retries=0, llm_max_rounds=1, llm_model="openai/gpt-4o-mini")
    with TestClient(create_app(settings)) as c:
        def post(path, body):  # type: ignore[no-untyped-def]
            r = c.post(path, json=body)
            assert r.status_code < 300, r.text
            return r.json()

        world = CupWorld(drop_at=3)
        s = post("/v1/sessions", {"task": task(), "observation": world.observation(),
                                  "mode": "llm"})
        _, verdicts = run_episode(post, world, start=s)
    rec = verdicts[2]["recovery"]
    assert rec["source"] == "symbolic" and rec["validated"] and rec["plan"]
    assert rec["reason"]
    assert verdicts[-1]["done"]


def test_every_verdict_explains_the_step_or_the_failure_in_plain_language(post) -> None:  # type: ignore[no-untyped-def]
    _, verdicts = run_episode(post, CupWorld(drop_at=3))
    assert verdicts[0]["explanation"].startswith("I am going to")
    assert "cup" in verdicts[1]["explanation"]
    drop = verdicts[2]["explanation"]
    assert drop.startswith("Something went wrong") and "To fix it" in drop


def test_explanations_can_be_phrased_by_the_llm_and_are_paid_for(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """RECOVER_EXPLAIN_WITH_LLM: the LLM rephrases a failure's explanation and the session
    pays; a success is never delayed by an LLM call (issue 11, item 4): its explanation is
    the instant template."""
    from api_support import make_settings
    from recover.api.app import create_app
    from recover.testing import FakeLLMServer

    with FakeLLMServer(default="I dropped your cup; I will pick it up again.") as fake:
        settings = make_settings(tmp_path, explain_with_llm=True, llm_api_base=fake.url,
                                 llm_model="openai/gpt-4o", llm_retries=0)
        with TestClient(create_app(settings)) as c:
            def post(path, body):  # type: ignore[no-untyped-def]
                r = c.post(path, json=body)
                assert r.status_code < 300, r.text
                return r.json()

            s, verdicts = run_episode(post, CupWorld(drop_at=3))
            session = c.get(f"/v1/sessions/{s}").json()
    failed = [v for v in verdicts if v["status"] == "failure"]
    ok = [v for v in verdicts if v["status"] == "success"]
    assert failed and ok
    assert all(v["explanation"] == "I dropped your cup; I will pick it up again." for v in failed)
    assert all(v["explanation"] != "I dropped your cup; I will pick it up again." for v in ok)
    assert len(fake.requests) == len(failed)
    assert session["cost"]["llm_calls"] == len(failed) and session["cost"]["cost_usd"] > 0
