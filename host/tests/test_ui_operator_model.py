"""The operator's view without a browser: the banner's content, the twin's solid links,
the arrow and grip sizes (closed forms)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st


def test_the_banner_is_red_in_fault_with_each_fault_and_what_to_do_and_green_when_forces_are_on():
    from cinegen.ui.device_panel import GREEN, GREY, RED, DeviceReport, render

    kind, html = render(DeviceReport(state="fault", faults=("overforce", "workspace_limit"), halted="fault",
                                     commanded=np.zeros(3), applied=np.array([0.0, 0.0, 1.5]),
                                     rate_hz=998.0, gap_ms=4.25, send_gap_ms=9.5), {})
    assert kind == "fault" and f"background:{RED}" in html and "data-device-state='fault'" in html
    assert "overforce</b>: a force command was clipped" in html and "workspace_limit</b>: the handle went" in html
    assert "commanded 0.00 N · applied 1.50 N" in html and "998 Hz · largest gap 4.2 ms" in html
    assert "Clear fault and continue" in html
    kind, html = render(DeviceReport(state="forces_enabled", commanded=np.array([3.0, 4.0, 0.0])), {})
    assert kind == "forces_enabled" and f"background:{GREEN}" in html and "commanded 5.00 N" in html
    # a failed loop turns it red whatever the device says
    kind, html = render(DeviceReport(state="forces_enabled"), {"ui-scene": "RuntimeError: x (restarted 1×)"})
    assert kind == "forces_enabled" and f"background:{RED}" in html and "ui-scene failed" in html
    kind, html = render(None, {})
    assert kind == "none" and f"background:{GREY}" in html
    # the session stopped by an error while the device still has forces on: not driven, red
    kind, html = render(DeviceReport(state="forces_enabled", halted="error: ValueError: y"), {})
    assert kind == "fault" and "STOPPED (forces_enabled)" in html and "ValueError: y" in html


def test_the_banner_says_the_link_is_behind_only_once_a_contact_refresh_was_deferred():
    from cinegen.teleop.cli import status_line
    from cinegen.device.state import LinkStatistics
    from cinegen.ui.device_panel import DeviceReport, render

    link = dict(state="forces_enabled", rate_hz=998.0, gap_ms=4.0, send_gap_ms=9.0)
    assert "link behind" not in render(DeviceReport(**link), {})[1]
    assert "<b>link behind</b>: 3 contact refreshes deferred" in render(DeviceReport(**link, refresh_deferred=3), {})[1]
    # the same in `cinegen teleop`'s status line, from the client's own statistics
    stats = LinkStatistics()
    snap = type("Snap", (), dict(device_state="forces_enabled", halted=None, faults=(), device_force=None,
                                 applied_force=None, sigma_min=0.1, contacts=(), energy=0.0))()
    assert "LINK BEHIND" not in status_line(snap, stats)
    stats.refresh_deferred = 7
    assert status_line(snap, stats).endswith("LINK BEHIND: 7 contact refreshes deferred")


def test_a_1_n_arrow_is_7_cm_long_and_nothing_is_drawn_below_0_05_n():
    from cinegen.ui.overlays import arrow_length, force_segment

    assert arrow_length(1.0) == pytest.approx(0.07)
    assert arrow_length(100.0) == 0.4
    p = np.array([0.1, 0.2, 0.3])
    seg = force_segment(p, [0.0, 0.0, 0.05])  # exactly at the limit: drawn
    assert seg is not None and np.allclose(seg[0, 1] - seg[0, 0], [0, 0, arrow_length(0.05)], atol=1e-7)
    assert force_segment(p, [0.0, 0.0, np.nextafter(0.05, 0)]) is None  # just below: not drawn
    seg = force_segment(p, [3.0, 4.0, 0.0])
    d = seg[0, 1] - seg[0, 0]
    assert np.allclose(d / np.linalg.norm(d), [0.6, 0.8, 0.0], atol=1e-6)


def test_the_grip_size_for_a_camera_is_the_pinhole_closed_form():
    from cinegen.ui.hand import metres_for_pixels

    # 100 px of a 1000 px view, 60 deg field of view, 2 m away: 2 * 2 * tan(30 deg) * 0.1
    assert metres_for_pixels(100.0, 2.0, math.radians(60.0), 1000.0) == pytest.approx(0.4 * math.tan(math.radians(30)))


@pytest.fixture(scope="module")
def twin():
    import viser

    from cinegen.ui.browser import free_port
    from cinegen.ui.twin import DeviceTwin

    server = viser.ViserServer(port=free_port(), verbose=False)
    yield DeviceTwin(server, origin=(0.0, 0.0, 0.0))
    server.stop()


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-0.05, 0.05), y=st.floats(-0.05, 0.05), z=st.floats(-0.22, -0.13))
def test_the_twin_is_solid_links_whose_ends_are_the_delta_joints(twin, x, y, z):
    from cinegen.ui.twin import DeviceTwinState, delta_arm_angles, delta_points
    import pinocchio as pin

    p = np.array([x, y, z])
    twin.update(DeviceTwinState(platform_position=p, state="forces_enabled"))
    pts = delta_points(twin.geom, p, delta_arm_angles(twin.geom, p))
    sh, el, at = pts["shoulders"], pts["elbows"], pts["attach"]
    ends = [(sh[i], sh[(i + 1) % 3]) for i in range(3)] + [(sh[i], el[i]) for i in range(3)] + \
        [(el[i], at[i]) for i in range(3)]
    for cyl, (a, b) in zip(twin.links, ends):
        w, qx, qy, qz = cyl.wxyz
        axis = pin.Quaternion(w, qx, qy, qz).toRotationMatrix()[:, 2]
        c, h = np.asarray(cyl.position), cyl.height
        got = sorted([tuple(np.round(c - h / 2 * axis, 9)), tuple(np.round(c + h / 2 * axis, 9))])
        want = sorted([tuple(np.round(a, 9)), tuple(np.round(b, 9))])
        assert np.allclose(got, want, atol=1e-7)


def test_the_twin_turns_red_in_fault():
    import viser

    from cinegen.ui.browser import free_port
    from cinegen.ui.twin import FAULT_RED, DeviceTwin, DeviceTwinState

    server = viser.ViserServer(port=free_port(), verbose=False)
    try:
        t = DeviceTwin(server)
        t.update(DeviceTwinState(platform_position=np.array([0, 0, -0.17]), state="fault", faults=("overforce",)))
        assert tuple(t.platform.color) == FAULT_RED and all(tuple(c.color) == FAULT_RED for c in t.links)
        assert "FAULT" in t.label.text
    finally:
        server.stop()


def test_the_page_exports_the_one_task_format_that_cinegen_teleop_writes(tmp_path):
    from pathlib import Path

    from cinegen.teleop.recording import FORMAT, load_task
    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port
    from cinegen.ui.recording import Trajectory

    repo = Path(__file__).resolve().parents[2]
    app = UiApp(repo / "raff" / "examples" / "manipulator_5dof.raff",
                UiOptions(port=free_port(), watch=False, loop_process=False, task_dir=tmp_path))
    try:
        names = app.joint_names()
        t = np.linspace(0.0, 1.0, 11)
        q = np.outer(t, np.arange(1, len(names) + 1) * 0.1)
        app.last_trajectory = Trajectory(names, t + 5.0, q, app.robot.name)
        for fmt in ("csv", "json"):
            path = app.export(fmt)
            task = load_task(path)
            assert task.joint_names == names and np.allclose(task.t, t, atol=1e-6)
            assert np.allclose(task.q, q, atol=1e-6)  # float32 values
            assert np.allclose(task.qd, np.arange(1, len(names) + 1) * 0.1, atol=1e-4)  # the ramp's slope
        assert FORMAT in (tmp_path / f"{app.robot.name}-task.json").read_text()
    finally:
        app.server.stop()


def _hue(rgb) -> tuple[float, float]:
    """(hue in degrees, saturation) of an sRGB colour (0-255)."""
    import colorsys

    h, s, _v = colorsys.rgb_to_hsv(*(c / 255.0 for c in rgb))
    return 360.0 * h, s


def test_the_force_arrows_violet_is_a_hue_no_other_scene_node_has():
    """Every colour the scene uses (each node of a demo-like page: two robots, the world's
    obstacles, overlays, contacts, the twin, the hand, and the ramps that recolour them:
    load, singularity, device state), and viser's own gizmo colours, is at least 40 deg of
    hue from the force arrows' violet or a grey; only the two force arrows are violet. This
    is what lets the browser test find an arrow in a screenshot by its colour alone."""
    from cinegen import raff
    from cinegen.ui.app import UiApp, UiOptions
    from cinegen.ui.browser import free_port
    from cinegen.ui.overlays import FORCE_VIOLET, singularity_colour
    from cinegen.ui.scene import load_colour
    from cinegen.ui.twin import Contact, DeviceTwinState, TeleopFrame, twin_colour

    app = UiApp(raff.example("workcell"), UiOptions(port=free_port(), watch=False, loop_process=False)).start()
    try:
        app.add_hand_gizmo(lambda pose: None)
        tool = np.array([0.3, 0.0, 0.5])
        app.feed(TeleopFrame(t=0.0, force_point=tool, force=np.array([0.0, 0.0, 2.0]),
                             contacts=[Contact(point=tool, normal=np.array([0.0, 0.0, 1.0]))],
                             device=DeviceTwinState(platform_position=np.array([0.0, 0.0, -0.17]),
                                                    force=np.array([0.0, 0.0, 2.0]), state="forces_enabled")))
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (app.forces.arrow.visible and app.twin.force.visible):
            time.sleep(0.05)
        assert app.forces.arrow.visible and app.twin.force.visible
        colours: dict[str, list] = {}
        for name, handle in app.server.scene._handle_from_node_name.items():
            for attr in ("color", "colors"):
                value = getattr(handle, attr, None)
                if value is not None and not isinstance(value, str):
                    colours.setdefault(name, []).extend(map(tuple, np.asarray(value).reshape(-1, 3).tolist()))
    finally:
        app.stop()
    arrows = {"/overlay/reaction", "/twin/force"}
    assert all(set(colours[n]) == {FORCE_VIOLET} for n in arrows), {n: colours[n] for n in arrows}
    others = [(n, c) for n, cs in colours.items() if n not in arrows for c in cs]
    others += [(f"load {x:.2f}", load_colour(x)) for x in np.linspace(0, 1, 101)]
    others += [(f"singularity {s:.3f}", singularity_colour(s)) for s in np.linspace(0, 0.1, 101)]
    others += [(f"twin {k}", twin_colour(DeviceTwinState(platform_position=np.zeros(3), state=k, halted=h)))
               for k, h in (("fault", None), ("forces_enabled", None), ("ready", None), ("forces_enabled", "x"))]
    # viser's own: the transform gizmo's axes and their hover colour (drei PivotControls)
    others += [("viser gizmo", (0xFF, 0x20, 0x60)), ("viser gizmo", (0x20, 0xDF, 0x80)),
               ("viser gizmo", (0x20, 0x80, 0xFF)), ("viser gizmo hover", (0xFF, 0xFF, 0x40))]
    assert len(colours) > 40
    violet, _ = _hue(FORCE_VIOLET)
    for name, c in others:
        h, s = _hue(c)
        dh = min(abs(h - violet), 360.0 - abs(h - violet))
        assert s < 0.15 or dh >= 40.0, f"{name} {c}: hue {h:.0f} deg, {dh:.0f} deg from the force violet"


def test_the_panels_kind_changes_only_once_the_banner_and_the_button_show_it():
    """Another thread reads `kind` without the lock (the demo's tests, the fault-latency
    bench): when it reads "fault", the banner and the clear button are already set."""
    from types import SimpleNamespace

    from cinegen.ui.device_panel import DevicePanel, DeviceReport

    widgets = []

    def widget(*args, **kwargs):
        widgets.append(SimpleNamespace(content="", visible=kwargs.get("visible", True), on_click=lambda f: None))
        return widgets[-1]

    server = SimpleNamespace(gui=SimpleNamespace(add_html=widget, add_button=widget), flush=lambda: None)
    seen = []

    class Watched(DevicePanel):
        def __setattr__(self, name, value):
            if name == "kind" and hasattr(self, "banner"):
                seen.append((value, "supply_undervoltage" in self.banner.content, self.resume_btn.visible))
            super().__setattr__(name, value)

    panel = Watched(server)
    panel.on_resume = lambda: None
    seen.clear()  # (its constructor starts at "none")
    panel.show(DeviceReport(state="fault", faults=("supply_undervoltage",), halted="fault"))
    assert seen == [("fault", True, True)]
