"""The supervisors' page in headless Chromium, used as a person would: load the site's map, type
a rationale, check the extracted facts, confirm, and see the plan change."""

from __future__ import annotations

import json
import os
import shutil
import urllib.parse
from collections.abc import Iterator
from pathlib import Path

import pytest
from pydantic import SecretStr
from selenium import webdriver
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

from kg import OxigraphStore
from service.app import create_app
from service.settings import HttpSettings, Settings
from tests.service.live_server import LiveServer

REPO = Path(__file__).resolve().parents[2]
SITE_TTL = REPO / "examples" / "site" / "site.ttl"
SITE = "https://example.org/site/riverside#riverside"
TOKEN = "gui-token"


@pytest.fixture
def url() -> Iterator[str]:
    store = OxigraphStore()
    store.load(SITE_TTL)
    http = HttpSettings(token=SecretStr(TOKEN))
    with LiveServer(create_app(Settings(), http, store=store)) as live:
        yield live.url
    store.close()


def _settled(browser: webdriver.Chrome, goal: str) -> str | None:
    text: str = browser.find_element(By.ID, "status").text
    return text if text == goal or text.startswith("error") else None


def _state(browser: webdriver.Chrome, expr: str) -> object:
    return browser.execute_script(f"return JSON.stringify({expr});")


def test_supervisor_teaches_the_robot_and_the_plan_changes(
    browser: webdriver.Chrome, url: str, tmp_path: Path
) -> None:
    wait = WebDriverWait(browser, 120)
    browser.get(f"{url}/?site={urllib.parse.quote(SITE, safe='')}")
    status = wait.until(lambda b: _settled(b, "ready"))
    assert status == "ready"
    layers = json.loads(str(_state(browser, "window.intero.layers")))
    assert layers["rows"] > 0 and len(layers["cells"]) == layers["rows"]
    # The map is drawn: the canvas holds more than one colour.
    colours = browser.execute_script(
        "const c = document.getElementById('map').getContext('2d');"
        "const d = c.getImageData(0, 0, 512, 512).data; const s = new Set();"
        "for (let i = 0; i < d.length; i += 4 * 97) s.add(d[i] + ',' + d[i+1] + ',' + d[i+2]);"
        "return s.size;"
    )
    assert colours >= 3
    before = json.loads(str(_state(browser, "window.intero.plan.robots[0].path")))
    assert before[0] == [5, 20]

    browser.find_element(By.ID, "token").send_keys(TOKEN)
    text = "The corridor is muddy after the rain."
    browser.find_element(By.ID, "rationale").send_keys(text)
    browser.find_element(By.ID, "preview").click()
    wait.until(lambda b: b.find_element(By.ID, "facts-box").is_displayed())
    facts = [li.text for li in browser.find_elements(By.CSS_SELECTOR, "#facts li")]
    assert facts and "terrain" in facts[0], facts
    browser.find_element(By.ID, "confirm").click()
    assert wait.until(lambda b: _settled(b, "plan updated")) == "plan updated"
    after = json.loads(str(_state(browser, "window.intero.plan.robots[0].path")))
    assert after != before
    explanation = browser.find_element(By.ID, "explanation").text
    assert text in explanation

    # Two robots crossing the site, then a simulated run: the distance/alert chart is drawn.
    browser.find_element(By.ID, "start2").send_keys("50,30")
    browser.find_element(By.ID, "goal2").send_keys("5,30")
    browser.find_element(By.CSS_SELECTOR, "#plan-form button[type=submit]").click()
    wait.until(lambda b: b.execute_script("return window.intero.plan.robots.length") == 2)
    browser.find_element(By.ID, "simulate").click()
    assert wait.until(lambda b: _settled(b, "run done")) == "run done"
    series = json.loads(str(_state(browser, "window.intero.run.series")))
    assert list(series["distances_m"]) == ["robot-1|robot-2"]
    pair = series["distances_m"]["robot-1|robot-2"]
    assert len(pair) == len(series["t"]) > 10
    # They start (45, 10) cells apart on a 0.5 m grid, hypot = 23.05 m, and pass each other
    # 10 columns (5 m) apart, or closer where a path bends.
    assert abs(pair[0] - 23.05) < 0.3 and min(pair) < 6.0
    assert series["obstacle_m"] is not None and set(series["obstacle_m"]) == {"robot-1", "robot-2"}
    assert browser.execute_script("return window.intero.distanceLines") == 3
    ink = browser.execute_script(
        "const c = document.getElementById('distance').getContext('2d');"
        "const d = c.getImageData(0, 0, 512, 180).data; let n = 0;"
        "for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0) n++; return n;"
    )
    assert ink > 500, ink
    assert "alert(s)" in browser.find_element(By.ID, "run-summary").text
    shot = tmp_path / "gui.png"
    browser.save_screenshot(str(shot))
    assert shot.stat().st_size > 10_000
    keep = os.environ.get("INTERO_GUI_SCREENSHOT")  # where to keep it (docs, a closing note)
    if keep:
        shutil.copyfile(shot, keep)
