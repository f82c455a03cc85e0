# uwbloc Crazyflie app: an out-of-tree app for Bitcraze's crazyflie-firmware that drives the
# Loco deck's DW1000 itself and runs the core's tag engine (see README.md).
#
#   make                     build against CRAZYFLIE_BASE (a crazyflie-firmware checkout)
#   make cload               flash over the Crazyradio
#   make check-stubs         compile every C file of the app for the Cortex-M4 against
#                            upstream_api.h instead of the firmware (no checkout needed: CI)
CRAZYFLIE_BASE ?= ../../crazyflie-firmware

# The firmware's build runs from CRAZYFLIE_BASE; give it absolute paths. ($(PWD) is not updated
# by make -C, $(CURDIR) is.)
OOT := $(CURDIR)
OOT_CONFIG := $(CURDIR)/app-config
EXTRA_CFLAGS += -I$(CURDIR)/../common/include

.DEFAULT_GOAL := all

# --- compile check against the declared upstream API
STUB_BUILD ?= build-stubs
STUB_CC ?= arm-none-eabi-gcc
STUB_CFLAGS := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os \
	-ffunction-sections -fdata-sections \
	-std=c11 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow \
	-DUWBLOC_UPSTREAM_STUBS -I$(CURDIR) -I$(CURDIR)/../common/include
STUB_SRCS := $(wildcard src/*.c src/core/*.c)
STUB_OBJS := $(patsubst %.c,$(STUB_BUILD)/%.o,$(STUB_SRCS))

.PHONY: check-stubs
check-stubs: $(STUB_OBJS)
	@arm-none-eabi-size -t $(STUB_OBJS)

$(STUB_BUILD)/%.o: %.c upstream_api.h
	@mkdir -p $(@D)
	@echo "  CC (stubs) $<"
	@$(STUB_CC) $(STUB_CFLAGS) -c $< -o $@

ifneq ($(wildcard $(CRAZYFLIE_BASE)/tools/make/oot.mk),)
include $(CRAZYFLIE_BASE)/tools/make/oot.mk
else
.PHONY: all cload clean
all cload:
	@echo "crazyflie-firmware not found at CRAZYFLIE_BASE=$(CRAZYFLIE_BASE):"
	@echo "  git clone --recursive https://github.com/bitcraze/crazyflie-firmware $(CRAZYFLIE_BASE)"
	@echo "or run: make CRAZYFLIE_BASE=/path/to/crazyflie-firmware"
	@exit 1
clean:
	rm -rf build $(STUB_BUILD)
endif
