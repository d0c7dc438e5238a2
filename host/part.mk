# host/: device client, haptics, teleoperation. Included by the root Makefile.
# Tests are plain pytest (host/tests/test_device_* test_haptics_* test_teleop_*); the
# simulator-backed ones skip, saying why, when the native simulator is not built.

.PHONY: bench-host bench-contact test-host

BENCH_TARGETS += bench-host bench-contact

# End-to-end haptic latency on the simulated device (median, p99, host share, baseline)
# and the 5 N/mm wall stability table; both written into docs/haptics.md.
bench-host: native
	$(PY) -m cinegen.teleop.bench --doc docs/haptics.md

# The wall benchmark of the local contact model (issue 20): device-rendered vs host-only
# rendering on the simulated device, same run; table into docs/haptics.md.
bench-contact: native
	$(PY) -m cinegen.haptics.bench_contact --doc docs/haptics.md

# This part's tests alone (the full suite runs them too, via `make test`).
test-host: native
	$(PYTEST) -q host/tests/test_device_*.py host/tests/test_haptics_*.py host/tests/test_teleop_*.py

.PHONY: bench-teleop-net
BENCH_TARGETS += bench-teleop-net

# Command round trip and jitter, operator -> robot endpoint -> operator: in-process
# robot, raw UDP and Zenoh echoes of the same payload, the `cinegen robot` endpoint;
# loopback, and two network namespaces on a veth pair (root) with and without a delaying
# relay; and the contact rows (a 10 N/mm obstacle at 0 / 50 / 200 ms round trip, 1 % loss,
# model-mediated against wrench feedback, on the simulated device: hence native), and the
# free-motion tracking rows (the robot's tool against its commands at 0.2 m/s, 0 and 50 ms
# round trip, with and without 1 % loss). The tables go into docs/teleop-network.md.
bench-teleop-net: venv native
	$(PY) -m cinegen.teleop.net.bench --doc docs/teleop-network.md
	$(PY) -m cinegen.teleop.net.bench_contact --doc docs/teleop-network.md
	$(PY) -m cinegen.teleop.net.bench_tracking --doc docs/teleop-network.md
