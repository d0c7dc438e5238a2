"""The operator's view of `make demo` in a real browser (headless Chromium, Playwright):
the device banner, a fault injected in the simulator shown in the page, cleared from it.

Every wait is on a condition in the page (a DOM selector) or in the device's state, with
generous timeouts: Chromium renders in software on two cores shared with other jobs.
Screenshots go to build/ui-artifacts/.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from cinegen.ui.browser import chromium_missing_reason

pytestmark = [
    pytest.mark.skipif(chromium_missing_reason() is not None, reason=str(chromium_missing_reason())),
    pytest.mark.needs_sim,
    pytest.mark.timeout(900),
    pytest.mark.timing,
]

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "build" / "ui-artifacts"


@pytest.fixture
def chromium():
    from cinegen.ui.browser import browser

    with browser() as b:
        yield b


@pytest.fixture
def demo():
    """The demo's parts in this process on a simulated device at a tenth of real time:
    `make demo` as shipped (its device in real time) faults by itself with a heartbeat
    timeout when the machine is loaded far beyond its two cores (seen at load 25-30: host
    silences of 0.4-4 s), and a fault cycle would then meet that fault first; a tenth
    tolerates ten times the silence. (A virtual clock would run the device flat out on
    a core the page needs.) The path from the device's state to the page is the same;
    `make bench-ui-fault` measures it on the real-time device."""
    from cinegen import raff
    from cinegen.demo import Demo
    from cinegen.ui.browser import free_port
    from cinegen.ui.fault_latency import watch_wire

    with watch_wire() as wire:
        d = Demo(raff.example("workcell"), port=free_port(),
                 device_url="sim:fault-latency?speed=0.1&transport=serial&hand=hold").start()
        d.wire = wire
        yield d
        d.stop()


def _shot(page, name: str) -> np.ndarray:
    from PIL import Image

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page.screenshot(path=str(path), timeout=180_000)
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


FAULT_CYCLES = 5


def test_a_fault_shows_in_the_page_and_is_cleared_from_the_page(chromium, demo, record_property):
    from cinegen.ui import fault_latency as fl

    page = fl.open_watched_page(chromium, demo)
    banner = page.locator("[data-device-state]")
    assert "forces enabled" in banner.inner_text() and "applied" in banner.inner_text()
    assert "Hz" in banner.inner_text() and "largest gap" in banner.inner_text()
    # N faults, each injected, seen in the page, cleared from the page: the latency's
    # distribution, split where it goes (host -> viser's websocket -> the page's main
    # thread -> the DOM)
    rows = fl.cycles(page, demo, demo.wire, FAULT_CYCLES)
    for r in rows:
        assert r["halted"] == "fault" and "supply_undervoltage" in r["faults"], f"another fault came first: {r['faults']}"
        assert all(name in r["text"] for name in r["faults"]) and "robot not driven" in r["text"], r["text"]
        assert "power supply" in r["text"], r["text"]
    for key, ms in fl.summary(rows).items():
        record_property(f"fault_to_{key}_ms", " ".join(f"{v:.1f}" for v in ms))
        print(f"fault -> {fl.STAGES.get(key, 'the page frame interval')}: median {np.median(ms):.1f} ms, "
              f"min {ms.min():.1f}, max {ms.max():.1f} ({', '.join(f'{v:.0f}' for v in ms)})")
    # Each stage after the one before it (the clocks agree); the times are recorded, not
    # bounded: wall-clock time on 2 cores shared with other jobs measures the load
    # (`make bench-ui-fault` is the measurement, its table in docs/ui.md).
    for r in rows:
        assert 0.0 <= r["sent"] <= r["wire"] <= r["rx"] + 0.002 <= r["dom"] + 0.002, r
    # the robot is no longer driven and nothing is commanded
    assert np.all(demo.session.snapshot().device_force == 0.0)
    page.wait_for_selector("text=Clear fault and continue", timeout=120_000)
    fl.clear_from_page(page, demo)
    assert demo.status()["device_state"] == "forces_enabled" and demo.status()["halted"] is None
    assert demo.outcome() is None


@pytest.fixture
def hand_app():
    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port

    app = UiApp(REPO / "raff" / "examples" / "manipulator_5dof.raff", UiOptions(port=free_port(), watch=False)).start()
    yield app
    app.stop()


def _violet(img: np.ndarray, box=None) -> int:
    """Pixels of the force arrows' violet (`FORCE_VIOLET`, a hue no other scene node has)
    under the scene's light: hue within `FORCE_HUES`, saturated and not dark (shading and
    antialiasing against the white background keep the hue), inside box = (x0, y0, x1, y1)."""
    from cinegen.ui.overlays import FORCE_HUES

    if box is not None:
        x0, y0, x1, y1 = box
        img = img[max(0, y0):max(0, y1), max(0, x0):max(0, x1)]
    f = img.reshape(-1, 3) / 255.0
    top, span = f.max(axis=1), np.ptp(f, axis=1)
    r, g, b = f[:, 0], f[:, 1], f[:, 2]
    d = np.maximum(span, 1e-9)
    hue = 60.0 * np.where(top == r, ((g - b) / d) % 6, np.where(top == g, (b - r) / d + 2, (r - g) / d + 4))
    sat = span / np.maximum(top, 1e-9)
    return int(((hue >= FORCE_HUES[0]) & (hue <= FORCE_HUES[1]) & (sat >= 0.3) & (top >= 0.4)).sum())


def _box(client, segment, pad: int = 25):
    """Screen box around a world segment (2 x 3), `pad` px wider on each side."""
    from cinegen.ui.browser import project

    pts = np.array([project(client, p) for p in segment])
    lo, hi = np.floor(pts.min(axis=0)).astype(int) - pad, np.ceil(pts.max(axis=0)).astype(int) + pad
    return int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1])


def _wait_pixels(page, name, cond, timeout=240.0):
    deadline = time.monotonic() + timeout
    while True:
        img = _shot(page, name)
        if cond(img) or time.monotonic() > deadline:
            return img
        time.sleep(1.0)


def _until_quiet(moves: list, still_s: float, seconds: float = 60.0) -> None:
    """Wait until no hand move has arrived for `still_s` (a wait, not a bound)."""
    deadline = time.monotonic() + seconds
    n, since = len(moves), time.monotonic()
    while time.monotonic() < deadline:
        time.sleep(0.05)
        if len(moves) != n:
            n, since = len(moves), time.monotonic()
        elif time.monotonic() - since >= still_s:
            return


def test_the_hand_is_held_by_its_edge_with_real_mouse_events_and_the_force_arrow_shows_at_1_n(chromium, hand_app):
    """The grip ball covers >= 24 px at the default camera; a real mouse drag that starts on
    its edge moves the hand (the camera does not orbit); real key presses nudge it 5 mm
    along each axis; a 1 N reaction arrow's violet is in the frame while the force is there
    and gone after; Let go makes the hand follow the device."""
    from cinegen.ui.browser import VIEWPORT, drag, open_page, project
    from cinegen.ui.twin import DeviceTwinState, TeleopFrame

    app = hand_app
    moves = []
    hand = app.add_hand_gizmo(lambda pose: moves.append(pose.translation.copy()))
    start = hand.position.copy()
    tool = app.state()["poses"][app.robot.links[-1].key][0]

    def feed(force, platform=start):
        app.feed(TeleopFrame(t=time.monotonic(), force_point=tool, force=force,
                             device=DeviceTwinState(platform_position=platform, state="forces_enabled")))

    feed(np.array([0.0, 0.0, 1.0]))  # a 1 N reaction, straight up
    page, client = open_page(chromium, app)
    # the page's camera is the one fitted for this window (the default zoom): neither the
    # page's built-in default (3, 3, 3) nor the server's initial camera any more
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and (np.allclose(client.camera.position, 3.0) or np.allclose(
            client.camera.position, app.server.initial_camera.position, atol=1e-4)):
        time.sleep(0.2)
    time.sleep(1.0)
    grip_world = np.asarray(app.twin.root.position, float) + hand.position
    centre = np.array(project(client, grip_world))
    eye = np.asarray(client.camera.position, float)
    fwd = np.asarray(client.camera.look_at, float) - eye
    right = np.cross(fwd, np.asarray(client.camera.up_direction, float))
    right /= np.linalg.norm(right)
    edge_world = grip_world + hand.grip_radius * right
    radius_px = float(np.linalg.norm(np.array(project(client, edge_world)) - centre))
    record_diameter = 2 * radius_px
    print(f"grip diameter on screen {record_diameter:.1f} px (viewport {VIEWPORT['width']}x{VIEWPORT['height']})")
    assert record_diameter >= 24.0, f"the grip is {record_diameter:.1f} px across"
    # the reaction arrow's violet is in its place while the 1 N force is held
    from cinegen.ui.overlays import force_segment

    arrow = _box(client, force_segment(tool, np.array([0.0, 0.0, 1.0]))[0])
    held = _wait_pixels(page, "operator_arrow_1N", lambda im: _violet(im, arrow) >= 40)
    n_held = _violet(held, arrow)
    print(f"{n_held} violet pixels in the arrow's box {arrow} with a 1 N reaction")
    assert n_held >= 40, f"{n_held} violet pixels in {arrow} with a 1 N reaction"
    # a drag that starts on the edge of the grip (85 % of its radius out, to the right)
    grab = centre + 0.85 * radius_px * np.array([1.0, 0.0])
    camera_before = np.asarray(client.camera.position, float).copy()
    drag(page, tuple(grab), tuple(grab + np.array([0.0, -50.0])), steps=20, pause=0.05)
    deadline = time.monotonic() + 60
    while not moves and time.monotonic() < deadline:
        time.sleep(0.1)
    assert moves, "a drag from the grip's edge did not move the hand"
    moved = hand.position - start
    up = np.cross(right, fwd / np.linalg.norm(fwd))
    assert moved @ up > 0.5 * np.linalg.norm(moved) and np.linalg.norm(moved) > 1e-3, moved  # dragged upward on screen
    assert np.allclose(client.camera.position, camera_before, atol=1e-6), "the drag orbited the camera"
    # the drag's last pointer moves may still be on their way on a loaded machine: a nudge
    # is counted only once the hand has been still for a second
    _until_quiet(moves, 1.0)
    # keyboard nudges: real key presses in the page (viser's command hotkeys), 5 mm each
    # along the device's axes; the camera's own keys are not these, so it stays put
    from cinegen.ui.hand import NUDGE, NUDGE_KEYS

    for (axis, sign), key in NUDGE_KEYS.items():
        before, n_moves = hand.position.copy(), len(moves)
        page.keyboard.press(key)
        deadline = time.monotonic() + 60
        while len(moves) == n_moves and time.monotonic() < deadline:
            time.sleep(0.05)
        _until_quiet(moves, 0.5)  # a key that moved the hand twice would show here
        assert len(moves) == n_moves + 1, f"key {key}: {len(moves) - n_moves} hand moves"
        want = before.copy()
        want[axis] += sign * NUDGE
        np.testing.assert_allclose(moves[-1], want, atol=1e-12, err_msg=f"key {key}")
    assert np.allclose(client.camera.position, camera_before, atol=1e-6), "a nudge key moved the camera"
    # force released: the arrow's violet is gone from its place
    feed(None)
    gone = _wait_pixels(page, "operator_arrow_released", lambda im: _violet(im, arrow) <= 3)
    assert _violet(gone, arrow) <= 3, f"{_violet(gone, arrow)} violet pixels in {arrow} after the force went"
    # Let go: the hand follows the device's own position
    page.get_by_role("button", name="Let go of the hand").click(timeout=120_000, force=True)
    deadline = time.monotonic() + 60
    while not hand.released and time.monotonic() < deadline:
        time.sleep(0.1)
    assert hand.released
    device_at = start + np.array([0.0, 0.01, 0.0])
    hand.follow(device_at)
    np.testing.assert_allclose(moves[-1], device_at, atol=1e-12)
