"""The report page in a real headless browser (Debian's ``chromium``).

Two runs of the browser on a report of a synthetic robustness store: a
screenshot of ``index.html`` must be a non-blank PNG, and ``--dump-dom`` of a
copy of the page with a test-only script (the page has none) must show that
every figure decoded (``img.complete && img.naturalWidth > 0``). Skipped
when ``chromium`` is missing, unless ``PANTOBENCH_REQUIRE_BROWSER=1`` (CI),
which turns the skip into a failure.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest
from test_report import fake_store

from pantobench.reporting import study as report

# test-only: report, into the DOM, whether each image decoded
PROBE = """<script>
window.addEventListener("load", () => {
  const imgs = Array.from(document.images);
  const out = document.createElement("pre");
  out.id = "probe";
  out.textContent = JSON.stringify(imgs.map(i => i.complete && i.naturalWidth > 0));
  document.body.appendChild(out);
});
</script>"""


@pytest.fixture
def chromium():
    path = shutil.which("chromium")
    if path is None:
        if os.environ.get("PANTOBENCH_REQUIRE_BROWSER") == "1":
            pytest.fail("chromium not found and PANTOBENCH_REQUIRE_BROWSER=1")
        pytest.skip("chromium not installed")
    return path


def _run(chromium, tmp_path, *args) -> subprocess.CompletedProcess:
    cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=True)


def test_page_renders_and_every_figure_decodes(chromium, tmp_path):
    import matplotlib.image

    index = report.export(tmp_path / "report", fake_store())["index.html"]
    html = index.read_text("utf-8")
    n_images = html.count("<img ")
    assert n_images >= 5

    shot = tmp_path / "shot.png"
    _run(chromium, tmp_path, f"--screenshot={shot}", "--window-size=1280,2400", index.as_uri())
    pixels = matplotlib.image.imread(shot)[..., :3]
    assert pixels.shape[:2] == (2400, 1280)
    dark = (pixels < 0.5).any(axis=-1).mean()
    assert 0.005 < dark < 0.5, dark  # text and figures, not a blank or black page
    assert np.ptp(pixels) > 0.5

    probe = tmp_path / "report" / "probe.html"
    probe.write_text(html.replace("</body>", PROBE + "</body>"), "utf-8")
    dom = _run(chromium, tmp_path, "--dump-dom", probe.as_uri()).stdout
    found = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.S)
    assert found, dom[-500:]
    decoded = json.loads(found.group(1))
    assert decoded == [True] * n_images
