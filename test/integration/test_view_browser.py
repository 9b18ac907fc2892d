"""fly --view in a real browser: headless Chromium opens the page during the flight and the viewer draws it.

The screenshot is taken over the DevTools protocol after real time has passed: the viewer's wasm
bundle (49 MB) loads in real time, so ``chromium --screenshot`` with a virtual time budget only
ever shows its loading page. A loading page has a pixel standard deviation near 6; the drawn
viewer (3D scene, plots, timeline) near 30. QUADSIM_LIVE_VIEW_PNG=PATH keeps the screenshot.
"""

from __future__ import annotations

import base64
import io
import json
import os
import signal
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from clisim import stop

from quad_tools.netports import LOOPBACK, free_port

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
CHROMIUM = Path("/usr/bin/chromium")
LOADING_STD = 6.0  # the loading page's pixel std
DRAWN_STD = 15.0  # well above it: the viewer has drawn its panels
LOAD_SECONDS = 40.0  # real time the viewer's bundle needs here before the first screenshot counts
GIVE_UP = 150.0


def _chromium_or_skip() -> None:
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} is missing: `make browser` installs it")


def _fly(out: Path, web: int, grpc: int, duration: float, linger: float) -> subprocess.Popen[str]:
    args = [QUADSIM, "fly", "--duration", f"{duration:g}", "--out", str(out), "--quiet", "--no-plot"]
    args += ["--view", "--web-port", str(web), "--grpc-port", str(grpc), "--view-linger", f"{linger:g}"]
    log = (out.parent / f"{out.name}.log").open("w")
    return subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))


def _wait_for_page(web: int, fly: subprocess.Popen[str], timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert fly.poll() is None, "fly ended before its page was served"
        try:
            urllib.request.urlopen(f"http://{LOOPBACK}:{web}/", timeout=2).read()
            return
        except OSError:
            time.sleep(0.2)
    raise AssertionError(f"no page on port {web} within {timeout:g} s")


def _page_url(web: int, grpc: int) -> str:
    from quad_tools.view.server import page_url

    return page_url(LOOPBACK, web, grpc)


@pytest.fixture
def chromium(tmp_path: Path) -> Iterator[list[subprocess.Popen[bytes]]]:
    """Chromium processes a test starts: each stopped by its pid (and its own session's helpers) at the end."""
    started: list[subprocess.Popen[bytes]] = []
    try:
        yield started
    finally:
        for proc in started:
            stop(proc)
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # its renderer and GPU helpers, in the session it leads
            except (ProcessLookupError, PermissionError):
                pass


def _open(url: str, profile: Path, debug_port: int) -> subprocess.Popen[bytes]:
    args = [
        str(CHROMIUM),
        "--headless=new",
        "--no-sandbox",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        f"--remote-debugging-port={debug_port}",
        f"--remote-debugging-address={LOOPBACK}",
        f"--user-data-dir={profile}",
        "--window-size=1600,1000",
        "--no-first-run",
        # Nothing beyond loopback: no name resolves but 127.0.0.1, and Chrome's own background
        # traffic (updates, metrics, safe browsing) is off.
        "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--metrics-recording-only",
        "--no-default-browser-check",
        url,
    ]
    return subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


class DevTools:
    """The page's DevTools session: a screenshot and an expression, over the CDP websocket."""

    def __init__(self, debug_port: int, timeout: float = 30.0) -> None:
        from websockets.sync.client import connect

        deadline = time.monotonic() + timeout
        while True:
            try:
                targets = json.loads(urllib.request.urlopen(f"http://{LOOPBACK}:{debug_port}/json", timeout=2).read())
                page = next(t for t in targets if t.get("type") == "page")
                break
            except (OSError, StopIteration, ValueError):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        # Closed by close(); a context manager would not outlive __init__.
        self._ws = connect(page["webSocketDebuggerUrl"], max_size=64 * 2**20, open_timeout=10)
        self._id = 0

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        self._id += 1
        self._ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            reply = json.loads(self._ws.recv(timeout=60))
            if reply.get("id") == self._id:
                assert "error" not in reply, reply["error"]
                result: dict[str, Any] = reply["result"]
                return result

    def screenshot(self) -> bytes:
        return base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])

    def evaluate(self, expression: str) -> Any:
        return self.call("Runtime.evaluate", expression=expression, returnByValue=True)["result"].get("value")

    def close(self) -> None:
        self._ws.close()


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def _colours(pixels: np.ndarray) -> int:
    """Distinct colours, each channel quantised to 32 levels (anti-aliasing does not count)."""
    q = (pixels // 8).reshape(-1, 3).astype(np.int32)
    return len(np.unique(q[:, 0] * 1024 + q[:, 1] * 32 + q[:, 2]))


def test_the_viewer_in_a_browser_draws_the_flight_while_it_flies(
    tmp_path: Path, procs: list[subprocess.Popen[Any]], chromium: list[subprocess.Popen[bytes]]
) -> None:
    _chromium_or_skip()
    web, grpc, debug = free_port(), free_port(), free_port()
    fly = _fly(tmp_path / "run", web, grpc, duration=30, linger=300)
    procs.append(fly)
    _wait_for_page(web, fly)
    opened = time.monotonic()
    chromium.append(_open(_page_url(web, grpc), tmp_path / "profile", debug))
    tools = DevTools(debug)
    try:
        time.sleep(LOAD_SECONDS)
        while True:
            pixels = _pixels(png := tools.screenshot())
            if pixels.std() > DRAWN_STD or time.monotonic() - opened > GIVE_UP:
                break
            time.sleep(5)
        text = str(tools.evaluate("document.body.innerText") or "")
        title = str(tools.evaluate("document.title") or "")
    finally:
        tools.close()
    if keep := os.environ.get("QUADSIM_LIVE_VIEW_PNG"):
        Path(keep).write_bytes(png)
    assert pixels.std() > DRAWN_STD, f"pixel std {pixels.std():.1f}: the page is blank or loading ({text[:200]!r})"
    assert _colours(pixels) > 40, "too few colours for a 3D scene with plots"
    for error in ("An error occurred", "Rerun has crashed", "Failed to start"):
        assert error not in text, text[:500]
    assert "Rerun" in title
    # The flight went on while the browser watched, and ended well; Ctrl-C then ends the view alone.
    summary = tmp_path / "run" / "summary.json"
    deadline = time.monotonic() + 300
    while not summary.exists():
        assert fly.poll() is None, (tmp_path / "run.log").read_text()[-2000:]
        assert time.monotonic() < deadline, "the flight did not end"
        time.sleep(0.5)
    time.sleep(1.0)  # summary.json is written before the view starts lingering
    fly.send_signal(signal.SIGINT)
    assert fly.wait(timeout=60) == 0, (tmp_path / "run.log").read_text()[-2000:]
    assert json.loads(summary.read_text())["status"] == "ok"
    assert "live view: http://127.0.0.1:" in (tmp_path / "run.log").read_text()
    assert (tmp_path / "run" / "view.rrd").stat().st_size > 100_000


def test_closing_the_browser_mid_flight_changes_nothing(
    tmp_path: Path, procs: list[subprocess.Popen[Any]], chromium: list[subprocess.Popen[bytes]]
) -> None:
    _chromium_or_skip()
    web, grpc, debug = free_port(), free_port(), free_port()
    fly = _fly(tmp_path / "run", web, grpc, duration=15, linger=0)
    procs.append(fly)
    _wait_for_page(web, fly)
    browser = _open(_page_url(web, grpc), tmp_path / "profile", debug)
    chromium.append(browser)
    DevTools(debug).close()  # the page is open
    time.sleep(3.0)
    assert fly.poll() is None, "the flight ended before the browser was closed: fly a longer one"
    stop(browser)
    assert fly.wait(timeout=300) == 0, (tmp_path / "run.log").read_text()[-2000:]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert summary["steps"] == 15 * 500 + 1
