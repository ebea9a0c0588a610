"""Headless Chromium for the pixel and layout tests: screenshots and measured page sizes.

Tests call :func:`screenshot` (an RGB array of what a window of the given size
shows) or :func:`page_metrics` (numbers a script inside the page measured).
Both skip the test when Chromium is missing; ``.ci/run`` installs the Debian
packages ``chromium`` and ``chromium-driver``. Every run gets a fresh profile
and a dead proxy, so a page that fetched anything from the network would
render without it.
"""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
from pathlib import Path

import matplotlib.image
import numpy as np
import numpy.typing as npt
import pytest

_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--proxy-server=127.0.0.1:9",  # a dead proxy: any network fetch fails
)


def chromium() -> str:
    """The Chromium executable, or skip the test."""
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if found is None:
        pytest.skip("chromium is not installed (.ci/run installs the Debian packages chromium and chromium-driver)")
    return found


def _run(arguments: list[str], work: Path) -> subprocess.CompletedProcess[str]:
    command = [chromium(), *_FLAGS, f"--user-data-dir={work / 'chromium-profile'}", *arguments]
    return subprocess.run(command, capture_output=True, text=True, timeout=180, check=False)


def screenshot(page: Path, width: int, height: int, work: Path, budget_ms: int = 5000) -> npt.NDArray[np.int64]:
    """What a ``width`` x ``height`` window shows of ``page``: RGB 0..255, shape (height, width, 3)."""
    png = work / f"{page.stem}-{width}x{height}.png"
    result = _run(
        [f"--virtual-time-budget={budget_ms}", f"--window-size={width},{height}", f"--screenshot={png}", page.as_uri()],
        work,
    )
    assert png.is_file(), result.stderr[-2000:]
    rgb = np.round(matplotlib.image.imread(png)[..., :3] * 255).astype(np.int64)
    assert rgb.shape == (height, width, 3), rgb.shape
    return rgb


_PROBE = """
<script>
window.addEventListener("load", function () {
  setTimeout(function () {
    var d = document.documentElement, b = document.body;
    var m = {scrollWidth: Math.max(d.scrollWidth, b.scrollWidth), clientWidth: d.clientWidth,
             scrollHeight: Math.max(d.scrollHeight, b.scrollHeight), innerWidth: window.innerWidth};
    var widest = [];
    document.querySelectorAll("body *").forEach(function (e) {
      var r = e.getBoundingClientRect();
      if (r.right > d.clientWidth + 0.5) { widest.push(e.tagName + "." + e.className + ":" + Math.round(r.right)); }
    });
    m.overflowing = widest.slice(0, 20);
    var scrolling = [];
    document.querySelectorAll("body *").forEach(function (e) {
      if (e.scrollWidth > e.clientWidth + 1 && getComputedStyle(e).overflowX !== "visible") {
        scrolling.push(e.tagName + "." + e.className + ":" + e.scrollWidth + ">" + e.clientWidth);
      }
    });
    m.scrolling = scrolling.slice(0, 20);
    var pre = document.createElement("pre");
    pre.id = "mdhcal-probe";
    var mark = "MDHCAL-" + "PROBE";
    pre.textContent = mark + JSON.stringify(m) + mark;
    b.appendChild(pre);
  }, 100);
});
</script>
"""


def page_metrics(page: Path, width: int, height: int, work: Path) -> dict:
    """Sizes a script measures in ``page`` at a ``width`` x ``height`` window, after load.

    Returns ``scrollWidth``, ``clientWidth``, ``scrollHeight``, ``innerWidth`` [CSS px] and
    ``overflowing``: up to 20 elements whose right edge passes the window's, and
    ``scrolling``: up to 20 elements that scroll sideways inside the page. The page is
    copied with the probe script appended; the original is not touched.
    """
    probed = work / f"probed-{page.name}"
    probed.write_text(page.read_text(encoding="utf-8") + _PROBE, encoding="utf-8")
    size = f"--window-size={width},{height}"
    result = _run(["--virtual-time-budget=5000", size, "--dump-dom", probed.as_uri()], work)
    found = re.search(r"MDHCAL-PROBE(.*?)MDHCAL-PROBE", result.stdout, re.DOTALL)
    assert found, (result.stdout[-1000:], result.stderr[-2000:])
    return json.loads(html.unescape(found.group(1)))


def page_value(page: Path, width: int, height: int, work: Path, body: str) -> object:
    """The JSON value a script returns inside ``page`` at a ``width`` x ``height`` window, after load.

    ``body`` is the body of a JavaScript function run 100 ms after load; what it returns
    (JSON-able) is returned here. The page is copied with the script appended.
    """
    script = (
        '<script>window.addEventListener("load", function () { setTimeout(function () {'
        f" var value = (function () {{ {body} }})();"
        ' var pre = document.createElement("pre"); var mark = "MDHCAL-" + "VALUE";'
        " pre.textContent = mark + JSON.stringify(value) + mark; document.body.appendChild(pre);"
        " }, 100); });</script>"
    )
    probed = work / f"valued-{page.name}"
    probed.write_text(page.read_text(encoding="utf-8") + script, encoding="utf-8")
    result = _run(
        ["--virtual-time-budget=5000", f"--window-size={width},{height}", "--dump-dom", probed.as_uri()], work
    )
    found = re.search(r"MDHCAL-VALUE(.*?)MDHCAL-VALUE", result.stdout, re.DOTALL)
    assert found, (result.stdout[-1000:], result.stderr[-2000:])
    return json.loads(html.unescape(found.group(1)))
