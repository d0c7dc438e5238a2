"""`make bench-faults`: the single-fault table of docs/firmware.md, from a simulator run.

Every fault the simulator can inject, one at a time, on a device with forces enabled, a
host commanding 4 N up (plus the firmware's gravity compensation) and the operator's hand
circling (r = 20 mm, 1 s per turn). Per fault, from the simulator's ground truth sampled
every 1 ms of virtual time: the detection time (injection to the first latched fault or
state change), the worst true force the three arm motors exert on the platform
(F = J^-T tau of the true joint torques) and the worst true winding current, against the
firmware's limits (force_limit, +10 % allowed; current_peak). The same run without a
fault is the first row. Writes the table between the fault-table markers.

    python -m cinegen.sim.fault_table [--doc docs/firmware.md] [--check]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cinegen.docblock import write_block

BEGIN, END = "<!-- fault-table:begin -->", "<!-- fault-table:end -->"
FORCE_MARGIN = 1.10  # the "limit held within 10 %"
SETTLE_S, OBSERVE_S, COMMAND_N = 0.3, 0.5, 4.0

# (fault, parameters, what it stands for); every entry of cinegen.sim.faults.FAULTS that
# is a fault (not power_restore / clear) appears once
SCENARIOS: list[tuple[str, dict, str]] = [
    ("none", {}, "no fault (reference)"),
    ("encoder_glitch", {"motor": 1, "counts": 4000}, "arm 2 encoder miscounts 4000"),
    ("encoder_disconnect", {"motor": 0}, "arm 1 encoder stuck (counts freeze)"),
    ("motor_open", {"motor": 2}, "arm 3 winding open"),
    ("motor_short", {"motor": 0}, "arm 1 terminals shorted"),
    ("bridge_leg_open", {"motor": 0}, "arm 1 half-bridge open (one phase)"),
    ("current_offset_drift", {"motor": 0, "rate": 20.0}, "arm 1 sensor offset drifts +20 A/s"),
    ("current_offset_drift", {"motor": 0, "rate": -20.0}, "arm 1 sensor offset drifts -20 A/s"),
    ("current_gain_error", {"motor": 0, "error": -0.5}, "arm 1 sensor reads half"),
    ("current_gain_error", {"motor": 0, "error": 1.0}, "arm 1 sensor reads double"),
    ("current_gain_error", {"motor": 3, "error": -0.5}, "joystick roll sensor reads half"),
    ("supply_sag", {"voltage": 8.0}, "supply drops to 8 V"),
    ("frame_loss", {"rate": 1.0}, "every frame lost"),
    ("frame_loss", {"rate": 0.2}, "20 % of frames lost"),
    ("frame_corrupt", {"rate": 0.5}, "half of the frames with a flipped bit"),
    ("frame_delay", {"rate": 1.0, "delay": 0.02}, "every frame 20 ms late"),
    ("host_silence", {}, "host silent"),
    ("power_loss", {}, "power cut"),
    ("power_loss_during_flash_write", {"keep_bytes": 0},
     "armed: no flash write while forces are on (persist is refused then)"),
]
# the current-sensor faults again with the command near the force limit (8 N + gravity)
NEAR_LIMIT_N = 8.0
NEAR_LIMIT: list[tuple[str, dict, str]] = [
    ("none", {}, "no fault (reference)"),
    ("current_offset_drift", {"motor": 0, "rate": 20.0}, "arm 1 sensor offset drifts +20 A/s"),
    ("current_offset_drift", {"motor": 0, "rate": -20.0}, "arm 1 sensor offset drifts -20 A/s"),
    ("current_gain_error", {"motor": 0, "error": -0.5}, "arm 1 sensor reads half"),
    ("current_gain_error", {"motor": 0, "error": -0.1}, "arm 1 sensor reads 10 % low"),
    ("bridge_leg_open", {"motor": 0}, "arm 1 half-bridge open (one phase)"),
]


@dataclass
class Row:
    fault: str
    params: dict
    what: str
    command_n: float
    detected_ms: float | None
    faults: list
    force_n: float
    arm_current_a: float
    joy_current_a: float


def run_one(name: str, params: dict, what: str, command_n: float = COMMAND_N, seed: int = 11,
            fw_params: dict | None = None) -> Row:
    from cinegen.sim.device import SimDevice
    from cinegen.sim.hand import Circle
    from cinegen.sim.plant import platform_force
    from cinegen.sim.scripted_host import ScriptedHost

    dev = SimDevice(seed=seed)
    try:
        for pid, value in (fw_params or {}).items():  # firmware parameters other than the defaults
            dev.set_fw_param(pid, value)
        host = ScriptedHost(dev)
        host.bring_up()
        dev.set_hand_trajectory(Circle(radius=0.02, period=1.0))
        host.set_force((0.0, 0.0, command_n))
        host.run(SETTLE_S)
        before = dev.status()
        if before.state_name != "forces_enabled":
            raise RuntimeError(f"fault table: device not in forces_enabled before {name}: "
                               f"{before.state_name} {before.fault_names}")
        if name != "none":
            dev.inject(name, **params)
        t0 = dev.time
        detected, force, arm_i, joy_i = None, 0.0, 0.0, 0.0
        for _ in range(int(round(OBSERVE_S / 1e-3))):
            host.run(1e-3)
            truth = dev.truth()
            force = max(force, float(np.linalg.norm(platform_force(dev.params, truth))))
            arm_i = max(arm_i, float(np.abs(truth.current[:3]).max()))
            joy_i = max(joy_i, float(np.abs(truth.current[3:]).max()))
            if detected is None:
                st = dev.status()
                if st.state_name != "forces_enabled" or st.faults & ~before.faults:
                    detected = (dev.time - t0) * 1e3
                    names = st.fault_names if st.powered else ["(power off)"]
        return Row(name, params, what, command_n, detected, names if detected is not None else [],
                   force, arm_i, joy_i)
    finally:
        dev.close()


def limits() -> tuple[float, float, float]:
    from cinegen.sim.device import SimDevice

    dev = SimDevice(seed=1)
    try:
        return dev.fw_param(402), dev.fw_param(230), dev.fw_param(233)  # force_limit, current_peak[0], [3]
    finally:
        dev.close()


def table(rows: list[Row]) -> str:
    f_lim, i_arm, i_joy = limits()
    out = [
        f"Generated by `make bench-faults` (`python -m cinegen.sim.fault_table`): forces "
        f"enabled, {COMMAND_N:g} N up commanded (+ gravity compensation; the last rows "
        f"{NEAR_LIMIT_N:g} N, near the limit), hand circling "
        f"r = 20 mm at 1 turn/s; each fault injected after {SETTLE_S:g} s and watched for "
        f"{OBSERVE_S:g} s; ground truth sampled every 1 ms of virtual time. Limits: force "
        f"{f_lim:g} N (+10 % = {f_lim * FORCE_MARGIN:g} N), current {i_arm:g} A arms / "
        f"{i_joy:g} A joystick (current_peak).",
        "",
        "| fault | parameters | command (N) | detected after (ms) | firmware's faults | worst true force (N) | "
        "worst true current arms / joystick (A) | limits held |",
        "|---|---|---:|---:|---|---:|---:|---|",
    ]
    for r in rows:
        p = ", ".join(f"{k}={v}" for k, v in r.params.items()) or "-"
        det = f"{r.detected_ms:.0f}" if r.detected_ms is not None else "not detected"
        held = (r.force_n <= f_lim * FORCE_MARGIN and r.arm_current_a <= i_arm and
                r.joy_current_a <= i_joy)
        out.append(f"| `{r.fault}`: {r.what} | {p} | {r.command_n:g} | {det} | {', '.join(r.faults) or '-'} | "
                   f"{r.force_n:.2f} | {r.arm_current_a:.2f} / {r.joy_current_a:.2f} | "
                   f"{'yes' if held else '**no**'} |")
    return "\n".join(out)


def all_rows() -> list[Row]:
    return ([run_one(n, p, w) for n, p, w in SCENARIOS] +
            [run_one(n, p, w, NEAR_LIMIT_N) for n, p, w in NEAR_LIMIT])


def write(doc: Path, text: str) -> bool:
    return write_block(doc, BEGIN, END, f"\n{text}\n", "bench-faults")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cinegen.sim.fault_table", description=__doc__.split("\n")[0])
    ap.add_argument("--doc", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "firmware.md")
    ap.add_argument("--print", action="store_true", help="print the table, do not write the doc")
    args = ap.parse_args(argv)
    rows = all_rows()
    text = table(rows)
    if args.print:
        print(text)
    else:
        write(args.doc, text)
        print(f"fault table: {len(rows)} rows written to {args.doc.name}")
    failed = [line.split("|")[1].strip() for line in text.splitlines() if "**no**" in line]
    if failed:  # a benchmark reports; the table and this line say what is not met
        print(f"fault table: limits not held under {len(failed)} fault(s): {'; '.join(failed)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
