# uwbloc anchor / base station firmware for NUCLEO-F401RE + DWM1000.
#
#   make                    anchor image, address from the DIP switches
#   make ADDR=3             anchor id 3 (0..255), switches ignored
#   make ROLE=base          base-station image
#   make ROLE=tdoa          TDoA anchor image: slot = the anchor id unless SLOT=k; the room's
#                           cycle SLOTS=8 slots of SLOT_US=1000 us (the same on every anchor)
#   make flash              program with st-flash (Debian: stlink-tools)
#   make flash-openocd      program with OpenOCD
#   make clean
#
# Builds build/<role>/uwbloc-<role>.{elf,bin,hex} from the portable core (firmware/common/src,
# unused code dropped by --gc-sections) and the platform files in src/, prints the size and
# fails when the image is over budget (text <= 32 KB; data + bss + stack <= 8 KB).

ROLE ?= anchor
ADDR ?=
SLOTS ?= 8
SLOT_US ?= 1000
SLOT ?=
CROSS ?= arm-none-eabi-
CC := $(CROSS)gcc
OBJCOPY := $(CROSS)objcopy
SIZE := $(CROSS)size

COMMON := ../common
BUILD ?= build/$(ROLE)
TARGET := $(BUILD)/uwbloc-$(ROLE)

TEXT_BUDGET := 32768
RAM_BUDGET := 8192

ifeq ($(ROLE),base)
ROLE_DEFS := -DUWBLOC_ROLE_BASE=1
else ifeq ($(ROLE),anchor)
ROLE_DEFS := -DUWBLOC_ROLE_BASE=0
else ifeq ($(ROLE),tdoa)
ROLE_DEFS := -DUWBLOC_ROLE_TDOA=1 -DUWBLOC_TDOA_SLOTS=$(SLOTS) -DUWBLOC_TDOA_SLOT_US=$(SLOT_US)
ifneq ($(SLOT),)
ROLE_DEFS += -DUWBLOC_TDOA_SLOT=$(SLOT)
endif
else
$(error ROLE must be anchor, base or tdoa)
endif
ifneq ($(ADDR),)
ROLE_DEFS += -DUWBLOC_ANCHOR_ADDR=$(ADDR)
endif

CPU := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
WARN := -std=c11 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow
CFLAGS := $(CPU) $(WARN) -Os -g -ffunction-sections -fdata-sections -fno-common \
	-I src -I $(COMMON)/include $(ROLE_DEFS)
LDFLAGS := $(CPU) -nostartfiles --specs=nano.specs -T stm32f401re.ld -Wl,--gc-sections \
	-Wl,-Map=$(TARGET).map -Wl,--print-memory-usage

SRCS := $(wildcard src/*.c) $(wildcard $(COMMON)/src/*.c)
OBJS := $(patsubst %.c,$(BUILD)/obj/%.o,$(subst ../,,$(SRCS)))

.PHONY: all size flash flash-openocd clean

all: $(TARGET).elf $(TARGET).bin $(TARGET).hex size

# Rebuild when ROLE, ADDR or the TDoA cycle change: the defines are part of the objects.
$(BUILD)/flags: FORCE
	@mkdir -p $(@D)
	@echo '$(CFLAGS)' | cmp -s - $@ || echo '$(CFLAGS)' > $@
FORCE:

# V=1 shows the commands.
Q := $(if $(V),,@)

$(BUILD)/obj/src/%.o: src/%.c $(BUILD)/flags
	@mkdir -p $(@D)
	@echo "  CC      $<"
	$(Q)$(CC) $(CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/obj/common/src/%.o: $(COMMON)/src/%.c $(BUILD)/flags
	@mkdir -p $(@D)
	@echo "  CC      $<"
	$(Q)$(CC) $(CFLAGS) -MMD -MP -c $< -o $@

$(TARGET).elf: $(OBJS) stm32f401re.ld
	@echo "  LD      $@"
	$(Q)$(CC) $(LDFLAGS) $(OBJS) -o $@

$(TARGET).bin: $(TARGET).elf
	$(Q)$(OBJCOPY) -O binary $< $@

$(TARGET).hex: $(TARGET).elf
	$(Q)$(OBJCOPY) -O ihex $< $@

# The .stack section is NOLOAD, so Berkeley `size` counts it in bss.
size: $(TARGET).elf
	@$(SIZE) $<
	@$(SIZE) $< | awk -v tb=$(TEXT_BUDGET) -v rb=$(RAM_BUDGET) 'NR == 2 { \
		ram = $$2 + $$3; \
		printf "budget: text %d / %d bytes, RAM (data+bss+stack) %d / %d bytes\n", $$1, tb, ram, rb; \
		if ($$1 > tb || ram > rb) { print "over budget"; exit 1 } }'

flash: $(TARGET).bin
	st-flash --reset write $< 0x08000000

flash-openocd: $(TARGET).elf
	openocd -f board/st_nucleo_f4.cfg -c "program $< verify reset exit"

clean:
	rm -rf build

-include $(OBJS:.o=.d)
