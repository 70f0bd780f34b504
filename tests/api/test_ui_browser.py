"""The timeline page in a real browser: headless Debian Chromium driven by selenium.

A real ``recover serve`` runs in a subprocess on a free port; the episode of test_ui.py
(our own bowl scene) is posted over HTTP; Chromium loads ``/ui/``, follows the link to the
session, checks what the page shows (the failure, the recovery, the scene graph, choosing
another step) and saves a screenshot — into pytest's temporary directory, and also to
``$RECOVER_UI_SCREENSHOT`` when set (that is how ``docs/ui-timeline.png`` was made).

``make test`` installs the browser (``apt-get install chromium chromium-driver``) and
selenium (the ``test`` extra). Selenium is pointed at ``/usr/bin/chromedriver`` and
``/usr/bin/chromium`` explicitly, so Selenium Manager never tries to download a driver.
Skipped, with the reason, only where no browser could be installed.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from test_ui import STEPS, TASK, _scene

from ux_support import running_server

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")


def _browser_or_skip() -> Any:
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    if missing:
        pytest.skip(f"no browser here ({', '.join(missing)} missing): `apt-get install "
                    "chromium chromium-driver` (make test does it) to run the browser test")
    try:
        from selenium import webdriver
    except ImportError:
        pytest.skip("selenium is not installed: pip install -e '.[test]' (make test does it)")
    return webdriver


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A real `recover serve` on 127.0.0.1 (its own database), stopped at the end."""
    with running_server(tmp_path_factory.mktemp("ui-server")) as (url, _log):
        yield url


def test_timeline_page_in_chromium(server: str, tmp_path: Path) -> None:
    webdriver = _browser_or_skip()
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By

    with httpx.Client(base_url=server, timeout=30) as http:
        s = http.post("/v1/sessions", json={
            "task": TASK, "observation": _scene(["on_top_of", "shelf_2"], None)}).json()
        verdicts = [http.post(f"/v1/sessions/{s['id']}/steps", json=b).json() for b in STEPS]
    sid, drop = s["id"], verdicts[2]
    assert drop["status"] == "failure" and drop["recovery"]["plan"]

    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    profile = tempfile.mkdtemp(prefix="recover-chromium-")
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-dev-shm-usage", f"--user-data-dir={profile}",
                 "--window-size=1400,1300"):
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)), options=opts)
    try:
        driver.set_page_load_timeout(30)
        driver.get(f"{server}/ui/")
        assert "sessions" in driver.title
        driver.find_element(By.LINK_TEXT, sid).click()
        assert driver.find_element(By.ID, "task").text == TASK["name"]
        assert driver.find_element(By.ID, "session-id").text == sid
        rows = driver.find_elements(By.CSS_SELECTOR, "#timeline tbody tr[data-seq]")
        assert [r.get_attribute("data-seq") for r in rows] == ["0", "1", "2", "3"]
        third = rows[3]
        assert "failure" in third.get_attribute("class")
        assert "navigate_to_obj(sinkbasin_5)" in third.text and "ObjectDropSound" in third.text
        body = driver.find_element(By.TAG_NAME, "main").text
        for f in drop["failures"]:
            assert f["class"] in body
        assert drop["recovery"]["strategy"] in body
        # the scene graph is drawn: a box for every object of the last observation
        svg = driver.find_element(By.ID, "scene-graph")
        ids = {g.get_attribute("data-id") for g in svg.find_elements(By.CSS_SELECTOR, "g.node")}
        assert {"bowl_9", "floor_3", "sinkbasin_5", "robot_gripper"} <= ids
        assert svg.size["width"] > 300 and svg.size["height"] > 80
        shot = tmp_path / "ui-timeline.png"
        driver.save_screenshot(str(shot))
        assert shot.stat().st_size > 10_000
        if os.environ.get("RECOVER_UI_SCREENSHOT"):
            shutil.copy(shot, os.environ["RECOVER_UI_SCREENSHOT"])
        # choosing step 2 draws its scene: the bowl is in the gripper
        rows[2].find_element(By.LINK_TEXT, "show").click()
        gripper = driver.find_element(By.CSS_SELECTOR, '#scene-graph g.node[data-id="robot_gripper"]')
        assert "holds bowl_9" in gripper.text
        assert "chosen" in driver.find_element(
            By.CSS_SELECTOR, '#timeline tr[data-seq="2"]').get_attribute("class")
        # the playground links to the pages
        driver.get(f"{server}/docs")
        for _ in range(50):
            links = driver.find_elements(By.CSS_SELECTOR, 'a[href="/ui/"]')
            if links:
                break
            time.sleep(0.2)
        assert links, "the /docs page does not link to /ui/"
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
