"""animkit batch report (issue 16 item 5): the page opened in a real headless Chromium (Debian's chromium +
chromium-driver, driven by selenium), its numbers checked against the manifest and its thumbnails against
the PNGs animkit rendered."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from animkit.cli import main
from test_batch import EXPECTED, build_corpus

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
CHROMEDRIVER = shutil.which("chromedriver")


@pytest.fixture
def browser():
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium not installed: pip install 'animkit[test]'")
    if CHROMIUM is None or CHROMEDRIVER is None:
        pytest.skip("no headless browser: apt-get install chromium chromium-driver (tools/install-test-deps.sh does)")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--allow-file-access-from-files"):
        options.add_argument(flag)
    from selenium.webdriver.chrome.service import Service

    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)
    yield driver
    driver.quit()


@pytest.fixture
def converted(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    pytest.importorskip("dask.distributed", reason="dask not installed: pip install 'animkit[batch]'")
    out = tmp_path / "out"
    assert main(["batch", "convert", str(build_corpus(tmp_path)), str(out), "--to", "glb", "--in-process", "--quiet"]) == 0
    capsys.readouterr()
    return out


def test_report_page_in_a_headless_browser(gl: None, converted: Path, browser, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image
    from selenium.webdriver.common.by import By

    assert main(["batch", "report", str(converted), "--size", "96", "--quiet"]) == 0
    done = len(EXPECTED) - 2
    assert capsys.readouterr().out.strip() == (f"wrote {converted / 'animkit-batch.html'}: {len(EXPECTED)} models, "
                                               f"2 failures, {done} thumbnails")
    browser.get((converted / "animkit-batch.html").as_uri())
    assert browser.title == "animkit batch report: out"
    cells = {c.get_attribute("data-key"): c.text for c in browser.find_elements(By.CSS_SELECTOR, "#summary td")}
    assert cells == {"models": str(len(EXPECTED)), "done": str(done), "failed": "2",
                     "unfinished (in flight when a run stopped)": "0", "failed: FormatError": "2"}
    failures = [[td.text for td in tr.find_elements(By.TAG_NAME, "td")]
                for tr in browser.find_elements(By.CSS_SELECTOR, "#failures tbody tr")]
    assert [f[:2] for f in failures] == [["pak0.pk3/models/broken.md2", "FormatError"], ["sub/bad.md2", "FormatError"]]
    assert all("byte 0: MD2 header" in f[2] for f in failures)
    cards = browser.find_elements(By.CSS_SELECTOR, "#models figure")
    assert [c.get_attribute("data-source") for c in cards] == [e[0] for e in EXPECTED]
    images = browser.find_elements(By.CSS_SELECTOR, "#models figure img")
    assert len(images) == done
    for img in images:  # loaded by the browser, at the size rendered
        assert browser.execute_script("return arguments[0].complete && arguments[0].naturalWidth", img) == 96
        assert browser.execute_script("return arguments[0].naturalHeight", img) == 96
        png = np.asarray(Image.open(converted / img.get_attribute("src").split("/out/", 1)[1]).convert("L"), dtype=float)
        assert png.std() > 5.0  # a model on the ground, not a blank frame
    assert not browser.find_elements(By.ID, "thumbnail-note")
    shot = browser.get_screenshot_as_png()
    assert shot[:8] == b"\x89PNG\r\n\x1a\n"

    assert main(["batch", "report", str(converted)]) == 2  # the page exists: --force
    assert "pass --force" in capsys.readouterr().err
    assert main(["batch", "report", str(converted), "--no-thumbnails", "--force", "--quiet"]) == 0
    browser.get((converted / "animkit-batch.html").as_uri())
    assert browser.find_element(By.ID, "thumbnail-note").text == "thumbnails left out (--no-thumbnails)"
    assert not browser.find_elements(By.CSS_SELECTOR, "#models img")


def test_report_without_rendering_says_so(converted: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("moderngl", reason="moderngl not installed: pip install 'animkit[render]'")
    import animkit.render.context

    monkeypatch.setattr(animkit.render.context, "unavailable_reason", lambda: "no OpenGL here")
    assert main(["batch", "report", str(converted), "--json"]) == 0
    import json

    report = json.loads(capsys.readouterr().out)
    assert report["thumbnails"] == 0 and report["done"] == len(EXPECTED) - 2 and report["failed"] == 2
    assert report["thumbnail_note"] == "thumbnails left out: rendering is not available here (no OpenGL here)"
    page = (converted / "animkit-batch.html").read_text()
    assert "rendering is not available here (no OpenGL here)" in page and "<img" not in page
