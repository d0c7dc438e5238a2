"""The soak's own code (sim/soak.py, `make soak`) kept alive in CI: a short soak on
`cinegen sim` (the reference client holding 1 N through the bad-frame proxy, a second
client reading and leaving, one that never reads, refused ones) whose counters must add
up exactly, with no heartbeat timeout."""

from __future__ import annotations

import random

import pytest

from cinegen.protocol import framing
from cinegen.sim import soak


def test_every_injected_kind_is_dropped_by_the_project_deframer_and_valid_frames_pass():
    """Independent truth for the proxy's bad frames: the project's own deframer."""
    rng = random.Random(1)
    good = soak.frame(161, bytes(range(1, 25)))
    raw = soak.cobs_decode(good[:-1])
    assert soak.valid_raw(good[:-1]) == raw
    for kind in soak.KINDS:
        for _ in range(200):
            bad = soak.bad_frame(kind, raw, rng)
            assert bad.endswith(b"\x00") and b"\x00" not in bad[:-1]
            got = framing.StreamDecoder().feed(bad)
            if kind == "unknown_id":  # well-formed: the device's dispatcher drops it
                assert [f[0] for f in got] == [soak.UNKNOWN_ID]
            else:
                assert got == [], kind


@pytest.mark.slow
def test_a_short_soak_on_the_simulator_adds_up_exactly(cosim):
    r = soak.soak_sim(20)
    d, w, inj = r["device"], r["wire"], r["injected"]
    assert r["client_exit"] == 0, r["client_out"]
    assert all(inj[k] > 0 for k in soak.KINDS), inj
    # the device's counters read over the wire, kind by kind ...
    assert w["serial_rx_frames"] == r["sent_valid"] + inj["unknown_id"]
    assert w["serial_rx_dropped"] == sum(inj.values()) - inj["unknown_id"]
    assert w["rx_bad"] == inj["unknown_id"] and w["serial_tx_dropped"] == 0
    assert w["tick_count"] >= r["state_ticks"]  # the client saw states on part of the run
    # ... and the simulator's ground truth, a second account
    assert d["rx_frames"] == r["sent_valid"] + inj["unknown_id"]
    assert d["rx_dropped"] == sum(inj.values())
    assert not d["heartbeat_timeout"]
    assert r["states"] == r["state_ticks"] and r["state_gaps"] == 0   # the client: no state lost
    assert r["visitor_reads"] >= 1 and r["reader_states"] > 0 and r["reader_gaps"] == 0
    assert r["visitor_attempts"] >= 2
    assert d["refused"] == r["visitor_refused_seen"] == r["visitor_attempts"]
    assert r["stalls_stuck"] == 0 and d["dropped_full_host"] == 0 and d["tx_dropped"] == 0
    assert soak.problems(r) == []
