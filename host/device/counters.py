"""The device's read-only counters (firmware/core/cg_counters.csv): frames each link
delivered and dropped, frames refused, ticks, faults. Read over the protocol like a
parameter (`host_param_req` read at the counter's id; the answer is a u32), so a host
sees a lossy link or a refused command on any device, real or simulated.

    from cinegen.device.counters import COUNTERS, read_counters
    read_counters(dev)                       # {"tick_count": 51234, "serial_rx_frames": ...}
    read_counters(dev, ["rx_bad"])           # only those
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from cinegen.device.params import PARAMS_JSON, ParamError


@dataclass(frozen=True)
class Counter:
    id: int
    name: str
    description: str


COUNTERS: tuple[Counter, ...] = tuple(
    Counter(c["id"], c["name"], c["description"]) for c in json.loads(PARAMS_JSON.read_text())["counters"])
_BY_NAME = {c.name: c for c in COUNTERS}


def select(names: list[str] | None) -> list[Counter]:
    """Counters by name (all of them for None); an unknown name is a ParamError naming them."""
    if not names:
        return list(COUNTERS)
    unknown = [n for n in names if n not in _BY_NAME]
    if unknown:
        raise ParamError(f"no counter {unknown[0]!r}; counters: {', '.join(_BY_NAME)}")
    return [_BY_NAME[n] for n in names]


def read_counters(dev, names: list[str] | None = None, tries: int = 3) -> dict[str, int]:
    """{name: value} in table order; a request or answer lost on a busy link is asked again."""
    from cinegen.device import DeviceError  # noqa: PLC0415

    out = {}
    for c in select(names):
        for k in range(tries):
            try:
                out[c.name] = int(dev.read_param(c.id, "u32"))
                break
            except DeviceError as exc:
                if "no answer" not in str(exc) or k == tries - 1:
                    raise
    return out
