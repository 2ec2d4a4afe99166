"""The HTML report in a real browser (Debian's headless Chromium): no console messages, every
embedded figure decodes and is displayed, and the page's screenshot is not blank.

Skipped only where Chromium is missing and the environment variable CI is not set; under CI
(`.ci/run` installs Chromium) a missing browser fails the test.
"""

import base64
import os
import shutil
import struct
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from safesep.cli import main
from safesep.report import FIGURES

BROWSER_TIMEOUT_S = 120
#: Distinct colours (8-bit RGB) a screenshot of the report's first screen must show at least.
MIN_DISTINCT_COLOURS = 50
#: Share of a screenshot's pixels that must differ from its most common colour (the background).
MIN_INK_FRACTION = 0.05

LOADER = """<script>
window.addEventListener("load", function () {
  var seen = [];
  for (var i = 0; i < document.images.length; i++) {
    var im = document.images[i];
    seen.push((im.complete ? "loaded" : "pending") + ":" + im.naturalWidth + "x" + im.naturalHeight);
  }
  document.body.setAttribute("data-images", seen.join(","));
});
</script>"""


def chromium():
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (.ci/run installs Debian's chromium)")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    return path


def browse(page, tmp_path, *flags):
    """Run headless Chromium on ``page``; returns (stdout, stderr)."""
    profile = tmp_path / f"profile-{len(list(tmp_path.glob('profile-*')))}"
    argv = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0", "--virtual-time-budget=2000",
            *flags, Path(page).resolve().as_uri()]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=BROWSER_TIMEOUT_S, stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout, done.stderr


def console_messages(log):
    """Lines of Chromium's log that are messages of the page's console (errors included)."""
    return [line for line in log.splitlines() if ":CONSOLE" in line or "Uncaught" in line]


class _Dom(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.body = [], {}

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.imgs.append(dict(attrs))
        elif tag == "body":
            self.body = dict(attrs)


def parse(dom):
    p = _Dom()
    p.feed(dom)
    return p


def loaded_images(page, tmp_path):
    """[(complete, width, height)] of every image of ``page`` as the browser decoded it, from a
    copy of the page (next to it) with a small script that records them."""
    page = Path(page)
    probe = page.with_name(f".probe-{page.name}")
    probe.write_text(page.read_text(encoding="utf-8").replace("</body>", LOADER + "</body>"), encoding="utf-8")
    try:
        dom, _ = browse(probe, tmp_path, "--dump-dom")
    finally:
        probe.unlink()
    seen = parse(dom).body.get("data-images", "")
    out = []
    for item in filter(None, seen.split(",")):
        state, size = item.split(":")
        w, h = (int(x) for x in size.split("x"))
        out.append((state == "loaded", w, h))
    return out


def png_size(data):
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser") / "report"
    assert main(["run", "-o", str(out), "--samples", "5000"]) == 0
    return out / "report.html"


def test_the_harness_sees_console_errors_and_broken_images(tmp_path):
    """The checks below can fail: a page with a script error and an undecodable image."""
    page = tmp_path / "bad.html"
    page.write_text('<!DOCTYPE html><html><body><img src="data:image/png;base64,AAAA">'
                    '<script>console.error("boom"); notDefined();</script></body></html>', encoding="utf-8")
    _, log = browse(page, tmp_path, "--dump-dom")
    messages = console_messages(log)
    assert any("boom" in m for m in messages) and any("Uncaught" in m for m in messages)
    assert loaded_images(page, tmp_path) == [(True, 0, 0)]


def test_the_report_has_no_console_messages_and_embeds_every_figure(report, tmp_path):
    dom, log = browse(report, tmp_path, "--dump-dom")
    assert console_messages(log) == []
    imgs = parse(dom).imgs
    assert len(imgs) == len(FIGURES)
    for img, stem in zip(imgs, FIGURES):
        src = img["src"]
        assert src.startswith("data:image/png;base64,")
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert data == (report.parent / "figures" / f"{stem}.png").read_bytes()
        assert img.get("alt")


def test_every_image_is_loaded_at_its_size(report, tmp_path):
    seen = loaded_images(report, tmp_path)
    assert len(seen) == len(FIGURES)
    for (complete, w, h), stem in zip(seen, FIGURES):
        assert complete and (w, h) == png_size((report.parent / "figures" / f"{stem}.png").read_bytes()), stem


def test_the_screenshot_is_not_blank(report, tmp_path):
    from matplotlib.image import imread

    shot = tmp_path / "shot.png"
    _, log = browse(report, tmp_path, f"--screenshot={shot}", "--window-size=1280,2000", "--hide-scrollbars")
    assert console_messages(log) == []
    img = imread(shot)
    assert img.shape[:2] == (2000, 1280)
    rgb = np.round(img[..., :3] * 255).astype(np.uint32).reshape(-1, 3)
    colours, counts = np.unique((rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2], return_counts=True)
    assert len(colours) >= MIN_DISTINCT_COLOURS
    assert 1.0 - counts.max() / counts.sum() >= MIN_INK_FRACTION
