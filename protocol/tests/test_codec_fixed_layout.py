"""codec.fixed_layout: the struct fast path packs exactly the bytes of the generic
cantools-based codec.encode, and refuses what encode refuses."""

import math

import pytest
from hypothesis import given, settings, strategies as st

from cinegen.protocol import codec, database

WRENCH = codec.fixed_layout("host_wrench_fd")


def _edge_values(sig):
    tol = abs(sig.scale) * 1e-6
    lo, hi = sig.minimum, sig.maximum
    ties = [lo + (k + 0.5) * sig.scale for k in range(3)] + [hi - (k + 0.5) * sig.scale for k in range(3)]
    return [lo, hi, lo - tol, hi + tol, 0.0, -0.0, sig.scale / 2, -sig.scale / 2, *ties]


def _signal_values(sig):
    if sig.scale == 1 and sig.offset == 0:
        return st.integers(int(sig.minimum), int(sig.maximum))
    return st.one_of(st.floats(sig.minimum, sig.maximum), st.sampled_from(_edge_values(sig)))


SPECS = {s.name: s for s in codec.message_spec("host_wrench_fd").signals}


@settings(max_examples=400, deadline=None)
@given(st.tuples(*[_signal_values(SPECS[n]) for n in WRENCH.signal_names]))
def test_wrench_fast_path_packs_the_same_bytes_as_the_cantools_encoder(values):
    _, expected = codec.encode("host_wrench_fd", dict(zip(WRENCH.signal_names, values)))
    assert WRENCH.pack(values) == expected
    # and the cantools decoder reads the values back within half a step
    back = codec.database().get_message_by_name("host_wrench_fd").decode(WRENCH.pack(values))
    for name, v in zip(WRENCH.signal_names, values):
        assert back[name] == pytest.approx(v, abs=SPECS[name].scale * 0.5 + 1e-12)


def test_wrench_fast_path_frame_id_is_the_encoders_for_every_node():
    for node in range(16):
        assert WRENCH.frame_id(node) == codec.encode("host_wrench_fd", dict.fromkeys(WRENCH.signal_names, 0), node_id=node)[0]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 40.0, -32.8, True, "1", None])
def test_wrench_fast_path_refuses_what_encode_refuses(bad):
    values = [0.0] * 6 + [1, 2]
    values[0] = bad
    with pytest.raises(codec.EncodeError) as generic:
        codec.encode("host_wrench_fd", dict(zip(WRENCH.signal_names, values)))
    with pytest.raises(codec.EncodeError) as fast:
        WRENCH.pack(values)
    assert fast.value.kind == generic.value.kind


def test_fixed_layout_is_refused_for_a_message_whose_signals_do_not_tile_the_payload():
    refused = []
    for msg in database().messages:
        try:
            codec.fixed_layout(msg.name)
        except ValueError:
            refused.append(msg.name)
    # the DBC has float, multiplexed and bit-packed messages: those take the generic path
    assert refused and "host_wrench_fd" not in refused
