"""The web UI in a real browser: headless system Chromium driven by Playwright.

Screenshots are kept under build/ui-artifacts/ (gitignored) for a human to look at.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from cinegen.ui.browser import chromium_missing_reason

pytestmark = [
    pytest.mark.skipif(chromium_missing_reason() is not None, reason=str(chromium_missing_reason())),
    pytest.mark.timeout(300),
]

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "build" / "ui-artifacts"
# how long a page change may take to show: a wait, not a bound (SwiftShader frames take
# ~0.5 s each on the loaded 2-core machine, and the page applies messages between frames)
PAGE_WAIT_MS = 120_000


def _ur5() -> Path:
    import pinocchio  # example-robot-data installs its URDFs beside pinocchio (cmeel prefix)

    share = Path(pinocchio.__file__).resolve()
    for parent in share.parents:
        cand = parent / "share" / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"
        if cand.is_file():
            return cand
    pytest.skip("example-robot-data UR5 URDF not found")


@pytest.fixture
def chromium():
    """A fresh browser per test: pages left open would keep rendering (software GL)."""
    from cinegen.ui.browser import browser

    with browser() as b:
        yield b


@pytest.fixture
def ur5_app():
    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port

    app = UiApp(_ur5(), UiOptions(port=free_port(), watch=False)).start()
    # a well-conditioned posture (q = 0 is the stretched, singular arm)
    app.loop.set_q(np.array([0.3, -1.2, 1.6, -1.0, 1.3, 0.2]))
    time.sleep(0.2)
    yield app
    app.stop()


def _shot(page, name: str) -> np.ndarray:
    from PIL import Image

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    page.screenshot(path=str(path), timeout=120_000)  # software GL on a busy machine is slow
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def _changed_pixels(page, before: np.ndarray, name: str, threshold: int, timeout: float = 120.0) -> int:
    """Screenshots until at least `threshold` pixels of the 3-D view differ from `before`."""
    view = np.s_[:, : int(before.shape[1] * 0.55)]
    deadline = time.monotonic() + timeout
    while True:
        after = _shot(page, name)
        changed = int((np.abs(after[view] - before[view]).sum(axis=2) > 60).sum())
        if changed > threshold or time.monotonic() > deadline:
            return changed
        time.sleep(1.0)


def test_scene_loads_and_the_screenshot_shows_the_robot(chromium, ur5_app):
    from cinegen.ui.browser import open_page, set_camera

    page, client = open_page(chromium, ur5_app)
    set_camera(client, (1.2, -1.4, 1.0), (0.2, 0.0, 0.3), settle=2.0)
    for node in ur5_app.scene.link_nodes.values():
        node.visible = False
    time.sleep(1.5)
    without = _shot(page, "ur5_scene_hidden")
    for node in ur5_app.scene.link_nodes.values():
        node.visible = True
    # the 3-D view (left of the side panel): pixels that change when the robot is shown;
    # software GL on a loaded machine may take a while to draw the meshes
    view = np.s_[:, : int(without.shape[1] * 0.55)]
    deadline = time.monotonic() + 120
    while True:
        time.sleep(1.0)
        with_robot = _shot(page, "ur5_scene")
        changed = np.abs(with_robot[view] - without[view]).sum(axis=2) > 60
        if changed.sum() > 3000 or time.monotonic() > deadline:
            break
    assert changed.sum() > 3000, f"only {changed.sum()} pixels show the robot"
    assert page.get_by_text("Attach to link").count() >= 1  # the side panel is there


@pytest.mark.timing
def test_dragging_the_gizmo_in_the_page_moves_the_robot(chromium, ur5_app):
    from cinegen.ui.browser import drag, open_page, project, set_camera

    app = ur5_app
    key = "wrist_3_link"
    page, client = open_page(chromium, app)
    app.select_link(key)
    before = app.state()
    origin, rot = before["poses"][key]
    set_camera(client, origin + np.array([0.9, -0.9, 0.6]), origin, settle=2.0)
    _shot(page, "ur5_gizmo_before")
    scale = app.gizmo_scale
    # grab the translation arrow with the longest image on screen, 70 % along it
    best = None
    for axis in range(3):
        a = np.array(project(client, origin))
        b = np.array(project(client, origin + 0.7 * scale * rot[:, axis]))
        if best is None or np.linalg.norm(b - a) > np.linalg.norm(best[2] - best[1]):
            best = (axis, a, b)
    axis, a, b = best
    direction = (b - a) / np.linalg.norm(b - a)
    drag(page, tuple(b), tuple(b + 60.0 * direction))
    time.sleep(1.0)
    _shot(page, "ur5_gizmo_after")
    after = app.state()
    moved = after["poses"][key][0] - origin
    assert np.linalg.norm(after["q"] - before["q"]) > 0.01, "joint values did not change"
    # the link moved along the dragged axis, and reached the gizmo (the solver tracked it)
    assert moved @ rot[:, axis] > 0.01, f"moved {moved} along axis {axis}"
    gizmo_pos = np.asarray(app.gizmo.position)
    assert np.linalg.norm(after["poses"][key][0] - gizmo_pos) < 2e-3
    assert after["closure"] < 1e-9


EXAMPLES = REPO / "raff" / "examples"

# A 5-DOF arm (the paper's Fig. 7 kind), kept here so the tests do not follow edits of the
# example library; mm and degrees as in every RAFF file.
ARM5 = """RAFF arm5_ui_test

robot arm5 {
  base { }
  const SHOULDER_HEIGHT 300.0
  const UPPER_ARM 250.0
  const FOREARM 220.0

  link 1 { // waist
    parameters { theta 0.0 r SHOULDER_HEIGHT }
    type 2 pred 0 range { -150.0 150.0 } speed 90.0 torque 20.0 mass 2.0 com 0.0 0.0 -50.0
  }
  link 2 { // shoulder
    parameters { theta 90.0 alpha 90.0 }
    type 2 pred 1 range { 0.0 180.0 } speed 60.0 torque 30.0 mass 1.5 com 125.0 0.0 0.0
  }
  link 3 { // elbow
    parameters { theta -90.0 d UPPER_ARM }
    type 2 pred 2 range { -135.0 0.0 } speed 90.0 torque 15.0 mass 1.0 com 110.0 0.0 0.0
  }
  link 4 { // wrist pitch
    parameters { theta 0.0 d FOREARM }
    type 2 pred 3 range { -90.0 90.0 } speed 120.0 torque 5.0 mass 0.4
  }
  link 5 { // wrist roll
    parameters { theta 0.0 alpha 90.0 }
    type 2 pred 4 range { -180.0 180.0 } speed 180.0 torque 2.0 mass 0.2
  }
  constraint { link 5 device { "haptic" } }
}
"""


@pytest.fixture
def arm5(tmp_path) -> Path:
    path = tmp_path / "arm5.raff"
    path.write_text(ARM5)
    return path


def _raff_app(path, watch=False):
    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port

    return UiApp(path, UiOptions(port=free_port(), watch=watch)).start()


def _look_at_robot(app, client, factor=1.3):
    from cinegen.ui.browser import set_camera

    pts = np.array([p[0] for p in app.state()["poses"].values()])
    centre, extent = pts.mean(axis=0), float(np.ptp(pts, axis=0).max())
    set_camera(client, centre + factor * extent * np.array([1.0, -1.0, 0.75]), centre, settle=2.0)


def _grab_longest_axis(app, client, key):
    from cinegen.ui.browser import project

    origin, rot = app.state()["poses"][key]
    best = None
    for axis in range(3):
        a = np.array(project(client, origin))
        b = np.array(project(client, origin + 0.7 * app.gizmo_scale * rot[:, axis]))
        if best is None or np.linalg.norm(b - a) > np.linalg.norm(best[2] - best[1]):
            best = (axis, a, b)
    return best


def test_dragging_the_minidelta_platform_in_the_page_keeps_every_loop_closed(chromium):
    from cinegen.ui.browser import drag, open_page

    app = _raff_app(EXAMPLES / "minidelta.raff")
    try:
        key = "link5"  # the platform
        page, client = open_page(chromium, app)
        app.select_link(key)
        before = app.state()
        origin, rot = before["poses"][key]
        _look_at_robot(app, client)
        _shot(page, "minidelta_before")
        axis, a, b = _grab_longest_axis(app, client, key)
        direction = (b - a) / np.linalg.norm(b - a)
        drag(page, tuple(b), tuple(b + 50.0 * direction))
        time.sleep(1.0)
        _shot(page, "minidelta_after")
        after = app.state()
        moved = after["poses"][key][0] - origin
        assert np.linalg.norm(after["q"] - before["q"]) > 0.01, "joint values did not change"
        assert moved @ rot[:, axis] > 0.01, f"platform moved {moved}, not along gizmo axis {axis}"
        # the three loops stay closed (RAFF residuals) ...
        assert after["closure"] < 1e-9, after["closure"]
        # ... and, as a DELTA must, the platform translated without turning
        assert np.linalg.norm(after["poses"][key][1] - rot) < 1e-6
    finally:
        app.stop()


def test_editing_a_kleinfinger_parameter_in_the_page_changes_the_structure(chromium, arm5):
    from cinegen.ui.browser import open_page

    app = _raff_app(arm5)
    try:
        page, client = open_page(chromium, app)
        _look_at_robot(app, client, factor=1.6)
        _shot(page, "arm5_before_edit")
        before = app.state()["poses"]
        nq_before = app.robot.model.nq
        assert np.isclose(np.linalg.norm(before["link3"][0] - before["link2"][0]), 0.250)
        app.panels.param_dd.value = "link3"  # pick the elbow in the dialog (server side) ...
        app.defer(app.panels._build_param_dialog)
        time.sleep(0.8)
        field = page.get_by_label("d =", exact=True)  # ... and type its new d in the page
        field.fill("400")
        field.press("Enter")
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            poses = app.state()["poses"]
            if abs(np.linalg.norm(poses["link3"][0] - poses["link2"][0]) - 0.400) < 1e-9:
                break
            time.sleep(0.1)
        time.sleep(1.0)
        _shot(page, "arm5_after_edit")
        poses = app.state()["poses"]
        # Kleinfinger: link 3 sits at d along x of link 2 (gamma = epsilon = alpha = r = 0)
        rel = poses["link2"][1].T @ (poses["link3"][0] - poses["link2"][0])
        np.testing.assert_allclose(rel, [0.400, 0.0, 0.0], atol=1e-9)
        assert app.robot.model.nq == nq_before
        assert app.robot.link("link3").kleinfinger["d"] == pytest.approx(0.400)
        # the links beyond the elbow moved with it, the ones before did not
        assert np.linalg.norm(poses["link4"][0] - before["link4"][0]) > 0.1
        np.testing.assert_allclose(poses["link2"][0], before["link2"][0], atol=1e-12)
    finally:
        app.stop()


def test_a_file_saved_with_an_error_shows_line_and_column_then_a_fix_reloads_live(chromium, tmp_path):
    from cinegen.ui.browser import open_page

    text = ARM5
    path = tmp_path / "arm.raff"
    path.write_text(text)
    app = _raff_app(path, watch=True)
    try:
        page, _client = open_page(chromium, app)
        lines = text.splitlines()
        row = next(i for i, line in enumerate(lines) if line.strip().startswith("link 3"))
        col = lines[row].index("link 3") + 1
        broken = list(lines)
        broken[row] = lines[row].replace("link 3", "lnik 3", 1)
        path.write_text("\n".join(broken) + "\n")
        where = f":{row + 1}:{col}"
        page.get_by_text(where, exact=False).first.wait_for(timeout=PAGE_WAIT_MS)
        _shot(page, "reload_error")
        assert app.error is not None and where in app.error
        assert app.robot.model.nq == 5  # the old robot is kept
        fixed = text.replace("const UPPER_ARM 250.0", "const UPPER_ARM 330.0")
        path.write_text(fixed)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and app.error is not None:
            time.sleep(0.1)
        assert app.error is None
        time.sleep(0.5)
        poses = app.state()["poses"]
        assert np.linalg.norm(poses["link3"][0] - poses["link2"][0]) == pytest.approx(0.330, abs=1e-9)
        # the page drops the message once the fixed file is loaded (the browser may lag)
        page.get_by_text(where, exact=False).first.wait_for(state="detached", timeout=PAGE_WAIT_MS)
        assert page.get_by_text(where, exact=False).count() == 0
    finally:
        app.stop()


def test_two_browsers_share_the_world_and_a_joint_typed_in_one_is_forward_kinematics_in_both(chromium, arm5):
    from cinegen.ui.browser import open_page, slider_field

    app = _raff_app(arm5)
    try:
        page1, client1 = open_page(chromium, app)
        page2, client2 = open_page(chromium, app)
        for client in (client1, client2):
            _look_at_robot(app, client, factor=1.6)
        before = app.state()["poses"]
        shot2_before = _shot(page2, "shared_page2_before")
        # type a waist angle into page 1's slider field: a driven joint, forward kinematics
        field = slider_field(page1, "link1 (deg)")
        field.fill("40")
        field.press("Enter")
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and abs(app.state()["q"][0] - np.radians(40)) > 1e-9:
            time.sleep(0.1)
        time.sleep(1.5)
        after = app.state()
        assert after["q"][0] == pytest.approx(np.radians(40), abs=1e-9)
        assert app.loop.tracker.driven == {0: pytest.approx(np.radians(40))}
        # the waist turns about the vertical axis through the base: every later link origin
        # turns by 40 deg about z, at the same height and distance from the axis
        c, s = np.cos(np.radians(40)), np.sin(np.radians(40))
        rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        for key in ("link3", "link4", "link5"):
            np.testing.assert_allclose(after["poses"][key][0], rz @ before[key][0], atol=1e-9)
        # ... and the other browser shows it without doing anything
        changed = _changed_pixels(page2, shot2_before, "shared_page2_after", 300)
        assert changed > 300, f"page 2 changed in only {changed} pixels"
        assert len(app.server.get_clients()) == 2
    finally:
        app.stop()


def test_recording_from_the_page_exports_the_joint_trajectory_that_was_driven(chromium, tmp_path, arm5):
    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port, open_page
    from cinegen.teleop.recording import load_task

    app = UiApp(arm5, UiOptions(port=free_port(), watch=False, task_dir=tmp_path)).start()
    try:
        page, _client = open_page(chromium, app)
        page.get_by_role("button", name="Record").click(timeout=120_000)
        deadline = time.monotonic() + 5
        while not app.loop.recorder.recording and time.monotonic() < deadline:
            time.sleep(0.05)
        for k in range(20):  # a slow waist sweep, 0 -> 0.5 rad over ~1 s
            app.loop.drive(0, 0.025 * (k + 1))
            time.sleep(0.05)
        time.sleep(0.2)
        page.get_by_role("button", name="Stop recording").click(timeout=120_000)
        while app.loop.recorder.recording and time.monotonic() < deadline + 5:
            time.sleep(0.05)
        with page.expect_download() as download:
            page.get_by_role("button", name="Export CSV").click(timeout=120_000)
        saved = tmp_path / "download.csv"
        download.value.save_as(saved)
        traj = load_task(saved)  # the one task format, as cinegen teleop --record writes it
        assert traj.joint_names == app.joint_names()
        assert traj.duration > 0.8
        assert traj.q[0, 0] < 0.05 and traj.q[-1, 0] == pytest.approx(0.5, abs=1e-9)
        assert np.all(np.diff(traj.q[:, 0]) >= -1e-12)  # the sweep, in order
        assert np.abs(traj.q[:, 1:] - traj.q[0, 1:]).max() < 1e-9  # nothing else moved
        # play it back: the robot retraces it and ends where the task ended
        app.loop.drive(0, None)
        app.loop.set_q(app.robot.q0)
        page.get_by_role("button", name="Play").click(timeout=120_000)
        time.sleep(traj.duration + 0.8)
        np.testing.assert_allclose(app.state()["q"], traj.q[-1], atol=1e-6)  # the file keeps float32
    finally:
        app.stop()


@pytest.mark.timing
def test_a_teleop_session_feeds_the_scene_and_the_hand_gizmo_drives_it(chromium, arm5):
    teleop = pytest.importorskip("cinegen.teleop.session")
    from cinegen.ui.browser import open_page, set_camera
    from cinegen.ui.teleop_bridge import TeleopBridge

    app = _raff_app(arm5)
    session = teleop.TeleopSession(app.robot.source, None, settings=teleop.TeleopSettings(contacts=False))
    bridge = TeleopBridge(app, session).start()
    session.start()
    try:
        page, client = open_page(chromium, app)
        deadline = time.monotonic() + 20
        while session.snapshot() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        q_start = session.snapshot().q.copy()
        # the operator's hand moves 3 cm along x (device frame): the robot must follow
        hand = bridge.hand_position + np.array([0.03, 0.0, 0.0])
        app.hand.position = hand
        bridge._on_hand(__import__("pinocchio").SE3(np.eye(3), hand))
        time.sleep(1.5)
        snap = session.snapshot()
        np.testing.assert_allclose(snap.device_position, hand, atol=1e-12)  # the session got the hand
        assert np.linalg.norm(snap.q - q_start) > 1e-3, "the robot did not follow the hand"
        # the scene shows the session's robot (not the paused UI loop's) and the twin
        drawn = app.scene.link_poses(app._teleop.q)
        tool_frame = app.robot.link("link5").frame_id
        data = app.robot.model.createData()
        __import__("pinocchio").framesForwardKinematics(app.robot.model, data, snap.q)
        assert np.linalg.norm(drawn["link5"].translation - data.oMf[tool_frame].translation) < 0.05
        assert app.twin.root.visible
        np.testing.assert_allclose(app.twin.platform.position, app._teleop.device.platform_position, atol=1e-6)
        set_camera(client, (0.6, -1.4, 0.9), (0.0, -0.5, 0.35), settle=2.0)
        _shot(page, "teleop_twin")
    finally:
        session.stop()
        bridge.stop()
        app.stop()


# --- every robot of a world, and the initial camera ---------------------------------------------
WORKCELL = EXAMPLES / "workcell.raff"  # two robots (puma, arm5) and four obstacles


def _dismiss_toast(page) -> None:
    """Hide viser's "software WebGL" notification (it covers a corner of the view and
    appears some seconds after the page loads; a GPU browser never shows it)."""
    page.add_style_tag(content="#webgl-software-rendering { display: none !important; }")


def _settled_camera(client, timeout: float = 20.0) -> np.ndarray:
    """The camera position a page reports once the server has placed it (no longer
    viser's default (3, 3, 3) and unchanged for 0.5 s)."""
    deadline, last = time.monotonic() + timeout, None
    while time.monotonic() < deadline:
        pos = np.asarray(client.camera.position, float).copy()
        if last is not None and np.allclose(pos, last) and not np.allclose(pos, 3.0):
            return pos
        last = pos
        time.sleep(0.5)
    return np.asarray(client.camera.position, float)


def _free_view(shape) -> tuple[int, int]:
    """(width, height) px of the 3-D view beside viser's side panel."""
    from cinegen.ui.camera import free_fraction

    height, width = shape[:2]
    return int(free_fraction(width) * width), height


def _set_visible(app, visible: bool, robot_id=None) -> None:
    for rid, view in app.views.items():
        if robot_id is None or rid == robot_id:
            for node in [*view.scene.link_nodes.values(), *view.scene.obstacle_nodes]:
                node.visible = visible


def _drawn_box(page, app, name: str, robot_id=None) -> tuple[np.ndarray, np.ndarray]:
    """Pixels that change when the robot(s) and obstacles are shown: (mask, bbox x0 y0 x1 y1)."""
    _set_visible(app, False, robot_id)
    time.sleep(1.5)
    without = _shot(page, f"{name}_hidden")
    _set_visible(app, True, robot_id)
    deadline = time.monotonic() + 120
    while True:
        time.sleep(1.0)
        with_world = _shot(page, name)
        mask = np.abs(with_world - without).sum(axis=2) > 60
        if mask.sum() > 3000 or time.monotonic() > deadline:
            break
    ys, xs = np.nonzero(mask)
    return mask, (np.array([xs.min(), ys.min(), xs.max(), ys.max()]) if xs.size else np.zeros(4))


@pytest.mark.parametrize("world", ["workcell", "manipulator_5dof", "minidelta"])
def test_the_initial_camera_frames_the_whole_world_for_every_browser_even_one_that_joins_later(chromium, world):
    from cinegen.ui.browser import VIEWPORT, open_page, project

    app = _raff_app(EXAMPLES / f"{world}.raff")
    try:
        page, client = open_page(chromium, app)
        _dismiss_toast(page)
        _settled_camera(client)
        # the camera the browser reports: z up, every corner of every mesh's box in the free view
        np.testing.assert_allclose(client.camera.up_direction, (0.0, 0.0, 1.0), atol=1e-6)
        corners = app.world_corners()
        px = np.array([project(client, p) for p in corners])
        free_w, height = _free_view((VIEWPORT["height"], VIEWPORT["width"]))
        assert px[:, 0].min() >= 0 and px[:, 0].max() <= free_w, px[:, 0]
        assert px[:, 1].min() >= 0 and px[:, 1].max() <= height, px[:, 1]
        # ... and the picture: what the world draws spans most of the free view, none of it
        # under the side panel
        mask, box = _drawn_box(page, app, f"camera_{world}")
        span = (box[2] - box[0]) / free_w, (box[3] - box[1]) / height
        assert max(span) > 0.6, f"the world covers only {span} of the free view"
        assert mask[:, free_w + 10:].sum() < 0.01 * mask.sum(), "part of the world is under the panel"
        # a browser that connects later gets the same framing (not viser's default camera)
        page2, client2 = open_page(chromium, app)
        _dismiss_toast(page2)
        _settled_camera(client2)
        np.testing.assert_allclose(client2.camera.position, client.camera.position, atol=1e-6)
        np.testing.assert_allclose(client2.camera.look_at, client.camera.look_at, atol=1e-6)
        _shot(page2, f"camera_{world}_second_browser")
    finally:
        app.stop()


def test_both_robots_of_a_two_robot_world_are_drawn_and_each_follows_its_own_gizmo_drag(chromium):
    from cinegen.ui.browser import drag, open_page

    app = _raff_app(WORKCELL)
    try:
        first, second = app.robot_ids
        page, client = open_page(chromium, app)
        _dismiss_toast(page)
        _settled_camera(client)
        # each robot is really in the picture: hiding it changes pixels of the 3-D view
        boxes = {}
        for rid in (first, second):
            mask, boxes[rid] = _drawn_box(page, app, f"two_robots_{rid}", robot_id=rid)
            assert mask.sum() > 1000, f"robot {rid} changes only {mask.sum()} pixels"
        # a gizmo on each robot; drag the second robot's with the mouse, in the page
        app.select_link("link6", robot_id=first)
        app.set_active(second)
        app.select_link("link5")
        time.sleep(1.0)
        before = {rid: app.state(rid) for rid in (first, second)}
        assert app.views[first].gizmo.visible and app.views[second].gizmo.visible
        axis, a, b = _grab_longest_axis(app, client, "link5")
        origin, rot = before[second]["poses"]["link5"]
        direction = (b - a) / np.linalg.norm(b - a)
        _shot(page, "two_robots_drag_before")
        drag(page, tuple(b), tuple(b + 50.0 * direction))
        time.sleep(1.0)
        _shot(page, "two_robots_drag_after")
        after = {rid: app.state(rid) for rid in (first, second)}
        moved = after[second]["poses"]["link5"][0] - origin
        assert np.linalg.norm(after[second]["q"] - before[second]["q"]) > 0.01, "the second robot did not move"
        assert moved @ rot[:, axis] > 0.01, f"moved {moved}, not along gizmo axis {axis}"
        gizmo = np.asarray(app.views[second].gizmo.position)
        assert np.linalg.norm(after[second]["poses"]["link5"][0] - gizmo) < 2e-3  # its solver tracked it
        # the first robot holds its own gizmo target: it did not move at all
        np.testing.assert_allclose(after[first]["q"], before[first]["q"], atol=1e-9)
        # the side panel now shows the second robot's joints
        assert page.get_by_text("link5 (deg)").count() >= 1
    finally:
        app.stop()
