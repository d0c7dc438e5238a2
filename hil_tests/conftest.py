"""HIL suite: `--device URL` for a real device, `--target qemu` for the ARM image in QEMU,
the simulator (in its own process, on loopback) by default.

Cases ask for capabilities with `@requires("truth", ...)`; a target without one skips the
case and says why. Cases not about real time are marked `@virtual_clock`: on the
simulator they run it in this process on its virtual clock (targets.start_sim_virtual),
so the machine's load cannot starve the host past the firmware's heartbeat timeout;
QEMU and a real device run every case in real time. Measured figures go through the
`metric` fixture into the one-page summary (`--hil-summary`, default
hil_tests/reports/summary.md).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from targets import (TARGET_CAPABILITIES, Target, missing_reason, qemu_missing_reason, start_qemu, start_sim,
                     start_sim_virtual)

_METRICS: list[tuple[str, str, str]] = []  # (test, name, value)


def pytest_addoption(parser):
    g = parser.getgroup("cinegen hil")
    g.addoption("--device", default=None, help="URL of a real device (serial://, socket://, can:...)")
    g.addoption("--target", default=None, choices=["sim", "qemu", "device"], help="what to run against")
    g.addoption("--hil-summary", default=str(Path(__file__).parent / "reports" / "summary.md"))


def pytest_configure(config):
    config.addinivalue_line("markers", "requires(*caps): capabilities the target must have")
    config.addinivalue_line("markers", "virtual_clock: not about real time; the simulator runs it on its virtual clock")
    config.addinivalue_line("markers", "sim_plant(**params): plant parameters of the simulated device for this case "
                                       "(e.g. a light hand); other targets ignore it, so mark the case requires('hand')")


def _target_name(config) -> str:
    if config.getoption("--target"):
        return config.getoption("--target")
    return "device" if config.getoption("--device") else "sim"


def make_target(config, virtual: bool = False, workdir=None, **sim_kwargs) -> Target:
    """The configured target; QEMU keeps its flash file in `workdir` (a temporary folder if None)."""
    name = _target_name(config)
    if name == "sim":
        return start_sim_virtual(**sim_kwargs) if virtual else start_sim(**sim_kwargs)
    if name == "qemu":
        return start_qemu(workdir=workdir)
    url = config.getoption("--device")
    if not url:
        raise pytest.UsageError("--target device needs --device URL")
    return Target("device", url, set(TARGET_CAPABILITIES["device"]))


def pytest_collection_modifyitems(config, items):
    name = _target_name(config)
    caps = TARGET_CAPABILITIES[name]
    if name == "qemu" and qemu_missing_reason() is not None:
        # as the host's QEMU tests do: skipped with the reason here, and under CI=true
        # `make check-tools` has already failed the run
        skip = pytest.mark.skip(reason=f"target qemu: {qemu_missing_reason()}")
        for item in items:
            item.add_marker(skip)
        return
    for item in items:
        for mark in item.iter_markers("requires"):
            missing = [c for c in mark.args if c not in caps]
            if missing:
                item.add_marker(pytest.mark.skip(
                    reason=f"target {name}: " + "; ".join(missing_reason(name, c) for c in missing)))


@pytest.fixture
def target(request, tmp_path):
    """A fresh device for each case: faults latch and parameters persist, so no sharing
    (QEMU: a new flash file in the case's tmp_path, factory-programmed and set up)."""
    plant = request.node.get_closest_marker("sim_plant")
    kw = {"plant": dict(plant.kwargs)} if plant is not None and _target_name(request.config) == "sim" else {}
    t = make_target(request.config, virtual=request.node.get_closest_marker("virtual_clock") is not None,
                    workdir=tmp_path, **kw)
    yield t
    t.close()


@pytest.fixture
def device(target):
    from cinegen.device import Device

    dev = Device.open(target.url, handshake_timeout=5.0)
    yield dev
    dev.close()


@pytest.fixture
def metric(request):
    def record(name: str, value: str) -> None:
        _METRICS.append((request.node.name, name, value))
        request.node.user_properties.append((name, value))
    return record


def device_wait_for(device, predicate, seconds: float):
    """Wait up to `seconds` of device time (its own clock, from the state stream) until
    predicate() is truthy; its last value. On the virtual clock cases wait with this,
    never with the wall clock."""
    st = device.next_state(2.0)
    t_end = st.device_time + seconds
    value = predicate()
    while not value and st.device_time < t_end:
        st = device.next_state(2.0)
        value = predicate()
    return value


def device_wait(device, seconds: float) -> None:
    """Let `seconds` of device time pass."""
    device_wait_for(device, lambda: False, seconds)


def require_prompt_link(target, device, samples: int = 5) -> float:
    """Skip, saying why, when the link cannot carry the host's commands to the device
    within half the firmware's heartbeat timeout (round trip of a wrench command to its
    echo in the state stream, worst of `samples`): a case holding a force in real time
    would then only measure the machine's load (QEMU's UART takes one byte per emulator
    main-loop iteration, and a loaded machine starves that loop). The worst round trip."""
    if target.clock == "virtual":
        return 0.0
    timeout = device.read_param(420)  # heartbeat_timeout, s
    worst = 0.0
    for _ in range(samples):
        t0 = time.perf_counter()
        seq = device.send_wrench([0.0, 0.0, 0.0])
        if not wait_for(lambda: device.state.wrench_seq == seq, 2.0):
            worst = float("inf")
            break
        worst = max(worst, time.perf_counter() - t0)
    if worst > timeout / 2:
        load = os.getloadavg()[0]
        pytest.skip(f"target {target.name}: command round trip {worst * 1e3:.0f} ms > half the "
                    f"{timeout * 1e3:.0f} ms heartbeat timeout at load {load:.1f}; a force held in real "
                    f"time would time out on the machine's load, not on the firmware")
    return worst


def wait_for(predicate, timeout: float, period: float = 0.005):
    """Poll until predicate() is truthy; its last value (falsy on timeout)."""
    deadline = time.monotonic() + timeout
    value = predicate()
    while not value and time.monotonic() < deadline:
        time.sleep(period)
        value = predicate()
    return value


def _cell(text: str) -> str:
    """A Markdown table cell: a '|' in a figure's name would split it."""
    return str(text).replace("|", "\\|")


def pytest_sessionfinish(session, exitstatus):
    path = Path(session.config.getoption("--hil-summary"))
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    counts = {k: len(reporter.stats.get(k, [])) for k in ("passed", "failed", "skipped", "error")}
    lines = [f"# HIL summary — target `{_target_name(session.config)}`", "",
             f"{counts['passed']} passed, {counts['failed']} failed, {counts['skipped']} skipped, "
             f"{counts['error']} errors", "", "| case | outcome | note |", "| --- | --- | --- |"]
    for kind in ("passed", "failed", "skipped", "error"):
        for rep in reporter.stats.get(kind, []):
            if getattr(rep, "when", "call") != "call" and kind != "skipped":
                continue
            note = ""
            if kind == "skipped" and isinstance(rep.longrepr, tuple):
                note = rep.longrepr[2]
            lines.append(f"| {_cell(rep.nodeid.split('::')[-1])} | {kind} | {_cell(note)} |")
    if _METRICS:
        lines += ["", "## Measured", "", "| case | figure | value |", "| --- | --- | --- |"]
        lines += [f"| {_cell(t)} | {_cell(n)} | {_cell(v)} |" for t, n, v in _METRICS]
    path.write_text("\n".join(lines) + "\n")
