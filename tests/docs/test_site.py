"""The documentation site: it builds with Sphinx, warnings as errors, and reads at a desktop and a phone width.

The site is built from ``docs/`` into a temporary folder (as ``.ci/run`` does), then
headless Chromium shows the front page and one model page at 1280x800 and 600x900:
nothing may stick out sideways, and the navigation must show (furo's sidebar on a
wide window, its header with the menu button on a narrow one).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ..chromium import page_value, screenshot

ROOT = Path(__file__).resolve().parents[2]
SIZES = ((1280, 800), (600, 900))
PAGES = ("index.html", "models.html")

pytestmark = pytest.mark.slow  # a Sphinx build and 8 Chromium runs (about 30 s): .ci/run runs it after the README's

# what a page script measures: the page's own width, the right edge of the article's widest element that does
# not scroll in a box of its own, and which navigation is shown
_MEASURE = """
var d = document.documentElement, widest = 0, name = "";
function scrolls(e) {  // inside a box that scrolls sideways by itself (a code block, a wide table)
  for (var p = e.parentElement; p; p = p.parentElement) {
    var o = getComputedStyle(p).overflowX;
    if (o === "auto" || o === "scroll") { return true; }
  }
  return false;
}
document.querySelectorAll("article *").forEach(function (e) {
  var r = e.getBoundingClientRect();
  if (r.width > 0 && r.right > widest && !scrolls(e)) { widest = r.right; name = e.tagName + "." + e.className; }
});
function shown(selector) {
  var e = document.querySelector(selector);
  if (!e) { return 0; }
  var r = e.getBoundingClientRect(), s = getComputedStyle(e);
  var visible = s.display !== "none" && s.visibility !== "hidden" && r.height > 0 && r.right > 0;
  return visible ? r.width : 0;
}
var links = Array.from(document.querySelectorAll(".sidebar-tree a")).map(function (a) { return a.textContent.trim(); });
return {scrollWidth: d.scrollWidth, clientWidth: d.clientWidth, widest: widest, widestName: name,
        sidebar: shown(".sidebar-tree"), menuButton: shown(".mobile-header .nav-overlay-icon"), links: links};
"""


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site") / "html"
    done = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(ROOT / "docs"), str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    return out


def test_the_api_reference_holds_every_top_level_name(site: Path) -> None:
    import mdhcal

    text = (site / "api.html").read_text(encoding="utf-8")
    missing = [name for name in mdhcal.__all__ if name != "__version__" and f'id="mdhcal.{name}"' not in text]
    assert not missing, missing


@pytest.mark.parametrize("page", PAGES)
@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_a_page_fits_the_window_and_shows_its_navigation(site: Path, page: str, size: tuple[int, int]) -> None:
    width, height = size
    rgb = screenshot(site / page, width, height, site.parent)
    assert rgb.std() > 10  # a rendered page (text on a background), not a blank window
    found = page_value(site / page, width, height, site, _MEASURE)
    assert found["scrollWidth"] <= found["clientWidth"], found
    assert found["widest"] <= found["clientWidth"] + 0.5, found
    assert {"Getting started", "The models", "API reference"} <= set(found["links"]), found["links"]
    if width >= 1000:
        assert found["sidebar"] > 150 and found["menuButton"] == 0, found
    else:  # furo folds the sidebar into a drawer behind the header's menu button
        assert found["sidebar"] == 0 and found["menuButton"] > 0, found
    assert np.isfinite(rgb).all()
