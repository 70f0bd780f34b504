"""The knowledge base's errors reach HTTP by their *type* (``api/errors.py`` ``KB_ERRORS``),
and the KB's answers are parsed once into typed results (``recover.kb``)."""

from __future__ import annotations

import pytest

from recover import bridge
from recover.actions import Action
from recover.api.errors import KB_ERRORS, kb_error
from recover.kb import FailureResult, PlanCheck, Verdict


@pytest.mark.parametrize(("exc", "status", "code"), [
    (bridge.PrologBusy("queue full", retry_after_s=2.5), 503, "busy"),
    (bridge.PrologLimitExceeded("time limit exceeded"), 503, "kb_timeout"),
    (bridge.PrologUnavailable("no swipl"), 503, "kb_unavailable"),
    (bridge.PrologNotFound("no such session"), 404, "not_found"),
    (bridge.PrologBadRequest("unknown action"), 422, "invalid_input"),
    (bridge.PrologInternalError("operation failed: step"), 500, "knowledge_base_error"),
    (TimeoutError("a KB double timed out"), 503, "kb_timeout"),
    (ValueError("not an action"), 422, "invalid_input"),
    (RuntimeError("a bug"), 500, "knowledge_base_error"),
])
def test_each_kb_error_type_has_its_http_answer(exc: Exception, status: int, code: str) -> None:
    err = kb_error("step", exc)
    assert (err.status_code, err.code) == (status, code), err.message


def test_busy_says_when_to_retry() -> None:
    err = kb_error("step", bridge.PrologBusy("queue full", retry_after_s=2.5))
    assert err.headers == {"Retry-After": "3"} and err.details == {"retry_after_s": 3}


def test_the_mapping_is_by_type_not_by_name() -> None:
    """A subclass is mapped as its base whatever its name; a class merely *named* like a
    timeout is not a timeout (the old mapping matched ``"Timeout" in name``)."""

    class Slow(bridge.PrologLimitExceeded):
        pass

    class TimeoutLookingBug(Exception):
        pass

    class BusyLookingBug(Exception):
        pass

    assert kb_error("step", Slow("x")).code == "kb_timeout"
    assert kb_error("step", TimeoutLookingBug("x")).code == "knowledge_base_error"
    assert kb_error("step", BusyLookingBug("x")).code == "knowledge_base_error"
    assert all(isinstance(types, tuple) for types, _ in KB_ERRORS)


def test_refusals_prolog_reports_leave_the_state_unchanged() -> None:
    answer = '{"error": {"type": "bad_request", "message": "object ids are reserved"}}'
    with pytest.raises(bridge.PrologBadRequest) as err:
        bridge.PrologBridge.decode(answer)
    assert err.value.state_unchanged is True
    assert bridge.PrologLimitExceeded("Python stopped waiting").state_unchanged is False
    assert bridge.PrologBusy("queue full").state_unchanged is True


def test_a_verdict_is_parsed_once_into_typed_results() -> None:
    v = Verdict.from_json({
        "event": "e3",
        "failures": [{"class": "DroppingObjFailure", "categories": ["AgentFailure"],
                      "explanation": "the mug fell", "evidence": [{"event": "e3"}], "step": 0}],
        "recovery": {"strategy": "PickUpDroppedObject", "strategies": ["PickUpDroppedObject"],
                     "instruction": "pick it up", "validated": True, "reason": None,
                     "plan": [{"name": "pick_up", "args": ["mug,1"]}]},
        "bindings": {"breadsliced_1": "BreadSliced_3"},
    })
    assert v.event == "e3" and v.bindings == {"breadsliced_1": "BreadSliced_3"}
    assert v.failures == (FailureResult("DroppingObjFailure", ("AgentFailure",), "the mug fell",
                                        [{"event": "e3"}], 0),)
    assert v.recovery is not None and v.recovery.plan == (Action("pick_up", ("mug,1",)),)
    assert v.recovery.to_dict()["plan"] == [{"name": "pick_up", "args": ["mug,1"]}]
    clean = Verdict.from_json({"event": "e4", "failures": [], "recovery": None})
    assert (clean.failures, clean.recovery, clean.bindings) == ((), None, {})


def test_a_plan_check_repairs_only_with_a_validated_recovery() -> None:
    rec = {"strategy": "S", "instruction": "", "plan": [{"name": "pick_up", "args": ["m"]}],
           "reason": "why not"}
    assert PlanCheck.from_json({"failures": [], "recovery": {**rec, "validated": False}}
                               ).repaired_plan is None
    assert PlanCheck.from_json({"failures": [], "recovery": {**rec, "validated": True}}
                               ).repaired_plan == (Action("pick_up", ("m",)),)
    assert PlanCheck.from_json({"failures": [], "recovery": None}).repaired_plan is None
