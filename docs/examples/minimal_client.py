#!/usr/bin/env python3
"""Reference client of the CINEGEN device protocol, written from docs/protocol.md and the
DBC only: pyserial for the link, cantools for the payloads, its own COBS + CRC framing.
Connects, brings the device up (docs/protocol.md, "Bring-up"), holds a 1 N upward force for
a second (--hold S: S seconds), releases it. Exit 0 when all worked, 1 when anything did not
(a device that leaves forces_enabled during the hold: at once, with its state).

    python minimal_client.py socket://127.0.0.1:PORT [--dbc protocol/cinegen.dbc] [--hold S]"""
import argparse
import pathlib
import sys
import time

import cantools
import serial

IDLE, CALIBRATING, READY, FORCES = 1, 2, 3, 4   # DeviceState values
WRENCH_PERIOD = 0.010  # s of device time between wrench commands (docs/protocol.md, bring-up 4)


def crc16(data):  # CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def cobs_encode(raw):
    out = bytearray()
    for block in raw.split(b"\x00"):
        out += bytes([len(block) + 1]) + block  # our packets are < 254 bytes
    return bytes(out)


def cobs_decode(enc):
    out, i = bytearray(), 0
    while i < len(enc):
        code = enc[i]
        if code == 0 or i + code > len(enc) + (code == 1):
            raise ValueError("bad COBS")
        out += enc[i + 1:i + code]
        i += code
        if i < len(enc) and code < 0xFF:
            out.append(0)
    return bytes(out)


class Device:
    def __init__(self, url, dbc):
        self.port = serial.serial_for_url(url, baudrate=2_000_000, timeout=0)
        self.db = cantools.database.load_file(dbc)
        self.protocol = int(self.db.dbc.attributes["CgProtocolVersion"].value)
        self.rx, self.state, self.version = b"", None, None  # state: the last dev_state_fd, decoded
        self.next_hb, self.sent = 0.0, None  # sent: (force, device-time slot) of the last wrench

    def send(self, name, signals):
        msg = self.db.get_message_by_name(name)
        payload = msg.encode(signals)
        raw = bytes([msg.frame_id & 0xFF, msg.frame_id >> 8, len(payload)]) + payload
        raw += crc16(raw).to_bytes(2, "big")
        self.port.write(cobs_encode(raw) + b"\x00")

    def poll(self):
        """Heartbeat when due (10 Hz), then read and decode what arrived."""
        now = time.monotonic()
        if now >= self.next_hb:
            self.send("host_heartbeat", {"protocol_version": self.protocol, "host_state": 1, "uptime": 0})
            self.next_hb = now + 0.1
        *packets, self.rx = (self.rx + self.port.read(65536)).split(b"\x00")
        for packet in packets:
            try:
                raw = cobs_decode(packet)
            except ValueError:
                continue
            if len(raw) < 5 or crc16(raw) != 0 or raw[2] != len(raw) - 5:
                continue
            fid = raw[0] | (raw[1] & 0x07) << 8
            try:
                msg = self.db.get_message_by_frame_id(fid)
            except KeyError:
                continue  # another node / host channel
            sig = msg.decode(raw[3:-2], decode_choices=False)
            if msg.name == "dev_state_fd":
                self.state = sig
            elif msg.name == "dev_heartbeat":
                self.version = sig["protocol_version"]

    def run(self, seconds, force_z=None, holding=False):
        """Poll for `seconds`; with force_z, send host_wrench_fd once a WRENCH_PERIOD of device time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.poll()
            if holding and self.state["state"] != FORCES:  # a fault turned the forces off: say so
                sys.exit(f"minimal_client: the device left forces_enabled while holding: {self.state}")
            slot = self.state and (force_z, self.state["timestamp"] // WRENCH_PERIOD)  # a new force at once
            if force_z is not None and slot and slot != self.sent:
                self.sent = slot
                self.send("host_wrench_fd", dict(force_x=0, force_y=0, force_z=force_z, torque_x=0,
                                                 torque_y=0, torque_z=0, seq=0, echo_seq=0))
            time.sleep(0.001)

    def wait_state(self, states, timeout, force_z=None):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.run(0.01, force_z)  # (and the 10 Hz dev_heartbeat seen: it names the protocol)
            if self.state is not None and self.state["state"] in states and self.version is not None:
                return
        sys.exit(f"minimal_client: device state {self.state and self.state['state']}, wanted {states} in {timeout} s")


def main():
    here = pathlib.Path(__file__).resolve().parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("url")
    ap.add_argument("--dbc", default=str(here.parents[1] / "protocol" / "cinegen.dbc"))
    ap.add_argument("--hold", type=float, default=1.0, help="seconds to hold 1 N (default 1)")
    args = ap.parse_args()
    dev = Device(args.url, args.dbc)
    dev.wait_state({IDLE, READY, FORCES}, 2.0)       # 1-2: link active, state stream seen
    if dev.version != dev.protocol:
        sys.exit(f"minimal_client: device speaks protocol {dev.version}, the DBC {dev.protocol}")
    if dev.state["state"] == IDLE:                   # 3: home the encoders
        dev.send("host_mode_cmd", {"mode": 2, "confirm_key": 0})
        dev.wait_state({READY}, 5.0)
    for _ in range(100):                             # 4-5: host alive, then enable
        dev.run(0.05, force_z=0.0)
        dev.send("host_mode_cmd", {"mode": 1, "confirm_key": 0})
        dev.run(0.02, force_z=0.0)
        if dev.state["state"] == FORCES:
            break
    dev.wait_state({FORCES}, 0.1, force_z=0.0)
    dev.run(args.hold, force_z=1.0, holding=True)    # 6: hold 1 N up (a second by default)
    applied = dev.state["applied_force_z"]           # includes gravity compensation
    dev.run(0.05, force_z=0.0)                       # 7: release, again until it takes
    for _ in range(50):                              # (a command is lost like any frame)
        dev.send("host_mode_cmd", {"mode": 0, "confirm_key": 0})
        dev.run(0.1, force_z=0.0)                    # zero force until it has taken
        if dev.state["state"] == READY:
            break
    dev.wait_state({READY}, 0.1)
    print(f"minimal_client: held 1 N for {args.hold:g} s (applied_force_z {applied:.3f} N incl. gravity "
          f"compensation), released, state ready")
    dev.port.close()


if __name__ == "__main__":
    main()
