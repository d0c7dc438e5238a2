"""`cinegen device find | info | clear | counters`: where devices are, what one is, its
faults acknowledged, and what its links delivered.

    cinegen device find                       # running simulators, USB serial ports, CAN channels
    cinegen device info --device URL          # node, protocol, state, calibration, parameter table
    cinegen device clear --device URL         # clear the latched faults whose cause is gone
    cinegen device counters --device URL      # the device's own counters (frames, drops, refusals)

`info` opens the device like every tool (heartbeats; forces off and idle on exit) and
reads its identity from the application: no reset, no bootloader round trip.
"""

from __future__ import annotations

import json


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    f = sub.add_parser("find", help="list where a device may be (running cinegen sim, serial, CAN)")
    f.add_argument("--json", action="store_true", help="one JSON object per line")
    i = sub.add_parser("info", help="identity of a device (default: the first one found)")
    i.add_argument("--device", help="device URL (default: the first one `find` lists)")
    i.add_argument("--node", type=int, default=1, help="device node id (default 1)")
    i.add_argument("--json", action="store_true", help="print one JSON object")
    c = sub.add_parser("clear", help="clear the device's latched faults whose cause is gone (the operator's "
                                     "acknowledgement; forces stay off until a tool enables them)")
    c.add_argument("--device", help="device URL (default: the first one `find` lists)")
    c.add_argument("--node", type=int, default=1, help="device node id (default 1)")
    n = sub.add_parser("counters", help="the device's read-only counters since power-on: frames each link "
                                        "delivered and dropped, refused commands, ticks, faults")
    n.add_argument("names", nargs="*", metavar="NAME", help="only these counters (default: all)")
    n.add_argument("--device", help="device URL (default: the first one `find` lists)")
    n.add_argument("--node", type=int, default=1, help="device node id (default 1)")
    n.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    if args.action == "find":
        from cinegen.device.discovery import candidates

        found = candidates()
        for c in found:
            print(json.dumps(c.__dict__) if args.json else f"{c.url:45s} {c.kind:10s} {c.detail}")
        if not found and not args.json:
            print("no device found: start `cinegen sim`, plug a device in, or bring a CAN interface up")
        return 0
    from cinegen.device.identity import identify
    from cinegen.device.open import open_device

    if args.action == "clear":
        return _clear(open_device(args.device, node_id=args.node))
    if args.action == "counters":
        return _counters(args)
    dev = open_device(args.device, node_id=args.node)
    try:
        ident = identify(dev)
    finally:
        dev.close()
    if args.json:
        print(json.dumps(ident))
    else:
        for k, v in ident.items():
            print(f"{k:22s} {v}")
    return 0


def _counters(args) -> int:
    from cinegen.device.counters import COUNTERS, read_counters, select
    from cinegen.device.open import open_device

    wanted = select(args.names)  # a misspelt name: one line, before the device is opened
    dev = open_device(args.device, node_id=args.node)
    try:
        values = read_counters(dev, [c.name for c in wanted])
    finally:
        dev.close()
    if args.json:
        print(json.dumps(values))
        return 0
    meaning = {c.name: c.description for c in COUNTERS}
    for name, v in values.items():
        print(f"{name:18s} {v:>10d}  {meaning[name]}")
    return 0


def _clear(dev, report_s: float = 0.3, settle_s: float = 0.5) -> int:
    """Clear, then read the device's own fault report back: what it cleared, and what is
    still there because its cause is (latched or active: exit 1). The device reports its
    faults every 100 ms while any is set, and at once after a clear (protocol/cinegen.dbc)."""
    import time

    from cinegen.device.faults import describe
    from cinegen.device.state import fault_names

    def faults():
        return fault_names(dev.faults.latched), fault_names(dev.faults.active | dev.faults.latched)

    def report_within(seconds, done):
        t_end = time.monotonic() + seconds
        while not done(*faults()) and time.monotonic() < t_end:
            time.sleep(0.01)
        return faults()

    try:
        dev.wait_state(1.0)
        latched, present = report_within(report_s, lambda _latched, present: bool(present))
        cleared = []
        if latched:
            dev.clear_faults()
            _latched, present = report_within(settle_s, lambda now, _present: now != latched)
            cleared = [n for n in latched if n not in present]
        if cleared:
            print(f"{dev.url}: cleared {', '.join(cleared)} (device {dev.device_state}; forces stay off until "
                  "a tool enables them)")
        if present:
            print(f"{dev.url}: still there, its cause is present: {describe(present)}")
            return 1
        if not cleared:
            print(f"{dev.url}: no fault (device {dev.device_state})")
        return 0
    finally:
        dev.close()
