"""`make bench-serial-load`: the serial rows of the bus-load table of docs/protocol.md,
measured from the byte stream the firmware sends (not computed from the DBC).

The simulated device with its classic CAN transport active (one classic frame, as the
start-up calibration of `cinegen sim` sends) and a host on the serial link sending its
heartbeat (10 Hz) and `host_wrench_fd` (1 kHz); every byte both ways over one second of
virtual time is counted and split per message by deframing it. The stream is the
firmware's own and the sim's clock is virtual, so the counts are the same on any machine.

    python -m cinegen.sim.serial_load [--doc docs/protocol.md] [--print]
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from cinegen.docblock import write_block

BEGIN, END = "<!-- BEGIN GENERATED: serial-load -->", "<!-- END GENERATED: serial-load -->"
WARMUP_S, WINDOW_S = 0.2, 1.0


@dataclass
class Measured:
    seconds: float
    baud: int
    dev_bytes: int = 0          # bytes on the wire device -> host in the window
    host_bytes: int = 0         # host -> device
    frames: Counter = field(default_factory=Counter)      # (direction, name) -> frames
    frame_bytes: Counter = field(default_factory=Counter)  # (direction, name) -> wire bytes


def measure(seconds: float = WINDOW_S) -> Measured:
    from cinegen.protocol import PROTOCOL_VERSION, codec, framing
    from cinegen.protocol.busload import SERIAL_BAUD
    from cinegen.sim.device import SimDevice

    dev = SimDevice(seed=1)
    try:
        sub = dev.subscribe("serial")
        # classic CAN active, as after `cinegen sim`'s own calibration frames
        dev.can_send(*codec.encode("host_heartbeat", {"protocol_version": PROTOCOL_VERSION,
                                                      "host_state": "tool", "uptime": 0.0}, host=1))
        m = Measured(seconds, SERIAL_BAUD)
        deframer = framing.StreamDecoder()
        seq = 0
        steps_warm, steps = int(round(WARMUP_S / 1e-3)), int(round(seconds / 1e-3))
        for k in range(steps_warm + steps):
            counting = k >= steps_warm
            out = []
            if k % 100 == 0:
                out.append(codec.encode("host_heartbeat", {"protocol_version": PROTOCOL_VERSION,
                                                           "host_state": "streaming",
                                                           "uptime": round(k * 1e-3, 3)}))
            seq = (seq + 1) & 0xFFFF
            out.append(codec.encode("host_wrench_fd", {
                "force_x": 0.0, "force_y": 0.0, "force_z": 0.0, "torque_x": 0.0, "torque_y": 0.0,
                "torque_z": 0.0, "seq": seq, "echo_seq": 0}))
            for fid, data in out:
                wire = framing.encode_frame(fid, data)
                dev.serial_write(wire)
                if counting:
                    name = codec.decode(fid, data).name
                    m.host_bytes += len(wire)
                    m.frames[("host", name)] += 1
                    m.frame_bytes[("host", name)] += len(wire)
            dev.advance(1e-3)
            while sub.items:
                chunk, _t = sub.items.popleft()
                frames = deframer.feed(chunk)
                if not counting:
                    continue
                m.dev_bytes += len(chunk)
                for fid, data in frames:
                    name = codec.decode(fid, data).name
                    m.frames[("dev", name)] += 1
                    m.frame_bytes[("dev", name)] += len(framing.encode_frame(fid, data))
        return m
    finally:
        dev.close()


def markdown(m: Measured) -> str:
    bits = 10  # 8N1
    out = [f"**Serial, {m.baud // 1_000_000} Mbaud 8N1, measured** (`make bench-serial-load`: "
           f"the firmware's stream in the simulator over {m.seconds:g} s of virtual time, "
           "classic CAN active at the same time, a host sending `host_wrench_fd` at 1 kHz)", "",
           "| message | direction | frames/s | bytes/s on the wire | load |",
           "|---|---|---:|---:|---:|"]
    for (who, name), n in sorted(m.frames.items(), key=lambda kv: (kv[0][0] != "dev", kv[0][1])):
        b = m.frame_bytes[(who, name)] / m.seconds
        arrow = "device to host" if who == "dev" else "host to device"
        out.append(f"| {name} | {arrow} | {n / m.seconds:g} | {b:.0f} | "
                   f"{100 * b * bits / m.baud:.2f} % |")
    for who, total in (("device to host", m.dev_bytes), ("host to device", m.host_bytes)):
        b = total / m.seconds
        out.append(f"| **total {who}** | | | **{b:.0f}** ({b / 1000:.1f} per ms) | "
                   f"**{100 * b * bits / m.baud:.2f} %** |")
    return "\n".join(out)


def write(doc: Path, text: str) -> None:
    write_block(doc, BEGIN, END, f"\n{text}\n", "bench-serial-load")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cinegen.sim.serial_load", description=__doc__.split("\n")[0])
    ap.add_argument("--doc", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "protocol.md")
    ap.add_argument("--print", action="store_true", help="print the table, do not write the doc")
    args = ap.parse_args(argv)
    text = markdown(measure())
    if args.print:
        print(text)
    else:
        write(args.doc, text)
        print(f"serial load: measured table written to {args.doc.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
