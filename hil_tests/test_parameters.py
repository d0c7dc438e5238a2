"""Parameters persist across a reset and a power cycle; a refused write changes nothing."""

import pytest

from cinegen.device import DeviceError
from conftest import device_wait, wait_for

requires = pytest.mark.requires

JOY_DEADBAND = 501  # f32, rad (firmware/core/cg_params.csv)


def _rebooted(device, uptime_before):
    return wait_for(lambda: device.state.device_time < uptime_before and device.state.state in ("idle", "ready"), 3.0)


def test_a_persisted_parameter_survives_a_reset(device):
    old = device.read_param(JOY_DEADBAND)
    new = round(old + 0.0123, 4)
    device.write_param(JOY_DEADBAND, new)
    device.persist_params()
    t = device.state.device_time
    device.set_mode("reset")
    assert _rebooted(device, t)
    assert device.read_param(JOY_DEADBAND) == pytest.approx(new, abs=1e-6)


def test_a_written_but_unpersisted_parameter_is_gone_after_a_reset(device):
    old = device.read_param(JOY_DEADBAND)
    device.write_param(JOY_DEADBAND, old + 0.05)
    t = device.state.device_time
    device.set_mode("reset")
    assert _rebooted(device, t)
    assert device.read_param(JOY_DEADBAND) == pytest.approx(old, abs=1e-6)


def test_an_out_of_range_write_is_refused_and_changes_nothing(device):
    old = device.read_param(JOY_DEADBAND)
    with pytest.raises(DeviceError, match="out_of_range"):
        device.write_param(JOY_DEADBAND, 1e6)
    assert device.read_param(JOY_DEADBAND) == pytest.approx(old, abs=1e-6)


@requires("power")
def test_a_persisted_parameter_survives_a_power_cycle(target, device):
    """Simulator: its supply through the truth channel (the device seen 'off', then
    booted). QEMU: QEMU killed and restarted on its flash file, the client reconnecting."""
    new = 0.0321
    device.write_param(JOY_DEADBAND, new)
    device.persist_params()
    device_wait(device, 0.3)  # so that a booted device's clock is surely behind this one
    t = device.state.device_time
    target.power_cycle()
    assert wait_for(lambda: device.connected and device.state.device_time < t
                    and device.state.state in ("idle", "ready"), 15.0), "the device did not boot again"
    assert device.read_param(JOY_DEADBAND) == pytest.approx(new, abs=1e-6)
