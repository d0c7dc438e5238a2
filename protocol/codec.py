"""Message codec on top of cantools and protocol/cinegen.dbc, with node-id addressing.

The DBC holds the ids of node 1 / host channel 0. An 11-bit id is
``func << 5 | host << 4 | node`` (docs/protocol.md); ``encode`` puts the node id (and
host channel) in, ``decode`` takes them out and looks the message up by function code.

Physical values are rounded to raw half away from zero, like C's ``round()`` used by the
generated C codec (``--use-round``), so C and Python produce the same bytes; cantools'
own scaling uses Python's round-half-to-even, which differs on exact ties.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cantools

from cinegen.errors import CinegenError
from cinegen.protocol import database

FUNC_SHIFT = 5
HOST_BIT = 4
NODE_MASK = 0x0F
ID_MAX = 0x7FF
NODE_BROADCAST = 0
#: Key required by host_mode_cmd (enter_bootloader, reset) and host_boot_cmd (enter, boot, confirm).
CONFIRM_KEY = 0x5AFE


class CodecError(CinegenError):
    """A message could not be encoded or decoded; `kind` names the reason for programs
    (unknown_id, bad_length, out_of_range, unknown_message, unknown_signal,
    missing_signal, bad_value)."""

    def __init__(self, message: str, kind: str = "bad_value") -> None:
        super().__init__(message)
        self.kind = kind


class EncodeError(CodecError):
    """Unknown message name, missing/unknown signal, or a value out of its DBC range."""


class DecodeError(CodecError):
    """Unknown id, wrong payload length, or a decoded value out of its DBC range."""


@dataclass(frozen=True)
class Message:
    """A decoded frame: message name, addressing, physical signal values (SI units)."""

    name: str
    node_id: int
    signals: dict[str, Any]
    host: int = 0
    frame_id: int = field(default=0, compare=False)


def make_id(func: int, node_id: int = 1, host: int = 0) -> int:
    """The 11-bit id of function code `func` for device `node_id` on host channel `host`."""
    if not 0 <= func <= 0x3F:
        raise EncodeError(f"function code {func} outside 0..63", "out_of_range")
    if not 0 <= node_id <= NODE_MASK:
        raise EncodeError(f"node id {node_id} outside 0..15", "out_of_range")
    if host not in (0, 1):
        raise EncodeError(f"host channel {host} is not 0 or 1", "out_of_range")
    return (func << FUNC_SHIFT) | (host << HOST_BIT) | node_id


def split_id(frame_id: int) -> tuple[int, int, int]:
    """(function code, host channel, node id) of an 11-bit id."""
    return (frame_id >> FUNC_SHIFT) & 0x3F, (frame_id >> HOST_BIT) & 1, frame_id & NODE_MASK


def message_spec(name: str) -> cantools.database.can.Message:
    """The cantools Message of `name`; EncodeError naming the known ones if unknown."""
    try:
        return database().get_message_by_name(name)
    except KeyError:
        names = ", ".join(sorted(m.name for m in database().messages))
        raise EncodeError(f"unknown message {name!r}; known: {names}", "unknown_message") from None


def spec_by_func(func: int) -> cantools.database.can.Message | None:
    """The message with function code `func`, None if there is none."""
    return _by_func().get(func)


def frame_id(name: str, node_id: int = 1, host: int = 0) -> int:
    """The id `name` has for device `node_id` on host channel `host`."""
    return make_id(message_spec(name).frame_id >> FUNC_SHIFT, node_id, host)


def choices(name: str, signal: str) -> dict[int, str]:
    """Value table (VAL_) of a signal, e.g. choices("dev_heartbeat", "state")."""
    sig = message_spec(name).get_signal_by_name(signal)
    return {int(k): str(v) for k, v in (sig.choices or {}).items()}


def fault_bits() -> dict[str, int]:
    """Fault name -> bit mask in active_faults / latched_faults (FaultIndex of the DBC)."""
    table = choices("dev_fault_report", "first_fault")
    return {n: 1 << i for i, n in table.items() if n != "none"}


def fault_names(mask: int) -> list[str]:
    """Names of the fault bits set in `mask`, lowest bit first."""
    return [n for n, bit in sorted(fault_bits().items(), key=lambda kv: kv[1]) if mask & bit]


def round_half_away(x: float) -> int:
    """C99 round(): nearest integer, ties away from zero (exact, no x + 0.5 error)."""
    if x < 0:
        return -round_half_away(-x)
    floor = math.floor(x)
    return int(floor) + (1 if x - floor >= 0.5 else 0)


def _to_raw(spec, sig, value) -> int | float:
    if isinstance(value, str):
        number = (sig.choices and {str(v): int(k) for k, v in sig.choices.items()}.get(value))
        if number is None:
            known = ", ".join(str(v) for v in (sig.choices or {}).values()) or "none"
            raise EncodeError(f"{spec.name}.{sig.name}: unknown value {value!r} (choices: {known})",
                              "out_of_range")
        return number
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise EncodeError(f"{spec.name}.{sig.name}: value {value!r} is not a number")
    if sig.is_float:
        return float(value)  # IEEE single; the firmware range-checks parameter values
    if not math.isfinite(value):
        raise EncodeError(f"{spec.name}.{sig.name}: value {value} is not finite", "out_of_range")
    lo, hi = sig.minimum, sig.maximum
    tol = abs(sig.scale) * 1e-6
    if (lo is not None and value < lo - tol) or (hi is not None and value > hi + tol):
        raise EncodeError(f"{spec.name}.{sig.name} = {value} {sig.unit or ''} outside "
                          f"[{lo}, {hi}]".replace("  ", " "), "out_of_range")
    if isinstance(value, int) and sig.scale == 1 and sig.offset == 0:
        return value
    return round_half_away((value - sig.offset) / sig.scale)


def encode(name: str, signals: dict[str, Any], node_id: int = 1, host: int = 0) -> tuple[int, bytes]:
    """Encode message `name` with physical `signals` for device `node_id`.

    Returns (11-bit frame id, payload bytes). Choice names ("forces_enabled") are accepted
    for signals with a value table. Raises EncodeError for an unknown name, a missing or
    unknown signal, or a value outside the DBC range.
    """
    spec = message_spec(name)
    fid = make_id(spec.frame_id >> FUNC_SHIFT, node_id, host)
    if not isinstance(signals, dict):
        raise EncodeError(f"{name}: signals must be a dict, got {type(signals).__name__}")
    raw = {}
    for key, value in signals.items():
        try:
            sig = spec.get_signal_by_name(key)
        except KeyError:
            known = ", ".join(s.name for s in spec.signals)
            raise EncodeError(f"{name}: unknown signal {key!r}; signals: {known}",
                              "unknown_signal") from None
        raw[key] = _to_raw(spec, sig, value)
    try:
        data = spec.encode(raw, scaling=False, strict=True)
    except (cantools.database.EncodeError, KeyError, ValueError, OverflowError) as exc:
        needed = ", ".join(s.name for s in spec.signals)
        text = str(exc)
        kind = ("unknown_signal" if "not required" in text else
                "missing_signal" if "required" in text else "out_of_range")
        raise EncodeError(f"{name}: cannot encode {signals!r}: {exc} (signals: {needed})",
                          kind) from None
    return fid, bytes(data)


def decode(frame_id: int, data: bytes) -> Message:
    """Decode one frame. Raises DecodeError for an unknown id, a payload that is shorter
    or longer than the DBC length, or a value outside the DBC range / value table."""
    data = bytes(data)
    if not isinstance(frame_id, int) or not 0 <= frame_id <= ID_MAX:
        raise DecodeError(f"frame id {frame_id!r} is not an 11-bit id", "unknown_id")
    func, host, node = split_id(frame_id)
    spec = spec_by_func(func)
    if spec is None:
        raise DecodeError(f"unknown frame id 0x{frame_id:03X} (function code {func})", "unknown_id")
    if len(data) != spec.length:
        kind = "short" if len(data) < spec.length else "long"
        raise DecodeError(f"{spec.name} (id 0x{frame_id:03X}): payload too {kind}, "
                          f"{len(data)} bytes instead of {spec.length}", "bad_length")
    try:
        values = spec.decode(data, decode_choices=False, scaling=True)
    except (cantools.database.DecodeError, ValueError) as exc:
        raise DecodeError(f"{spec.name} (id 0x{frame_id:03X}): {exc}", "out_of_range") from None
    for name, lo, hi in _bounds(spec):
        value = values.get(name)
        if value is not None and not lo <= value <= hi:  # absent: other mux selector
            sig = spec.get_signal_by_name(name)
            raise DecodeError(f"{spec.name}.{name} = {value} outside [{sig.minimum}, {sig.maximum}] "
                              f"(id 0x{frame_id:03X}, data {data.hex()})", "out_of_range")
    return Message(spec.name, node, dict(values), host, frame_id)


_BOUNDS: dict[str, list[tuple[str, float, float]]] = {}


def _bounds(spec) -> list[tuple[str, float, float]]:
    """(signal, lowest, highest accepted physical value) with the float-noise tolerance."""
    bounds = _BOUNDS.get(spec.name)
    if bounds is None:
        bounds = []
        for sig in spec.signals:
            if sig.minimum is None or sig.maximum is None:
                continue
            tol = abs(sig.scale) * 1e-6
            bounds.append((sig.name, sig.minimum - tol, sig.maximum + tol))
        _BOUNDS[spec.name] = bounds
    return bounds


def _by_func() -> dict[int, Any]:
    db = database()
    table = getattr(db, "_cinegen_by_func", None)
    if table is None:
        table = {m.frame_id >> FUNC_SHIFT: m for m in db.messages}
        db._cinegen_by_func = table
    return table


# --- fast path for fixed-layout messages -------------------------------------------------
# The 1 kHz wrench command costs ~50 us in cantools' generic encode (signal lookup, per
# frame validation, bit packing). A message whose signals are byte-aligned little-endian
# integers of 8/16/32 bits tiling the payload packs with one `struct` call; its layout
# is derived once from the DBC (still the single source of truth), the values get the
# same range check and half-away rounding as `encode`, so the bytes are the same.

_STRUCT_CODES = {(8, False): "B", (8, True): "b", (16, False): "H", (16, True): "h",
                 (32, False): "I", (32, True): "i"}


class FixedLayout:
    """`pack(values)` for one message, values in `signal_names` order (physical units)."""

    def __init__(self, spec) -> None:
        import struct

        self.name = spec.name
        self._spec = spec
        self.func = spec.frame_id >> FUNC_SHIFT
        sigs = sorted(spec.signals, key=lambda s: s.start)
        pos, fmt = 0, "<"
        for sig in sigs:
            code = _STRUCT_CODES.get((sig.length, bool(sig.is_signed)))
            if (code is None or sig.byte_order != "little_endian" or sig.is_float or sig.start != pos
                    or sig.is_multiplexer or sig.multiplexer_ids or sig.choices):
                raise ValueError(f"{spec.name}.{sig.name}: not a fixed byte-aligned integer layout")
            fmt += code
            pos += sig.length
        if pos != 8 * spec.length:
            raise ValueError(f"{spec.name}: signals cover {pos} of {8 * spec.length} bits")
        self.signal_names = tuple(s.name for s in sigs)
        self._struct = struct.Struct(fmt)
        self._error = struct.error
        self._sigs = []
        for s in sigs:
            tol = abs(s.scale) * 1e-6
            lo = -math.inf if s.minimum is None else s.minimum - tol
            hi = math.inf if s.maximum is None else s.maximum + tol
            self._sigs.append((s, float(s.offset), float(s.scale), lo, hi, s.scale == 1 and s.offset == 0))

    def frame_id(self, node_id: int = 1, host: int = 0) -> int:
        return make_id(self.func, node_id, host)

    def pack(self, values) -> bytes:
        """Payload bytes, identical to `encode(name, dict(zip(signal_names, values)))`;
        EncodeError for a missing, non-numeric or out-of-range value."""
        if len(values) != len(self._sigs):
            raise EncodeError(f"{self.name}: {len(values)} values for the signals {list(self.signal_names)}",
                              "missing_signal")
        raw = []
        for v, (sig, off, scale, lo, hi, plain) in zip(values, self._sigs):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                _to_raw(self._spec, sig, v)  # encode()'s own error (a string is a choice name)
                raise EncodeError(f"{self.name}.{sig.name}: value {v!r} is not a number")
            if not lo <= v <= hi:  # nan and inf fail here too
                _to_raw(self._spec, sig, v)  # raises encode()'s own error for this value
                raise EncodeError(f"{self.name}.{sig.name}: value {v} outside [{sig.minimum}, {sig.maximum}]", "out_of_range")
            raw.append(v if plain and isinstance(v, int) else round_half_away((v - off) / scale))
        try:
            return self._struct.pack(*raw)
        except self._error as exc:
            raise EncodeError(f"{self.name}: cannot encode {list(values)!r}: {exc}", "out_of_range") from None


_LAYOUTS: dict[str, FixedLayout] = {}


def fixed_layout(name: str) -> FixedLayout:
    """The struct fast path of message `name` (ValueError if its layout is not fixed)."""
    layout = _LAYOUTS.get(name)
    if layout is None:
        layout = _LAYOUTS[name] = FixedLayout(message_spec(name))
    return layout
