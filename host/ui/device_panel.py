"""The device banner at the top of the side panel: what the operator must not miss.

State, active faults by name with what to do, the force the device applied (its own echo)
beside the one the host commanded, link health (state rate, largest gap), and any loop
of the UI or the session that failed. Green while forces are on, red in fault (or when
the session stopped driving the robot), grey otherwise. In fault a button "Clear fault
and continue" calls the session's `resume` (clear, home again if needed, forces on, the
mapping re-anchored where the hand is now).

The banner's root element carries `data-device-state` (the state, or "fault" whenever
the robot is not driven) so a test or a script can wait for it in the page's DOM.
"""

from __future__ import annotations

import html
import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from cinegen.device.faults import advice

log = logging.getLogger(__name__)

GREEN, RED, GREY = "#1b7f3a", "#c01616", "#666"


@dataclass
class DeviceReport:
    """What the banner shows (SI); built by the teleop bridge from the session."""

    state: str | None = None
    faults: tuple = ()
    halted: str | None = None  # why the robot is not driven (None: it is)
    commanded: np.ndarray | None = None  # N, the host's last command
    applied: np.ndarray | None = None  # N, what the device reports it applied
    rate_hz: float | None = None  # device states per second at the host
    gap_ms: float | None = None  # largest gap between two states (window)
    send_gap_ms: float | None = None  # largest silence of the host's sends
    refresh_deferred: int = 0  # contact-model refreshes held back while the link was behind
    source: str = ""


def _norm(v) -> str:
    return "–" if v is None else f"{float(np.linalg.norm(v)):.2f} N"


def render(report: DeviceReport | None, errors: dict[str, str]) -> tuple[str, str]:
    """(data-device-state, HTML) of the banner."""
    if report is None or report.state is None:
        kind, colour, head = "none", GREY, "no device state yet"
    elif report.state == "fault" or report.halted is not None:
        kind, colour = "fault", RED
        head = "FAULT" if report.state == "fault" else f"STOPPED ({report.state})"
    else:
        kind = report.state
        colour = GREEN if report.state == "forces_enabled" else GREY
        head = report.state.replace("_", " ")
    lines = [f"<b style='font-size:1.1em'>{html.escape(head)}</b>"
             + (f" · {html.escape(report.source)}" if report is not None and report.source else "")]
    if report is not None:
        for name in report.faults:
            lines.append(f"<b>{html.escape(name)}</b>: {html.escape(advice(name))}")
        if report.halted is not None:
            why = "the device is in fault" if report.halted == "fault" else report.halted
            lines.append(f"robot not driven: {html.escape(why)}. Press <b>Clear fault and continue</b> "
                         "when the cause is gone.")
        lines.append(f"force commanded {_norm(report.commanded)} · applied {_norm(report.applied)}")
        if report.rate_hz is not None:
            link = f"link {report.rate_hz:.0f} Hz · largest gap {report.gap_ms:.1f} ms"
            if report.send_gap_ms is not None:
                link += f" · host silence {report.send_gap_ms:.1f} ms"
            if report.refresh_deferred:
                # the wall the device renders lags the robot's: the link carries fewer frames than the host sends
                link += (f" · <b>link behind</b>: {report.refresh_deferred} contact refreshes deferred "
                         "(the device's wall lags the robot's)")
            lines.append(link)
    for where, text in errors.items():
        lines.append(f"<b>{html.escape(where)} failed</b>: {html.escape(text)}")
        if kind != "fault":
            colour = RED
    return kind, banner_html("data-device-state", kind, colour, lines)


def banner_html(attribute: str, kind: str, colour: str, lines: list[str]) -> str:
    """A banner of the side panel: `lines` (HTML) on `colour`, its `attribute` (e.g.
    data-device-state) set to `kind` for the page's tests and scripts."""
    return (f"<div {attribute}='{kind}' style='background:{colour};color:#fff;padding:6px 8px;"
            f"border-radius:6px;line-height:1.35'>{'<br>'.join(lines)}</div>")


class DevicePanel:
    """The banner and its button, at the top of the side panel (server-global)."""

    def __init__(self, server):
        gui = server.gui
        self._server = server
        self.banner = gui.add_html(render(None, {})[1], order=-1000)
        self.resume_btn = gui.add_button("Clear fault and continue", color="red", visible=False, order=-999)
        self.resume_btn.on_click(lambda _e: self._resume())
        self.report: DeviceReport | None = None
        self.errors: dict[str, str] = {}  # loop name -> its last exception (shown until cleared)
        self.kind = "none"
        self.on_resume: Callable[[], None] | None = None
        self.resume_error: str | None = None
        self._lock = threading.Lock()
        self._shown = ""
        self._shown_errors: dict[str, str] = {}
        self._shown_at = 0.0
        self.number_period = 0.25  # s between updates that only change numbers
        self.changed_at = 0.0  # time.time() of the last change of `kind` sent to the page

    def show(self, report: DeviceReport | None) -> None:
        self.report = report
        self._push()

    def show_error(self, where: str, text: str | None) -> None:
        """A loop of the UI or the session failed (text) or is well again (None)."""
        if text is None:
            self.errors.pop(where, None)
        else:
            self.errors[where] = text
        self._push()

    def _push(self) -> None:
        with self._lock:
            errors = dict(self.errors)
            if self.resume_error:
                errors["clear fault"] = self.resume_error
            kind, content = render(self.report, errors)
            now = time.monotonic()
            if content == self._shown:
                return
            # a change of state or errors goes out at once; changing numbers a few times a second
            if kind == self.kind and errors == self._shown_errors and now - self._shown_at < self.number_period:
                return
            self._shown, self._shown_errors, self._shown_at = content, errors, now
            changed = kind != self.kind
            if changed:  # (stamped before the push: viser's loop may send it at once)
                self.changed_at = time.time()
            self.banner.content = content
            self.resume_btn.visible = kind == "fault" and self.on_resume is not None
            # `kind` last: whoever reads it (another thread, unlocked) finds the banner and the
            # button already set for it (a test saw "fault" with the button still hidden)
            self.kind = kind
            if changed:
                self._server.flush()  # a new state goes out now, not at the end of viser's 1/60 s window

    def _resume(self) -> None:
        if self.on_resume is None:
            return
        self.resume_btn.disabled = True
        try:
            self.on_resume()
            self.resume_error = None
        except Exception as exc:  # noqa: BLE001  (shown in the banner: what is still wrong)
            log.warning("clear fault and continue: %s", exc)
            self.resume_error = str(exc)
        finally:
            self.resume_btn.disabled = False
        self._push()
