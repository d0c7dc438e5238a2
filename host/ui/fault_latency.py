"""How long a device fault takes to reach the operator's page (#21): a supply sag injected
in the simulator, N times, each timed from the faulted state's arrival at the host to the
banner's change in the page's DOM, split where the time goes.

    .venv/bin/python -m cinegen.ui.fault_latency [--cycles 10] [--doc docs/ui.md]
    (make bench-ui-fault)

The stages, all on one clock (epoch ms; the page's Date.now() and the host's time.time()):
- sent: the banner's HTML handed to viser (`DevicePanel.changed_at`);
- wire: viser's message window that carries it handed to the websocket;
- rx: that batch in the page's main thread (from viser's websocket worker);
- dom: the banner's new state in the DOM (a MutationObserver, before the page paints).

The host side is the demo's own code (`cinegen.demo.Demo`: the UI server, the teleop
session, the simulated device); the page is headless Chromium with software WebGL.
The test (host/tests/test_ui_operator.py) runs the same cycles beside the rest of the
suite and records the times; `make bench-ui-fault` runs them on the demo's real-time
device and writes the table into docs/ui.md.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

from cinegen.docblock import write_block

REPO = Path(__file__).resolve().parents[2]
BEGIN, END = "<!-- bench-ui-fault:begin -->", "<!-- bench-ui-fault:end -->"
GOAL_MS = 100.0  # #21: in the page within 100 ms of the device reporting it
STAGES = {"sent": "banner handed to viser", "wire": "viser's window on the websocket",
          "rx": "in the page's main thread", "dom": "in the page's DOM"}

# the time (Date.now(), epoch ms) at which the banner first said each state: a
# MutationObserver callback runs right after the DOM change, before the page paints
WATCH_BANNER = """
window.__cgBanner = {};
new MutationObserver(() => {
  for (const el of document.querySelectorAll('[data-device-state]')) {
    const kind = el.getAttribute('data-device-state');
    if (!(kind in window.__cgBanner)) window.__cgBanner[kind] = Date.now();
  }
}).observe(document, {subtree: true, childList: true, attributes: true, characterData: true});
// and when the batch that carried each banner state reached the page's main thread from
// viser's websocket worker (before it waits in the page's message queue)
window.__cgRx = {};
const CgWorker = window.Worker;
window.Worker = function (...args) {
  const w = new CgWorker(...args);
  w.addEventListener('message', (e) => {
    const d = e.data;
    if (!d || d.type !== 'message_batch') return;
    for (const m of d.messages) {
      const c = m.type === 'GuiUpdateMessage' && m.updates && m.updates.content;
      if (typeof c !== 'string') continue;
      const k = /data-device-state='([a-z_]+)'/.exec(c);
      if (k && !(k[1] in window.__cgRx)) window.__cgRx[k[1]] = Date.now();
    }
  });
  return w;
};
window.Worker.prototype = CgWorker.prototype;
// the page's frame intervals (ms, the last 200): a GUI update queued behind scene
// updates waits in the page for the frame being drawn
window.__cgFrames = [];
let cgLast = null;
const cgFrame = (t) => {
  if (cgLast !== null) { window.__cgFrames.push(t - cgLast); if (window.__cgFrames.length > 200) window.__cgFrames.shift(); }
  cgLast = t;
  requestAnimationFrame(cgFrame);
};
requestAnimationFrame(cgFrame);
"""


@contextlib.contextmanager
def watch_wire():
    """{banner state: time.time() when viser's window that carried it was handed to the
    websocket}, for every client that connects inside the block."""
    from viser.infra import _async_message_buffer as amb

    seen: dict[str, float] = {}
    original = amb.AsyncMessageBuffer.window_generator

    def window_generator(self, *args, **kwargs):
        inner = original(self, *args, **kwargs)

        async def watched():
            try:
                async for window in inner:
                    for m in window:
                        content = (getattr(m, "updates", None) or {}).get("content")
                        kind = re.search(r"data-device-state='([a-z_]+)'", content) if isinstance(content, str) else None
                        if kind and kind.group(1) not in seen:
                            seen[kind.group(1)] = time.time()
                    yield window
            finally:
                await inner.aclose()

        return watched()

    amb.AsyncMessageBuffer.window_generator = window_generator
    try:
        yield seen
    finally:
        amb.AsyncMessageBuffer.window_generator = original


def _epoch_of(perf_t: float) -> float:
    """time.perf_counter() (CLOCK_MONOTONIC, the same in every process) as epoch seconds."""
    return time.time() - (time.perf_counter() - perf_t)


def open_watched_page(b, demo, timeout_s: float = 300.0):
    """A page on the demo with the watchers installed, its banner showing forces enabled
    (a fault the machine's load caused before, heartbeat_timeout, cleared from the page)."""
    from cinegen.ui.browser import open_page

    page, _client = open_page(b, demo.app, setup=lambda p: p.add_init_script(WATCH_BANNER), timeout=timeout_s)
    page.wait_for_selector("[data-device-state]", state="attached", timeout=timeout_s * 1e3)
    for _attempt in range(3):
        if demo.app.device_panel.kind != "fault":
            break
        # (force: a page drawing a frame every few seconds never looks "stable" to Playwright)
        page.get_by_role("button", name="Clear fault and continue").click(timeout=120_000, force=True)
        with contextlib.suppress(Exception):  # faulted again meanwhile: try again
            page.wait_for_selector("[data-device-state='forces_enabled']", state="attached", timeout=60_000)
    page.wait_for_selector("[data-device-state='forces_enabled']", state="attached", timeout=120_000)
    return page


def one_fault(page, demo, wire: dict) -> dict:
    """Inject a supply sag, wait until the page shows it: each stage's time (s) after the
    faulted state's arrival at the host, the banner's text and the session's faults."""
    page.evaluate("window.__cgBanner = {}; window.__cgRx = {}")
    wire.clear()
    demo.sim.inject("supply_sag", voltage=5.0)  # below the firmware's minimum: supply_undervoltage
    page.wait_for_selector("[data-device-state='fault']", state="attached", timeout=120_000)
    t_dom = page.evaluate("window.__cgBanner['fault']") / 1e3
    t_rx = (page.evaluate("window.__cgRx['fault'] || 0") or 0) / 1e3
    snap = demo.session.snapshot()
    t_state = _epoch_of(snap.halted_since) if snap.halted_since is not None else float("nan")
    frames = page.evaluate("window.__cgFrames.slice(-30)")
    return {"frame": float(np.median(frames)) / 1e3 if frames else float("nan"),
            "sent": demo.app.device_panel.changed_at - t_state, "wire": wire.get("fault", float("nan")) - t_state,
            "rx": t_rx - t_state, "dom": t_dom - t_state,
            "halted": snap.halted, "faults": tuple(snap.faults), "text": page.locator("[data-device-state]").inner_text()}


def clear_from_page(page, demo) -> None:
    """The cause gone (the supply back), the operator clears the fault from the page."""
    demo.sim.inject("clear")
    page.get_by_role("button", name="Clear fault and continue").click(timeout=120_000, force=True)
    page.wait_for_selector("[data-device-state='forces_enabled']", state="attached", timeout=120_000)


def cycles(page, demo, wire: dict, n: int) -> list[dict]:
    """n faults, each shown and then cleared from the page but the last (left showing)."""
    rows = []
    for k in range(n):
        rows.append(one_fault(page, demo, wire))
        if k < n - 1:
            clear_from_page(page, demo)
    return rows


def summary(rows: list[dict]) -> dict[str, np.ndarray]:
    """stage -> its times over the cycles, ms."""
    return {key: np.array([r[key] for r in rows]) * 1e3 for key in ("frame", *STAGES)}


def table(rows: list[dict], header: str) -> str:
    ms = summary(rows)
    out = [header, "", "| stage | median | min | max |", "|---|---|---|---|"]
    for key, what in STAGES.items():
        v = ms[key]
        out.append(f"| {what} | {np.median(v):.1f} ms | {v.min():.1f} ms | {v.max():.1f} ms |")
    worst = float(ms["dom"].max())
    out += ["", f"The page's frame interval around the faults: median {np.median(ms['frame']):.0f} ms "
                f"(a GUI update queued behind scene updates waits in the page for the frame being drawn).", "",
            f"Goal (#21): every fault in the page's DOM within {GOAL_MS:.0f} ms of the host receiving the "
            f"device's faulted state: {'met' if worst < GOAL_MS else 'NOT met'} in this run "
            f"(slowest {worst:.0f} ms of {len(rows)})."]
    return "\n".join(out)


def write_doc(text: str, doc: Path) -> None:
    write_block(doc, BEGIN, END, f"\n{text}\n", "bench-ui-fault")


def main(argv=None) -> int:
    from cinegen import raff
    from cinegen.demo import Demo
    from cinegen.ui.browser import VIEWPORT, browser, chromium_missing_reason, free_port

    ap = argparse.ArgumentParser(prog="make bench-ui-fault", description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--doc", type=Path, default=REPO / "docs" / "ui.md")
    ap.add_argument("--device", default="sim-process",
                    help="the demo's device (default, as `make demo` runs: `cinegen sim` and the teleop session "
                         "in processes of their own)")
    args = ap.parse_args(argv)
    logging.getLogger("cinegen").setLevel(logging.ERROR)  # each fault is logged: the table says it
    reason = chromium_missing_reason()
    if reason:
        print(f"bench-ui-fault: skipped: {reason}", file=sys.stderr)
        return 0
    load = os.getloadavg()[0]
    with watch_wire() as wire:
        demo = Demo(raff.example("workcell"), port=free_port(), device_url=args.device).start()
        try:
            with browser() as b:
                page = open_watched_page(b, demo)
                rows = cycles(page, demo, wire, args.cycles)
                clear_from_page(page, demo)
        finally:
            demo.stop()
    bad = [r for r in rows if r["halted"] != "fault" or "supply_undervoltage" not in r["faults"]]
    if bad:
        print(f"bench-ui-fault: another fault came first ({bad[0]['faults']}); the machine is too loaded to measure",
              file=sys.stderr)
        return 1
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    where = "`make demo` as shipped: `cinegen sim` and the teleop session in processes of their own" \
        if args.device == "sim-process" else f"the device {args.device}"
    header = (f"Measured {stamp} by `make bench-ui-fault` ({args.cycles} supply sags injected in the demo's "
              f"simulated device ({where}), each cleared from the page; the work cell, headless Chromium "
              f"(SwiftShader, {VIEWPORT['width']}x{VIEWPORT['height']}); {os.cpu_count()} CPU cores, load "
              f"average {load:.1f} at the start). Times after the faulted state's arrival at the host:")
    text = table(rows, header)
    print(text)
    write_doc(text, args.doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
