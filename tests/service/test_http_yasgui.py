"""YASGUI (vendored, unchanged) at ``/yasgui`` in headless Chromium: a query typed and run there
shows the store's answer."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from selenium import webdriver
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

from kg import OxigraphStore
from service.app import create_app
from service.settings import Settings
from tests.service.live_server import LiveServer

E = "http://example.org/yasgui/"
QUERY = f"SELECT ?name WHERE {{ ?s <{E}name> ?name }} ORDER BY ?name"


@pytest.fixture
def url() -> Iterator[str]:
    store = OxigraphStore()
    store.load(
        f'<{E}a> <{E}name> "Ana Quarry" . <{E}b> <{E}name> "Bo Gantry" .',
        format="turtle",
        graph=f"{E}g",
    )
    with LiveServer(create_app(Settings(), store=store)) as live:
        yield live.url
    store.close()


def test_a_query_run_from_yasgui_shows_the_answer(browser: webdriver.Chrome, url: str) -> None:
    wait = WebDriverWait(browser, 60)
    browser.get(f"{url}/yasgui")
    wait.until(lambda b: b.execute_script("return !!(window.yasgui && window.yasgui.getTab())"))
    endpoint = browser.execute_script("return window.yasgui.getTab().getEndpoint()")
    assert endpoint == f"{url}/sparql"
    browser.execute_script("window.yasgui.getTab().getYasqe().setValue(arguments[0]);", QUERY)
    # As a person would: press YASQE's run button.
    browser.find_element(By.CSS_SELECTOR, ".yasqe_queryButton").click()
    table = wait.until(
        lambda b: next(
            (e for e in b.find_elements(By.CSS_SELECTOR, ".yasr table") if "Bo Gantry" in e.text),
            None,
        )
    )
    text = table.text
    assert "Ana Quarry" in text and text.index("Ana Quarry") < text.index("Bo Gantry")
    assert "2 results" in browser.find_element(By.CSS_SELECTOR, ".yasr").text
