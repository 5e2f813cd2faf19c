"""Suite-wide hooks and fixtures: the fault suite's rows are gathered across workers and written to
docs/results/faults.md; ``serve`` starts scripted OpenAI-compatible servers for the LLM and fault tests;
``browser`` is a real headless Chromium for the pages the commands write (it needs Debian's ``chromium``
and ``chromium-driver``, which ``.ci/run`` installs, and Selenium, the test extra; without them a test
that asks for it is skipped with the reason). Property tests run without Hypothesis's per-example deadline:
they assert behaviour, not timing, and a first example that loads compiled code on a loaded machine took 0.7 s
(tests that bound their examples' time say so in their own settings)."""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path

import pytest
from hypothesis import settings

sys.path.insert(0, str(Path(__file__).resolve().parent / "faults"))
sys.path.insert(0, str(Path(__file__).resolve().parent))  # figure_checks, shared by the figure tests
from fault_table import ROWS_ENV, write_if_complete

from satplanner.testing.llm_server import FakeLLMServer, Responder

settings.register_profile("satplanner", deadline=None)
settings.load_profile("satplanner")


@pytest.fixture
def serve() -> Iterator[object]:
    """``serve(responder, **kwargs)`` starts a :class:`FakeLLMServer`; all are stopped after the test."""
    with ExitStack() as servers:

        def start(responder: Responder, **kwargs: object) -> FakeLLMServer:
            return servers.enter_context(FakeLLMServer(responder, **kwargs))  # type: ignore[arg-type]

        yield start


CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")


@pytest.fixture
def browser():
    """A headless Chromium driven by Selenium, keeping the page's console (``browser.get_log("browser")``)."""
    if not (CHROMIUM and DRIVER):
        pytest.skip("needs Debian's chromium and chromium-driver (apt-get install chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver", reason="needs selenium (the test extra)")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    flags = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1300,900")
    for flag in flags:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield driver
    driver.quit()


def pytest_configure(config: pytest.Config) -> None:
    if not hasattr(config, "workerinput") and ROWS_ENV not in os.environ:  # the controller (or a plain run)
        os.environ[ROWS_ENV] = tempfile.mkdtemp(prefix="satplanner-faults-")
        config.stash[_OWNED] = True


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    config = session.config
    if hasattr(config, "workerinput") or not config.stash.get(_OWNED, False):
        return
    directory = Path(os.environ.pop(ROWS_ENV))
    if exitstatus == 0:
        write_if_complete(directory)
    shutil.rmtree(directory, ignore_errors=True)


_OWNED = pytest.StashKey[bool]()
