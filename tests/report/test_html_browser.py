"""report.html in a real headless Chromium (Debian's `chromium`, started here).

Checks that the page loads with nothing on the console, that the animation plays (the
page publishes its frame counter on <html data-steps=…>, read back with --dump-dom
after some virtual time), and that a screenshot shows the red and the green swarm.
"""

import re
import shutil
import subprocess
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from swarmrules.report import write_report

CHROMIUM = Path("/usr/bin/chromium")
pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="needs Debian's chromium at /usr/bin/chromium (apt-get install chromium)",
)
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-logging=stderr",
    "--v=0",
)


@pytest.fixture(scope="module")
def page(tmp_path_factory, stochastic_case, record):
    out = tmp_path_factory.mktemp("browser")
    _, _, judged = stochastic_case
    return write_report(out, judged, record)


def chromium(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    profile = tmp_path / f"profile-{len(list(tmp_path.glob('profile-*')))}"
    done = subprocess.run(
        [str(CHROMIUM), *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        text=True,
        timeout=90,
    )
    shutil.rmtree(profile, ignore_errors=True)
    return done


def console_lines(stderr: str) -> list[str]:
    """What the page wrote to the console (uncaught errors included): Chromium logs each
    message as `INFO:CONSOLE(line)] "text", source: …`; the page itself logs nothing."""
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


def test_loads_without_console_output_and_animates(page, tmp_path):
    done = chromium(tmp_path, "--virtual-time-budget=2000", "--dump-dom", page.as_uri())
    assert done.returncode == 0, done.stderr[-2000:]
    assert console_lines(done.stderr) == []
    root = re.search(r"<html[^>]*>", done.stdout).group(0)
    assert 'data-playing="true"' in root
    steps = int(re.search(r'data-steps="(\d+)"', root).group(1))
    assert steps >= 10  # 2 s of virtual time at 10 frames per second
    frame = int(re.search(r'data-frame="(\d+)"', root).group(1))
    assert frame == steps % 31  # 31 frames, looping
    assert "frame " + str(frame) + " of 30" in done.stdout  # the label follows


def test_screenshot_shows_both_swarms(page, tmp_path):
    shot = tmp_path / "shot.png"
    done = chromium(
        tmp_path,
        f"--screenshot={shot}",
        "--window-size=1200,1400",
        "--hide-scrollbars",
        "--virtual-time-budget=1000",
        page.as_uri(),
    )
    assert done.returncode == 0 and shot.exists(), done.stderr[-2000:]
    assert console_lines(done.stderr) == []
    img = matplotlib.image.imread(shot)[..., :3]
    assert img.shape[:2] == (1400, 1200)
    assert img.std() > 0.05  # not a blank page
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    red = (r > 0.7) & (g < 0.35) & (b < 0.35)
    green = (g > 0.5) & (r < 0.35) & (b < 0.35)
    assert red.sum() > 500 and green.sum() > 500, (red.sum(), green.sum())
    # the animation's canvases sit side by side: red on the left, green on the right
    assert np.mean(np.nonzero(red)[1]) < np.mean(np.nonzero(green)[1])
