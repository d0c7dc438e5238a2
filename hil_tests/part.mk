# hil_tests/: the hardware-in-the-loop suite. `make hil` runs it against the simulator;
# `make hil DEVICE=URL` against a real device, `make hil TARGET=qemu` against the ARM image.

HIL_REPORTS := $(ROOT)/hil_tests/reports
HIL_ARGS = $(if $(DEVICE),--device $(DEVICE)) $(if $(TARGET),--target $(TARGET))

.PHONY: hil
hil: native $(if $(filter qemu,$(TARGET)),arm-images)
	@mkdir -p $(HIL_REPORTS)
	$(PYTEST) hil_tests -q -p no:cacheprovider $(HIL_ARGS) \
	    --junitxml=$(HIL_REPORTS)/junit.xml --hil-summary=$(HIL_REPORTS)/summary.md
	@echo "hil: JUnit XML and summary in hil_tests/reports/"

TEST_STEPS += hil

# The same suite against the ARM image in QEMU, in `make test` too: what QEMU runs is the
# firmware as the MCU builds it, and its slow UART finds what the simulator's link does not.
.PHONY: hil-qemu
hil-qemu: native arm-images
	@mkdir -p $(HIL_REPORTS)
	$(PYTEST) hil_tests -q -p no:cacheprovider --target qemu \
	    --junitxml=$(HIL_REPORTS)/junit-qemu.xml --hil-summary=$(HIL_REPORTS)/summary-qemu.md

TEST_STEPS += hil-qemu

# One command to start the QEMU image (bootloader + factory image) and serve its UART
# as a device URL until Ctrl-C; QEMU_DIR=folder keeps its flash file there.
.PHONY: qemu
qemu: venv arm-images
	$(PY) hil_tests/serve_qemu.py $(if $(QEMU_DIR),--dir $(QEMU_DIR))
