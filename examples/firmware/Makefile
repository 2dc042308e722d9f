# Bare-metal demo of the generated controller on emulated Cortex-M (QEMU), compared with the host.
#
#   make -C examples/firmware check     build, run under QEMU, run the host build, compare
#   make -C examples/firmware run       build and run under QEMU only (prints torques and phi-hat)
#   make -C examples/firmware all       build only
#
# One configuration is ARM-VARIANT: the float variant runs on a Cortex-M4F with hardware single
# precision (QEMU mps2-an386), the double variant on a Cortex-M3 with soft float (mps2-an385), and
# m7double / m7float on a Cortex-M7 with the double-precision FPU FPv5-D16 (mps2-an500).
# The float C is generated into $(BUILD)/src/ by `symgen generate --target cortex-m4f`; the double C is
# the committed generated/<arm>/.  Everything this Makefile writes is under $(BUILD)/ (default build/).
#
# Variables: ARMS, VARIANTS, PYTHON (the Python that has symgen installed), BUILD (output folder,
# default build; tests/test_firmware.py uses a temporary one), OPT (target optimisation, default
# -Os), STEPS, CROSS, HOSTCC, QEMU, TIMEOUT.

PYTHON ?= python3
ARMS ?= planar3 panda
VARIANTS ?= float double m7double m7float
CONFIGS := $(foreach arm,$(ARMS),$(foreach variant,$(VARIANTS),$(arm)-$(variant)))

BUILD ?= build
ifneq ($(words $(BUILD)),1)
$(error BUILD='$(BUILD)': make splits a path at its spaces; choose a folder whose path has none)
endif
export PYTHON BUILD

.PHONY: all run check clean FORCE

all: $(CONFIGS:%=$(BUILD)/%/all)

run: $(CONFIGS:%=$(BUILD)/%/run)

check: $(CONFIGS:%=$(BUILD)/%/out)
	$(PYTHON) compare.py $(CONFIGS:%=$(BUILD)/%)

# one rule per goal: a pattern rule with several targets would be run once for all of them
# (out and run after all: two sub-makes must never build the same configuration at once under -j)
$(BUILD)/%/all: FORCE
	+$(MAKE) --no-print-directory -f config.mk CONFIG=$* all
$(BUILD)/%/out: $(BUILD)/%/all FORCE
	+$(MAKE) --no-print-directory -f config.mk CONFIG=$* out
$(BUILD)/%/run: $(BUILD)/%/all FORCE
	+$(MAKE) --no-print-directory -f config.mk CONFIG=$* run
# m7float compiles the C that <arm>-float generates: after that configuration, never beside it
$(foreach arm,$(ARMS),$(eval $(BUILD)/$(arm)-m7float/all: $(BUILD)/$(arm)-float/all))

clean:
	rm -rf $(BUILD)

FORCE:
