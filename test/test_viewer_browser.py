"""End to end: the live 3D view in headless Chromium while the planner and the plant
walk the robot.

The installed planner, plant (real_time:=false) and viewer run as processes on a private ROS
domain (node_processes, as ``ros2 run`` would start them).  Debian's chromium opens the viewer's
page before the robot moves; the test then sends a step command and reads the page itself: the
client's scene tree must list the scene's nodes, its status panel must follow the walk, and a
screenshot must show a rendered scene (many colours, the scene's own colours present).

Chromium is driven over the DevTools protocol (a websocket; the client is the ``websockets``
package that viser brings), not by a test tool whose browser download would need the internet.
The test skips only when chromium is not installed (``scripts/install_chromium.sh``, run by
``make test``, installs it where it can).  Every wait has a deadline.
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
import urllib.request

import numpy as np
import pytest
from PIL import Image

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
if not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)):
    pytest.skip(
        f"{CHROMIUM} is not installed (Debian package chromium; scripts/install_chromium.sh "
        "installs it when it can, and says why not in log/chromium-install.log): "
        "the browser test cannot run",
        allow_module_level=True,
    )

from quad_gait_msgs.msg import PlantStatus, StepCommand  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402

from quad_gait_planner.viz.live_view import COLOURS, NODE_NAMES  # noqa: E402
from quad_gait_planner.ros.node_processes import node_output  # noqa: E402
from ros_harness import close_client, domain_id, make_client, start_node, stop_node  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.browser]

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
COMMAND = (0.2, 0.05, 0.05)  # length [m], height [m], speed [m/s]: the default robot's reference
READY_TIMEOUT = 300.0  # [s] the planner's first start on a machine compiles its C code
WALK_TIMEOUT = 120.0  # [s] one command planned, executed and shown
PAGE_TIMEOUT = 30.0  # [s] chromium up, the page loaded and connected
SETTLE_TIMEOUT = 10.0  # [s] for the page to stop changing after the notice is dismissed
WIDTH, HEIGHT = 1280, 800  # [px] the browser's viewport
STATUS = (
    r"base x = (-?\d+\.\d+) m, y = (-?\d+\.\d+) m, z = (-?\d+\.\d+) m.*?"
    r"points: planned zmp (\d+), measured zmp (\d+), body path (\d+)"
)
"""The numbers of the viewer's status panel (LiveView.status_text)."""
# Off the network for good: without these flags chromium keeps trying to reach Google's hosts.
# SwiftShader: software WebGL (no GPU here); Chromium wants the opt-in since it deprecated the
# silent fallback.
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    f"--window-size={WIDTH},{HEIGHT}",
)


class Browser:
    """Headless chromium with a fresh profile, driven over the DevTools protocol (one page)."""

    def __init__(self, timeout: float = PAGE_TIMEOUT):
        from websockets.sync.client import connect

        self.profile = tempfile.mkdtemp(prefix="viewer-chromium-")
        self.log = open(os.path.join(self.profile, "chromium.log"), "w")
        self.process = subprocess.Popen(
            [
                CHROMIUM,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={self.profile}",
                "--remote-debugging-port=0",
                "about:blank",
            ],
            stdout=self.log,
            stderr=subprocess.STDOUT,
        )
        # Chromium writes the port it chose into the profile once it listens.
        active, deadline = (
            os.path.join(self.profile, "DevToolsActivePort"),
            time.monotonic() + timeout,
        )
        port = None
        while port is None:
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.close()
                pytest.fail(
                    f"chromium did not start its DevTools server within {timeout:.0f} s:\n"
                    f"{self.output()}"
                )
            if os.path.exists(active):
                lines = open(active).read().split()
                port = lines[0] if lines else None
            time.sleep(0.05)
        targets = json.load(
            urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=timeout)
        )
        page = next(t for t in targets if t["type"] == "page")
        self.socket = connect(page["webSocketDebuggerUrl"], max_size=None, open_timeout=timeout)
        self.next_id = 0
        self.call(
            "Emulation.setDeviceMetricsOverride",
            width=WIDTH,
            height=HEIGHT,
            deviceScaleFactor=1,
            mobile=False,
        )

    def output(self) -> str:
        self.log.flush()
        with open(self.log.name) as log:
            return log.read()[-3000:]

    def call(self, method: str, timeout: float = 20.0, **params) -> dict:
        """One DevTools command; its result (events that arrive meanwhile are dropped)."""
        self.next_id += 1
        self.socket.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        deadline = time.monotonic() + timeout
        while True:
            reply = json.loads(self.socket.recv(timeout=max(0.01, deadline - time.monotonic())))
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def wait_for_text(self, pattern: str, timeout: float, what: str) -> re.Match:
        """Poll the page's text (hidden panels included) until ``pattern`` matches."""
        deadline = time.monotonic() + timeout
        while True:
            text = self.evaluate(
                "document.body ? document.body.textContent : ''"
            )  # null while loading
            match = re.search(pattern, text or "", re.DOTALL)
            if match:
                return match
            if time.monotonic() > deadline:
                pytest.fail(
                    f"timed out after {timeout:.0f} s waiting for {what} in the page; its text "
                    f"ends:\n{(text or '')[-800:]}"
                )
            time.sleep(0.2)

    def wait_for_status(self, predicate, timeout: float, what: str) -> dict:
        """Poll the status panel (LiveView.status_text) until predicate(values) holds; values:
        x, y, z [m] of the base and the route counts planned, measured, path."""
        deadline, values = time.monotonic() + timeout, {}
        while True:
            match = self.wait_for_text(STATUS, max(1.0, deadline - time.monotonic()), what)
            values = dict(zip(("x", "y", "z"), map(float, match.groups()[:3])))
            values.update(zip(("planned", "measured", "path"), map(int, match.groups()[3:])))
            if predicate(values):
                return values
            if time.monotonic() > deadline:
                pytest.fail(
                    f"timed out after {timeout:.0f} s waiting for {what}; the page shows {values}"
                )
            time.sleep(0.2)

    def screenshot(self) -> np.ndarray:
        """The page as an H x W x 3 uint8 array."""
        data = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        self.log.close()
        shutil.rmtree(self.profile, ignore_errors=True)


def colour_pixels(image: np.ndarray, colour: tuple[int, int, int], tolerance: int = 30) -> int:
    """Pixels within ``tolerance`` (per channel) of an RGB colour."""
    return int(np.sum(np.all(np.abs(image.astype(int) - np.array(colour)) <= tolerance, axis=2)))


@pytest.fixture(scope="module")
def stack():
    """planner, plant and viewer processes and the test's client, on a private domain."""
    domain = domain_id(41)
    processes = {
        "viewer": start_node("viewer", domain, "-p", "port:=0"),
        "planner": start_node("planner", domain),
        "plant": start_node("plant", domain, "-p", "real_time:=false"),
    }
    client = make_client(domain, "viewer_browser_test")
    try:
        yield client, processes
    finally:
        close_client(client)
        for process in processes.values():
            stop_node(process)


def viewer_url(process, timeout: float) -> str:
    """The address the viewer logs at start (its port is any free one)."""
    deadline = time.monotonic() + timeout
    while True:
        match = re.search(r"live view of robot \S+ at (http://\S+/)", node_output(process))
        if match:
            return match.group(1)
        if process.poll() is not None or time.monotonic() > deadline:
            pytest.fail(
                f"the viewer did not report its address within {timeout:.0f} s:\n"
                f"{stop_node(process)[-3000:]}"
            )
        time.sleep(0.1)


def test_the_browser_shows_the_robot_walking(stack, tmp_path):
    client, processes = stack
    started = time.monotonic()
    url = viewer_url(processes["viewer"], READY_TIMEOUT)
    browser = Browser()
    try:
        browser.call("Page.navigate", url=url)
        # The client's scene tree (in its settings panel) lists the top-level scene nodes.
        tree = browser.wait_for_text(
            r"Scene tree(.*?/body_path)", PAGE_TIMEOUT, "the scene tree"
        ).group(1)
        for name in (n for n in NODE_NAMES if n.count("/") == 1):  # children are folded away
            assert name in tree, f"{name} is not in the client's scene tree: {tree}"
        browser.wait_for_text(
            r"robot default at t = -.*?base x = 0\.000 m",
            PAGE_TIMEOUT,
            "the standing robot in the status panel",
        )
        page_ready = time.monotonic()

        # Now walk: one command, planned, executed by the plant, shown in the open page.
        status = client.collect(PlantStatus, "plant_status")
        commands = client.node.create_publisher(StepCommand, "step_command", RELIABLE)
        client.wait_for(
            lambda: commands.get_subscription_count() > 0
            and client.node.count_subscribers("joint_trajectory") > 0
            and client.node.count_subscribers("contact_state") > 0,
            READY_TIMEOUT,
            "the planner, plant and viewer",
        )
        commanded = time.monotonic()
        length, height, speed = COMMAND
        commands.publish(StepCommand(length=length, height=height, speed=speed))
        client.wait_for(
            lambda: any(s.state == "done" for s in status),
            WALK_TIMEOUT,
            "the plant's done summary",
        )
        done = next(s for s in status if s.state == "done")
        assert (done.tips, done.slips, done.falls) == (0, 0, 0), done.events
        # The viewer redraws at its update_rate: wait until the page shows the whole cycle.
        shown = browser.wait_for_status(
            lambda v: v["x"] > 0.9 * length
            and v["planned"] > 50
            and v["measured"] > 50
            and v["path"] > 20,
            WALK_TIMEOUT,
            "the walked cycle in the status panel",
        )
        assert shown["x"] == pytest.approx(
            done.distance, abs=0.03
        ), "the page shows where the plant's robot is"
        assert shown["z"] == pytest.approx(0.29, abs=0.03), "standing height of the default robot"

        # Dismiss viser's "software WebGL" notice, then look at what was rendered.
        browser.evaluate(
            "document.querySelectorAll('.mantine-Notification-closeButton')"
            ".forEach(button => button.click())"
        )
        # The notice's closing fade washes the whole canvas out for a moment (its length varies):
        # look once two screenshots a quarter second apart are the same.
        time.sleep(1.0)
        image = browser.screenshot()
        deadline = time.monotonic() + SETTLE_TIMEOUT
        while time.monotonic() < deadline:
            time.sleep(0.25)
            previous, image = image, browser.screenshot()
            if np.array_equal(previous, image):
                break
        shot = os.environ.get("QUAD_GAIT_VIEWER_SCREENSHOT", str(tmp_path / "viewer.png"))
        Image.fromarray(image).save(shot)
        assert image.shape == (HEIGHT, WIDTH, 3)
        background = np.all(image >= 245, axis=2)  # white page, light grid
        assert np.mean(~background) > 0.03, f"the screenshot ({shot}) is nearly blank"
        distinct = len(np.unique(image.reshape(-1, 3) // 8, axis=0))
        assert (
            distinct > 200
        ), f"only {distinct} colour classes in the screenshot ({shot}): nothing rendered?"
        counts = {
            name: colour_pixels(image, COLOURS[name])
            for name in ("legs", "planned_zmp", "measured_zmp", "support_polygon", "body_path")
        }
        missing = [name for name, count in counts.items() if count < 30]
        assert not missing, f"not drawn (pixels of each colour: {counts}); see {shot}"
        orange = (
            (image[..., 0].astype(int) - image[..., 2] > 80)
            & (image[..., 1] > 100)
            & (image[..., 1] < 220)
        )
        assert np.sum(orange) > 2000, f"the see-through orange body is missing; see {shot}"
        print(
            f"viewer up in {page_ready - started:.1f} s; "
            f"walk shown {time.monotonic() - commanded:.1f} s after the command; "
            f"colour pixels {counts}"
        )
    finally:
        browser.close()
