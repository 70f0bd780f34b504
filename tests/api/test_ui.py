"""The /ui timeline pages, read as HTML (the real-browser test is test_ui_browser.py).

The episode is one of our own (a bowl carried to a sink, dropped on the way; ids that none
of the 12 tasks use), posted through the public API; the page must show what the API said.
"""

from __future__ import annotations

import re
from typing import Any

from fastapi.testclient import TestClient

from api_support import make_settings
from recover.api.app import create_app
from recover.api.ui import scene_svg


def _scene(bowl_at: list[str] | None, held: str | None, extra: list[list[str]] = ()) -> dict:
    objects = [
        {"id": "bowl_9", "class": "Bowl", "states": ["clean", "empty"]},
        {"id": "shelf_2", "class": "Shelf", "states": []},
        {"id": "sinkbasin_5", "class": "SinkBasin", "states": []},
        {"id": "faucet_5", "class": "Faucet", "states": ["toggled_off"]},
        {"id": "floor_3", "class": "Floor", "states": []},
        {"id": "countertop_8", "class": "CounterTop", "states": []},
    ]
    triples = [["sinkbasin_5", "on_top_of", "countertop_8"], ["faucet_5", "near", "sinkbasin_5"],
               *extra]
    if bowl_at:
        triples.append(["bowl_9", *bowl_at])
    triples.append([held or "nothing", "inside", "robot_gripper"])
    return {"objects": objects, "triples": triples}


TASK = {
    "name": "Bowl to the sink",
    "goal": "The bowl is in the sink basin.",
    "success": {"triples": [["bowl_9", "inside", "sinkbasin_5"]]},
    "plan": ["navigate_to_obj(bowl_9)", "pick_up(bowl_9)", "navigate_to_obj(sinkbasin_5)",
             "put_in(bowl_9, sinkbasin_5)"],
}

STEPS = [
    {"action": "navigate_to_obj(bowl_9)", "observation": _scene(["on_top_of", "shelf_2"], None)},
    {"action": "pick_up(bowl_9)", "sound": "PickUpObjectSound",
     "observation": _scene(None, "bowl_9")},
    {"action": "navigate_to_obj(sinkbasin_5)", "sound": "ObjectDropSound",
     "observation": _scene(["on_top_of", "floor_3"], None)},
]


def run_episode(post: Any) -> tuple[str, list[dict[str, Any]]]:
    """Create the session and post the three steps; returns (id, verdicts)."""
    s = post("/v1/sessions", {"task": TASK, "observation": _scene(["on_top_of", "shelf_2"],
                                                                    None)})
    verdicts = [post(f"/v1/sessions/{s['id']}/steps", body) for body in STEPS]
    return s["id"], verdicts


def test_timeline_page_shows_what_the_api_said(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with TestClient(create_app(make_settings(tmp_path))) as c:
        def post(path: str, body: dict) -> dict:
            r = c.post(path, json=body)
            assert r.status_code in (200, 201), r.text
            return r.json()

        sid, verdicts = run_episode(post)
        drop = verdicts[2]
        assert drop["status"] == "failure"
        page = c.get(f"/ui/sessions/{sid}")
        assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
        html = page.text
        # no external assets: nothing is loaded from anywhere but this page
        assert not re.search(r'(src|href)="https?://', html)
        assert "<script" not in html
        assert "Bowl to the sink" in html and sid in html
        for f in drop["failures"]:
            assert f["class"] in html
            assert f["explanation"].split(":")[0].replace("'", "&#x27;") in html
        assert drop["recovery"]["strategy"] in html
        for a in drop["recovery"]["plan"]:
            assert a["text"] in html
        # the default scene is the last step's: the bowl on the floor, named in the evidence
        assert 'id="scene-graph"' in html
        assert re.search(r'data-id="bowl_9"><title>[^<]*</title><rect[^>]*stroke="#cf222e"', html)
        # choosing step 2: the gripper holds the bowl
        html2 = c.get(f"/ui/sessions/{sid}?step=2").text
        assert "holds bowl_9" in html2
        assert "holds bowl_9" not in html
        # the list page links to it
        listing = c.get("/ui/").text
        assert f'href="/ui/sessions/{sid}"' in listing
        # an unknown session is a 404 page, not a 500
        missing = c.get("/ui/sessions/no-such-session")
        assert missing.status_code == 404 and "no session" in missing.text
        # /docs links to the pages
        assert "/ui/" in c.get("/openapi.json").json()["info"]["description"]


def test_client_strings_are_escaped() -> None:
    svg = scene_svg({"objects": [{"id": "<script>x</script>", "class": "Mug",
                                  "states": ["dirty"]}],
                     "triples": [["<script>x</script>", "on_top_of", "table\"1"]]})
    assert "<script>" not in svg and "&lt;script&gt;" in svg
    assert 'data-id="table&quot;1"' in svg


def test_scene_layout_hangs_objects_under_their_receptacles() -> None:
    svg = scene_svg({"objects": [{"id": "a", "class": "Apple", "states": []},
                                 {"id": "b", "class": "Bowl", "states": []},
                                 {"id": "t", "class": "DiningTable", "states": []},
                                 {"id": "c", "class": "Chair", "states": []}],
                     "triples": [["a", "inside", "b"], ["b", "on_top_of", "t"],
                                 ["c", "blocking", "t"], ["t", "inside", "a"]]})  # a cycle
    ys = {m[0]: int(m[1]) for m in re.findall(r'data-id="(\w)"><title>[^<]*</title><rect x="\d+" '
                                              r'y="(\d+)"', svg)}
    assert ys["t"] < ys["b"] < ys["a"]          # table, bowl on it, apple in the bowl
    assert 'class="rel rel-blocking"' in svg    # the other relations are arrows


def test_ui_requires_the_key_when_one_is_set(tmp_path) -> None:  # type: ignore[no-untyped-def]
    settings = make_settings(tmp_path, api_key="s3cret")
    with TestClient(create_app(settings)) as c:
        assert c.get("/ui/").status_code == 401
        assert c.get("/ui/?key=wrong").status_code == 401
        ok = c.get("/ui/?key=s3cret")
        assert ok.status_code == 200
        assert c.get("/ui/", headers={"X-API-Key": "s3cret"}).status_code == 200
