"""Keep the generated parts of docs/protocol.md (message tables, bus load) current.

The page holds hand-written text plus blocks between ``<!-- BEGIN GENERATED: x -->`` and
``<!-- END GENERATED: x -->`` markers that this script rewrites from the DBC.

    python -m cinegen.protocol.docgen          # rewrite the blocks
    python -m cinegen.protocol.docgen --check  # exit 1 if they are stale
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cinegen.docblock import DocBlockError, splice
from cinegen.protocol import busload, database

DOC_PATH = Path(__file__).resolve().parents[1] / "docs" / "protocol.md"


def _range(sig) -> str:
    if sig.is_float:
        return "IEEE float"
    if sig.minimum is None:
        return ""
    def fmt(x):
        return str(x) if isinstance(x, int) else f"{x:.10g}"

    return f"{fmt(sig.minimum)} .. {fmt(sig.maximum)}"


def message_table() -> str:
    modes = busload.bus_modes()
    rows = ["| func | id (node 1) | message | from | bytes | period | bus | what |",
            "|---:|---|---|---|---:|---|---|---|"]
    for m in sorted(database().messages, key=lambda m: m.frame_id):
        sender = "device" if "DEVICE" in m.senders else "host"
        period = f"{m.cycle_time} ms" if m.cycle_time else "event"
        what = (m.comment or "").split(". ")[0].split(" (func")[0]
        rows.append(f"| {m.frame_id >> 5} | 0x{m.frame_id:03X} | `{m.name}` | {sender} | {m.length}"
                    f"{' (FD)' if m.is_fd else ''} | {period} | {modes[m.name]} | {what} |")
    return "\n".join(rows)


def signal_tables() -> str:
    out = []
    for m in sorted(database().messages, key=lambda m: m.frame_id):
        out.append(f"#### `{m.name}` (0x{m.frame_id:03X}, {m.length} bytes)\n")
        out.append(f"{m.comment}\n")
        out.append("| signal | bits | type | scale | unit | range | values / note |")
        out.append("|---|---|---|---:|---|---|---|")
        for s in m.signals:
            kind = "f32" if s.is_float else f"{'i' if s.is_signed else 'u'}{s.length}"
            mux = f" (when {s.multiplexer_signal} = {s.multiplexer_ids[0]})" if s.multiplexer_ids else ""
            note = ", ".join(f"{k} {v}" for k, v in s.choices.items()) if s.choices else (s.comment or "")
            out.append(f"| {s.name}{' (mux)' if s.is_multiplexer else ''}{mux} | {s.start}..{s.start + s.length - 1}"
                       f" | {kind} | {s.scale:g} | {s.unit or ''} | {_range(s)} | {note} |")
        out.append("")
    return "\n".join(out)


BLOCKS = {"messages": message_table, "signals": signal_tables, "busload": busload.markdown}


def render(text: str) -> str:
    for name, make in BLOCKS.items():
        begin, end = f"<!-- BEGIN GENERATED: {name} -->", f"<!-- END GENERATED: {name} -->"
        try:
            text = splice(text, begin, end, "\n" + make().rstrip() + "\n")
        except DocBlockError as err:
            raise SystemExit(f"docgen: {DOC_PATH}: {err}") from None
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args(argv)
    text = DOC_PATH.read_text()
    fresh = render(text)
    if args.check:
        if fresh != text:
            print("docgen: docs/protocol.md tables are stale; run `make protocol-docs`", file=sys.stderr)
            return 1
        print("docgen: docs/protocol.md is up to date")
        return 0
    DOC_PATH.write_text(fresh)
    print("docgen: docs/protocol.md updated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
