# CINEGEN: the two commands of the README are `make demo` and `make test`.
# Each part adds its own targets in <part>/part.mk; this file holds what they share.

.DEFAULT_GOAL := help
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c

ROOT   := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
BUILD  ?= $(ROOT)/build
VENV   := $(ROOT)/.venv
PY     := $(VENV)/bin/python
PYTEST := $(VENV)/bin/pytest
UV_VERSION := 0.13.14
UV     := $(BUILD)/tools/bin/uv
HOST_BUILD := $(BUILD)/host
export CINEGEN_BUILD_DIR := $(HOST_BUILD)

# Filled in by the parts: extra checks run by `make test` after the native build.
TEST_STEPS :=
BENCH_TARGETS :=

.PHONY: help venv native demo test check-tools audit-packages timing-loop pytest ctest clean distclean $(BENCH_TARGETS)

help:
	@echo "make demo    run the main job on the simulated device"
	@echo "make test    build everything and run every test"
	@echo "make fuzz    fuzz the protocol decoders (>= 60 s)"
	@echo "make hil     hardware-in-the-loop suite (DEVICE=URL for a real device)"
	@echo "make mutate  mutation testing of the safety-critical modules, table in docs/mutation.md"
	@echo "make audit-packages   before a release: system packages .ci/run does not install"
	@echo "make timing-loop      before a release: the timing-sensitive tests 20 times beside 2 busy processes"
	@echo "make bench-fw | bench-sim | bench-raff | bench-host | bench-ui | bench-ui-fault | bench-teleop-net   benchmarks, tables in docs/"

# --- Python: uv from PyPI, the environment from uv.lock --------------------------------
$(UV):
	python3 -m venv $(BUILD)/tools
	$(BUILD)/tools/bin/pip install --quiet --disable-pip-version-check uv==$(UV_VERSION)

# With bytecode: uv installs none, and with PYTHONDONTWRITEBYTECODE set (as on this machine)
# Python never caches it, so every process would compile numpy's, pinocchio's... modules
# anew at each start (docs/raff.md, the start-up table). .bytecode compiles once an
# environment synced before the sync did it; later syncs keep it up to date. The editable
# cinegen sources are compiled at every `make venv` (only changed files; a file that does
# not compile fails where it is imported, as without this).
$(VENV)/.synced: uv.lock pyproject.toml | $(UV)
	@UV_PROJECT_ENVIRONMENT=$(VENV) $(UV) sync --frozen --quiet --reinstall-package cinegen --compile-bytecode
	@touch $@

$(VENV)/.bytecode: | $(VENV)/.synced $(UV)
	@UV_PROJECT_ENVIRONMENT=$(VENV) $(UV) sync --frozen --quiet --compile-bytecode
	@touch $@

venv: $(VENV)/.synced $(VENV)/.bytecode
	@$(PY) -m compileall -qq $(ROOT)/host $(ROOT)/raff $(ROOT)/protocol $(ROOT)/sim >/dev/null || true

# --- Native parts: one CMake tree (CMakePresets.json), preset `host` -----------------
# quiet unless it fails (then the whole log): `make demo` must end with its URL
native: venv
	@cmake --preset host -B $(HOST_BUILD) >$(BUILD)/native.log 2>&1 || { cat $(BUILD)/native.log; exit 1; }
	@cmake --build $(HOST_BUILD) --parallel 2 -- --no-print-directory >>$(BUILD)/native.log 2>&1 \
		|| { cat $(BUILD)/native.log; exit 1; }

check-tools:
	@bash .ci/check-tools.sh

# Before a release: the Debian packages installed on this machine that a new machine lacks
# and that .ci/run's apt line does not bring in (a green CI here that fails on a new one).
# The audit tool and its new-machine package list belong to the machine, not to the project.
CI_PACKAGES_AUDIT ?= ../shared/tools/ci-packages-audit
audit-packages:
	@[ -x "$(CI_PACKAGES_AUDIT)" ] || { echo "audit-packages: no audit tool at $(CI_PACKAGES_AUDIT);" \
	    "set CI_PACKAGES_AUDIT=path/to/ci-packages-audit"; exit 2; }
	@out=$$("$(CI_PACKAGES_AUDIT)" .ci/run) && echo "$$out" && \
	  if echo "$$out" | grep -q '^  '; then echo "audit-packages: put each package above that the build" \
	    "or a test uses on .ci/run's apt line; uninstall the others and rerun the tests"; exit 1; fi

# Before a release, and after a change to a real-time path: the timing-sensitive tests
# (marker `timing`, the HIL suite on the simulator and on QEMU) LOOPS times beside LOAD busy
# processes; a failure is a flake to fix at its cause. Table in docs/getting-started.md.
LOOPS ?= 20
LOAD ?= 2
timing-loop: native arm-images
	$(PY) .ci/timing_loop.py --loops $(LOOPS) --load $(LOAD) --doc docs/getting-started.md

ctest: native
	ctest --test-dir $(HOST_BUILD) --output-on-failure --no-tests=error

pytest: native
	$(PYTEST) -q

-include protocol/part.mk firmware/part.mk firmware/ports/part.mk firmware/boot/part.mk \
         sim/part.mk raff/part.mk raff/solver/part.mk host/part.mk host/ui/part.mk hil_tests/part.mk \
         mutation/part.mk

test: check-tools native ctest $(TEST_STEPS) pytest
	@echo "make test: all passed"

# The main job: simulated device + teleoperation + web interface (prints its URL).
demo: native
	@$(VENV)/bin/cinegen demo $(DEMO_ARGS)

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)
