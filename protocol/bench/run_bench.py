"""`make bench-protocol`: C timings and instruction counts (callgrind), Python codec and
framing timings, each against a baseline measured in the same run; writes the table
into docs/protocol.md between the bench markers.

    python -m cinegen.protocol.bench.run_bench BENCH_BINARY
"""

from __future__ import annotations

import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import timeit
from pathlib import Path

from cinegen.docblock import write_block
from cinegen.protocol import codec, database, framing

DOC = Path(__file__).resolve().parents[2] / "docs" / "protocol.md"
COUNT = 1000  # BENCH_COUNT of bench_protocol.c


def c_times(binary: str) -> str:
    return subprocess.run([binary, "time"], capture_output=True, text=True, check=True).stdout.strip()


def c_instructions(binary: str) -> str:
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        return "(valgrind not installed: no instruction counts)"
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", binary, "count"],
                       capture_output=True, check=True)
        ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", str(out)],
                             capture_output=True, text=True, check=True).stdout
    rows = ["| operation (x86-64, callgrind, inclusive) | instructions/call |", "|---|---:|"]
    for line in ann.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\(.*?\)\s+\S*:(op_\w+)", line) or re.match(r"\s*([\d,]+)\s+\S*:(op_\w+)", line)
        if m:
            rows.append(f"| {m.group(2)} | {int(m.group(1).replace(',', '')) / COUNT:.0f} |")
    return "\n".join(rows)


def _median_us(stmt, number=2000, repeat=15):
    runs = timeit.repeat(stmt, number=number, repeat=repeat)
    per = sorted(r / number * 1e6 for r in runs)
    return statistics.median(per), per[int(0.99 * (len(per) - 1))]


def _crccheck(data: bytes) -> int:
    from crccheck.crc import Crc16CcittFalse  # noqa: PLC0415

    return Crc16CcittFalse.calc(data[:51])


def python_times() -> str:
    vec = {s.name: 0.0 for s in codec.message_spec("dev_state_fd").signals}
    fid, data = codec.encode("dev_state_fd", vec)
    spec = database().get_message_by_name("dev_state_fd")
    wire = framing.encode_frame(fid, data) * 10
    rows = [("baseline: cantools Message.decode (no checks)", lambda: spec.decode(data)),
            ("codec.decode dev_state_fd (length, mux, range checks)", lambda: codec.decode(fid, data)),
            ("baseline: cantools Message.encode (strict)", lambda: spec.encode(spec.decode(data, decode_choices=False))),
            ("codec.encode dev_state_fd (C-identical rounding)", lambda: codec.encode("dev_state_fd", vec)),
            ("baseline: crccheck CRC-16/CCITT-FALSE of 51 bytes", lambda: _crccheck(data)),
            ("framing.encode_frame 48 bytes (COBS + binascii CRC)", lambda: framing.encode_frame(fid, data)),
            ("StreamDecoder.feed, 10 frames of 48 bytes", lambda: framing.StreamDecoder().feed(wire))]
    out = ["| operation (Python) | median µs/call | p99 µs/call | x baseline |", "|---|---:|---:|---:|"]
    base = None
    for name, fn in rows:
        med, p99 = _median_us(fn)
        if name.startswith("baseline"):
            base = med
        out.append(f"| {name} | {med:.1f} | {p99:.1f} | {med / base:.2f} |")
    return "\n".join(out)


def main(argv: list[str]) -> int:
    binary = argv[0]
    table = "\n\n".join([
        f"Measured on {platform.machine()} / Python {platform.python_version()} "
        f"(shared 2-core machine; medians over batches, p99 of the batch means).",
        c_times(binary), c_instructions(binary), python_times()])
    print(table)
    write_block(DOC, "<!-- BEGIN BENCH -->", "<!-- END BENCH -->", f"\n{table}\n", "bench-protocol")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
