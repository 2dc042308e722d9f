# One configuration of the firmware demo: make -f config.mk CONFIG=<arm>-<float|double|m7double|m7float> [all|image|host|out|run]
# (normally through the Makefile).  Outputs in $(BUILD)/<arm>-<variant>/, float C in $(BUILD)/src/.

CONFIG ?= planar3-float
ARM := $(word 1,$(subst -, ,$(CONFIG)))
VARIANT := $(word 2,$(subst -, ,$(CONFIG)))
ROOT := ../..
BUILD ?= build
B := $(BUILD)/$(CONFIG)

PYTHON ?= python3
SYMGEN ?= $(PYTHON) -m symgen.cli
CROSS ?= arm-none-eabi-
HOSTCC ?= gcc
QEMU ?= qemu-system-arm
TIMEOUT ?= 120
STEPS ?= 20
OPT ?= -Os
# the host build only provides reference numbers: -O0 compiles the largest generated file (panda.c) in about a second, and
# without -ffast-math (and with -std=c99, i.e. -ffp-contract=off) gcc gives the same IEEE results at any -O
HOST_OPT ?= -O0

WARN := -std=c99 -Wall -Wextra -Werror -pedantic
# FPv5-D16 of the Cortex-M7 (QEMU's mps2-an500) has double precision in hardware: both reals run on it
M7 := -mcpu=cortex-m7 -mthumb -mfloat-abi=hard -mfpu=fpv5-d16
ifeq ($(VARIANT),float)
SRC := $(BUILD)/src/$(ARM)_float
MACHINE := mps2-an386
ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
WARN += -Wdouble-promotion -Wfloat-conversion
REAL := float
else ifeq ($(VARIANT),double)
SRC := $(ROOT)/generated/$(ARM)
MACHINE := mps2-an385
ARCH := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
REAL := double
else ifeq ($(VARIANT),m7double)
# the committed double C: the code `symgen generate --target cortex-m7` writes (tests/test_generate_cli.py)
SRC := $(ROOT)/generated/$(ARM)
MACHINE := mps2-an500
ARCH := $(M7)
WARN += -Wdouble-promotion -Wfloat-conversion
REAL := double
else ifeq ($(VARIANT),m7float)
# the float configuration's C (the Makefile builds that configuration first)
SRC := $(BUILD)/src/$(ARM)_float
MACHINE := mps2-an500
ARCH := $(M7)
WARN += -Wdouble-promotion -Wfloat-conversion
REAL := float
else
$(error CONFIG=$(CONFIG): expected <arm>-float, <arm>-double, <arm>-m7double or <arm>-m7float)
endif

CFLAGS := $(WARN) $(ARCH) $(OPT) -ffunction-sections -fdata-sections -fstack-usage
LDFLAGS := $(ARCH) -nostartfiles --specs=nano.specs -T mps2.ld -Wl,--gc-sections -Wl,-Map=$(B)/fw.map
LDLIBS := -lm -lc -lgcc
# semihosting output on QEMU's stdout (without a chardev it goes to stderr, mixed with QEMU's own messages)
QEMU_FLAGS := -M $(MACHINE) -display none -monitor none -serial none \
    -chardev stdio,id=semihosting -semihosting-config enable=on,target=native,chardev=semihosting

# what the generated C depends on (the simulator and the checks do not change it)
SYMGEN_DEPS := $(filter-out %/simulation.py %/plant.py %/checks.py,\
    $(wildcard $(ROOT)/symgen/*.py $(ROOT)/symgen/codegen/*.py $(ROOT)/templates/*/*.jinja))

.PHONY: all run out image host
.DELETE_ON_ERROR:

all: image host
image: $(B)/fw.elf
host: $(B)/host/fw

out: $(B)/target.out

run: $(B)/target.out
	@cat $<

$(B)/target.out: $(B)/fw.elf
	timeout $(TIMEOUT) $(QEMU) $(QEMU_FLAGS) -kernel $< </dev/null >$@.tmp
	mv $@.tmp $@

$(B) $(B)/host:
	mkdir -p $@

ifeq ($(REAL),float)
$(SRC)/$(ARM).c $(SRC)/$(ARM).h &: $(ROOT)/robots/$(ARM).yaml $(SYMGEN_DEPS)
	$(SYMGEN) generate $< --target cortex-m4f --lang c -o $(SRC)
endif

$(B)/inputs.h: make_inputs.py $(ROOT)/generated/$(ARM)/$(ARM).py | $(B)
	$(PYTHON) make_inputs.py $(ARM) $(REAL) $@ --steps $(STEPS)

# target
$(B)/$(ARM).o: $(SRC)/$(ARM).c $(SRC)/$(ARM).h | $(B)
	$(CROSS)gcc $(CFLAGS) -I$(SRC) -c $< -o $@

$(B)/main.o: main.c fw_io.h $(B)/inputs.h $(SRC)/$(ARM).h | $(B)
	$(CROSS)gcc $(CFLAGS) -DFW_TARGET -I$(B) -I$(SRC) -c $< -o $@

$(B)/startup.o $(B)/semihost.o: $(B)/%.o: %.c fw_io.h | $(B)
	$(CROSS)gcc $(CFLAGS) -c $< -o $@

$(B)/fw.elf: $(B)/startup.o $(B)/semihost.o $(B)/main.o $(B)/$(ARM).o mps2.ld
	$(CROSS)gcc $(LDFLAGS) -o $@ $(filter %.o,$^) $(LDLIBS)

# host build of the same program (stdio instead of semihosting)
$(B)/host/$(ARM).o: $(SRC)/$(ARM).c $(SRC)/$(ARM).h | $(B)/host
	$(HOSTCC) $(WARN) $(HOST_OPT) -I$(SRC) -c $< -o $@

$(B)/host/main.o: main.c fw_io.h $(B)/inputs.h $(SRC)/$(ARM).h | $(B)/host
	$(HOSTCC) $(WARN) $(HOST_OPT) -I$(B) -I$(SRC) -c $< -o $@

$(B)/host/host_io.o: host_io.c fw_io.h | $(B)/host
	$(HOSTCC) $(WARN) $(HOST_OPT) -c $< -o $@

$(B)/host/fw: $(B)/host/main.o $(B)/host/host_io.o $(B)/host/$(ARM).o
	$(HOSTCC) -o $@ $^ -lm
