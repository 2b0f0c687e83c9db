# Top-level build. `make` builds the host artefacts under build/host/; `make test` runs every
# test; `make bench` prints the benchmark figures; `make paper` reproduces the paper into out/.
# See README.md and docs/.

SHELL     := /bin/bash
CC        ?= gcc
ARM_CC    ?= arm-none-eabi-gcc
BUILD     := build/host
VENV_PY   := .venv/bin/python
PY        ?= $(if $(wildcard $(VENV_PY)),$(VENV_PY),python3)

# Strict C99 warnings, errors on every compiler (style note). -ffp-contract=off keeps gcc from
# fusing a*b+c into FMA, so the host and the Cortex-M4 round the same way.
WARN := -std=c99 -Wall -Wextra -Werror -pedantic -Wdouble-promotion -Wconversion \
        -Wsign-conversion -Wfloat-equal -Wundef -Wcast-align -Wswitch-enum \
        -Wmissing-declarations -Wmissing-prototypes -Wstrict-prototypes -Wshadow \
        -Wpointer-arith -Wcast-qual -Wwrite-strings -Wnull-dereference
OPT    := -O2 -g -ffp-contract=off
GEN    := build/gen
# config/ is the host-side PARAMS.json loader, below both the Linux HAL and the host tools;
# the HAL is compiled without tools/c on its include path, so it cannot reach up into it.
# firmware/ is the joint (app.c), firmware/control/ the law, firmware/comm/ the protocol and XCP.
FW_DIRS  := firmware firmware/control firmware/comm
FW_INC   := $(addprefix -I,$(FW_DIRS))
FW_HDR   := $(wildcard $(addsuffix /*.h,$(FW_DIRS)))
BASE_CFLAGS := $(WARN) $(OPT) -fPIC $(FW_INC) -I$(GEN) -Iconfig
CFLAGS := $(BASE_CFLAGS) -Itools/c
LDLIBS := -lm

FW_SRC   := $(sort $(wildcard $(addsuffix /*.c,$(FW_DIRS))))
FW_OBJ   := $(addprefix $(BUILD)/fw/,$(notdir $(FW_SRC:.c=.o))) $(BUILD)/fw/rbfctl_can.o
DBC      := firmware/comm/rbfctl.dbc
CONFIG_SRC := config/params_json.c config/params_file.c config/json_strict.c
CONFIG_OBJ := $(patsubst config/%.c,$(BUILD)/config/%.o,$(CONFIG_SRC))
HOST_SRC := tools/c/ctl_record.c
HOST_OBJ := $(CONFIG_OBJ) $(patsubst tools/c/%.c,$(BUILD)/tools/%.o,$(HOST_SRC))
HAL_SRC  := $(sort $(wildcard hal/linux/*.c))
HAL_SHARED := hal/lateness.c hal/app_bridge.c
HAL_OBJ  := $(patsubst hal/linux/%.c,$(BUILD)/hal/%.o,$(HAL_SRC)) \
            $(patsubst hal/%.c,$(BUILD)/hal/%.o,$(HAL_SHARED))
# The Linux HAL needs POSIX and SocketCAN declarations beyond C99; same warnings otherwise.
HAL_CFLAGS := $(BASE_CFLAGS) -D_DEFAULT_SOURCE -Ihal -Ihal/linux
TEST_SRC := $(sort $(wildcard tests/c/test_*.c))
TEST_BIN := $(patsubst tests/c/%.c,$(BUILD)/tests/%,$(TEST_SRC))

.PHONY: all test test-c test-py test-hil test-vm cppcheck lint target-check target target-boot pil bench seedkey \
        paper designs hil fuzz fuzz-burst clean distclean help FORCE

# ---- Cortex-M4F (STM32F405/407) -------------------------------------------------------------
TGT       := build/target
ARM_FLAGS := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
CORE_SRC  := $(addprefix firmware/control/,ctl.c ctl_validate.c ctl_math.c metric.c rbf.c projection.c law.c actuator.c)
PIL_SRC   := $(CORE_SRC) hal/stm32f4/startup.c hal/stm32f4/semihost.c tools/pil/pil_main.c
PIL_MODES := paper discrete
PIL_PLANTS := cruise dcmotor3 twomass
# the vectors are made by a pattern rule; keep them (make would delete them as intermediates)
.SECONDARY: $(addprefix $(TGT)/pil_vectors_,$(addsuffix .c,$(PIL_MODES) \
             $(addprefix plant_,$(PIL_PLANTS))))
QEMU_M4   := qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial none \
             -semihosting-config enable=on,target=native
# The full image: the firmware, the shared HAL glue and the STM32F4 backend, with the
# configuration compiled in (TARGET_PARAMS: a PARAMS.json; default: the HIL's case adapt_sw).
TGT_SRC   := $(FW_SRC) $(GEN)/rbfctl_can.c hal/lateness.c hal/app_bridge.c \
             $(addprefix hal/stm32f4/,startup.c clock.c hal_status.c hal_timer.c hal_can.c \
               bxcan_timing.c frame_queue.c gpio.c iwdg.c console.c hal_random.c main.c) \
             $(TGT)/fw_config.c
TGT_OBJ   := $(addprefix $(TGT)/obj/,$(notdir $(TGT_SRC:.c=.o)))
TGT_CFLAGS := $(WARN) -O2 -g -ffp-contract=off $(ARM_FLAGS) -ffunction-sections -fdata-sections \
             -fstack-usage $(FW_INC) -I$(GEN) -Ihal -Ihal/stm32f4
TGT_LDFLAGS := $(ARM_FLAGS) -nostartfiles --specs=nano.specs --specs=nosys.specs \
             -T hal/stm32f4/stm32f405.ld -Wl,--gc-sections
TARGET_PARAMS ?=
vpath %.c $(FW_DIRS) $(GEN) hal hal/stm32f4 $(TGT)
all: $(BUILD)/libctl.a $(BUILD)/ctl_replay $(BUILD)/libctl_sil.so $(BUILD)/ctl_bench \
     $(BUILD)/firmware $(TEST_BIN) $(BUILD)/canshim.so $(BUILD)/canshim_hub $(BUILD)/rbfctl.a2l \
     $(BUILD)/librbfctl_seedkey.so

# The socket-level stand-in for CAN_RAW (for kernels without vcan; tools/with-bus runs a command
# on it, docs/bus.md): LD_PRELOAD library and its hub. Linux-only host tools.
# glibc declares bind, sendto and recvfrom with a transparent union under _GNU_SOURCE (needed
# for RTLD_NEXT), which -pedantic rejects in their redefinitions: -Wno-pedantic here only.
SHIM_CFLAGS := $(WARN) $(OPT) -D_GNU_SOURCE -Wno-pedantic
$(BUILD)/canshim.so: tools/canshim/canshim.c tools/canshim/canshim.h | $(BUILD)
	$(CC) $(SHIM_CFLAGS) -fPIC -shared $< -o $@ -ldl
$(BUILD)/canshim_hub: tools/canshim/canshim_hub.c tools/canshim/canshim.h | $(BUILD)
	$(CC) $(SHIM_CFLAGS) $< -o $@

# ---- The seed & key library (tools/seedkey/seedkey.h) ---------------------------------------
# The firmware's key derivation, with its own siphash.c, behind the ASAM seed & key interface
# CANape, INCA and pyxcp load. The secret stays out: each call reads the file that
# RBFCTL_XCP_SECRET_FILE names. `make seedkey`: the Linux library (in `all` too) and, where
# MinGW-w64 is installed (tools/setup.sh), the Windows DLLs, 64 and 32 bit, __cdecl exports.
# `make seedkey SEEDKEY_SECRET=FILE`: the same with FILE's secret compiled in, into
# build/host/seedkey_secret/ or SEEDKEY_DIR=DIR (the libraries in build/host/ stay without
# it); make warns.
SK_SRC     := tools/seedkey/seedkey.c firmware/comm/siphash.c
SK_DEPS    := $(SK_SRC) tools/seedkey/seedkey.h firmware/comm/siphash.h firmware/comm/xcp.h \
              firmware/comm/protocol.h firmware/control/ctl_config.h
SK_CFLAGS  := $(WARN) $(OPT) -DRBFCTL_SEEDKEY_BUILD -Itools/seedkey -Ifirmware/comm \
              -Ifirmware/control
SK_DLLFLAGS := -shared -static-libgcc -Wl,--no-insert-timestamp
SK_MINGW64 := $(shell command -v x86_64-w64-mingw32-gcc 2>/dev/null)
SK_MINGW32 := $(shell command -v i686-w64-mingw32-gcc 2>/dev/null)
SEEDKEY_DIR ?= $(BUILD)/seedkey_secret
SK_SECRET_DIR := $(SEEDKEY_DIR)
SK_DIR     := $(if $(SEEDKEY_SECRET),$(SK_SECRET_DIR),$(BUILD))
SK_LIBS    := librbfctl_seedkey.so $(if $(SK_MINGW64),rbfctl_seedkey.dll) \
              $(if $(SK_MINGW32),rbfctl_seedkey32.dll)
seedkey: $(addprefix $(SK_DIR)/,$(SK_LIBS))
	@$(if $(SK_MINGW64)$(SK_MINGW32),:,echo "seedkey: no MinGW-w64 here (tools/setup.sh \
	  installs it): no Windows DLLs")
	@$(if $(SEEDKEY_SECRET),echo "seedkey: WARNING: the libraries in $(SK_DIR)/ hold the \
	  secret of $(SEEDKEY_SECRET): a copy of them unlocks every controller with that \
	  secret. Give them to no one you would not give the secret." >&2,:)
%/librbfctl_seedkey.so: $(SK_DEPS)
	@mkdir -p $(@D)
	$(CC) $(SK_CFLAGS) $(SK_EXTRA) -fPIC -fvisibility=hidden -shared $(SK_SRC) -o $@
%/rbfctl_seedkey.dll: $(SK_DEPS)
	@mkdir -p $(@D)
	x86_64-w64-mingw32-gcc $(SK_CFLAGS) $(SK_EXTRA) $(SK_DLLFLAGS) $(SK_SRC) -o $@
%/rbfctl_seedkey32.dll: $(SK_DEPS)
	@mkdir -p $(@D)
	i686-w64-mingw32-gcc $(SK_CFLAGS) $(SK_EXTRA) $(SK_DLLFLAGS) $(SK_SRC) -o $@
# The compiled-in secret: a header made from FILE (32 hexadecimal digits, whitespace ignored),
# in a folder only its owner can read, rewritten only when the secret changes.
$(addprefix $(SK_SECRET_DIR)/,librbfctl_seedkey.so rbfctl_seedkey.dll rbfctl_seedkey32.dll): \
    $(SK_SECRET_DIR)/seedkey_secret.h
$(SK_SECRET_DIR)/%: SK_EXTRA := -DRBFCTL_SEEDKEY_BUILTIN -I$(SK_SECRET_DIR)
$(SK_SECRET_DIR)/seedkey_secret.h: FORCE
	@test -n "$(SEEDKEY_SECRET)" || { echo "seedkey: SEEDKEY_SECRET=FILE names the secret" >&2; \
	  exit 1; }
	@test -r '$(SEEDKEY_SECRET)' || { echo "seedkey: cannot read $(SEEDKEY_SECRET)" >&2; exit 1; }
	@mkdir -p $(@D) && chmod 700 $(@D)
	@umask 077; hex=$$(tr -d ' \t\n\r\v\f' < '$(SEEDKEY_SECRET)') || exit 1; \
	  msg="seedkey: $(SEEDKEY_SECRET): expected 32 hexadecimal digits"; \
	  printf '%s' "$$hex" | grep -Eqx '[0-9a-fA-F]{32}' || { echo "$$msg" >&2; exit 1; }; \
	  printf '#define RBFCTL_SEEDKEY_SECRET_BYTES %s\n' \
	    "$$(printf '%s' "$$hex" | sed -E 's/(..)/0x\1U, /g; s/, $$//')" > $@.tmp; \
	  if cmp -s $@.tmp $@; then rm -f $@.tmp; else mv $@.tmp $@; fi

help:
	@echo "make            build host artefacts into $(BUILD)/"
	@echo "make test       everything: C unit tests (cmocka), cppcheck, ruff and mypy, the MCU"
	@echo "                image and its report, PIL and boot under qemu, a fuzzing burst,"
	@echo "                pytest, HIL over vcan"
	@echo "make test-c     the cmocka suites (tests/c)"
	@echo "make test-py    pytest tests/py (SIL, loaders, command lines, the paper's claims)"
	@echo "make test-hil   pytest tests/hil over vcan0 (in an emulated kernel if this one has none)"
	@echo "make test-vm    pytest tests/vm: the emulated kernel's signals and output (where it is used)"
	@echo "make cppcheck   static analysis of the C, warnings as errors"
	@echo "make lint       ruff and mypy over the Python"
	@echo "make target-check  firmware/ compiles for the Cortex-M4F"
	@echo "make fuzz       every fuzzer (PARAMS.json, replay CSV, CAN frames, ctl_step) under"
	@echo "                ASan+UBSan for FUZZ_SECONDS each (default 60); libFuzzer with clang,"
	@echo "                a random driver with gcc; inputs that reach new code are merged"
	@echo "                into tests/fuzz/corpus/ (libFuzzer); then fuzz_files (Python: plant"
	@echo "                files, scenarios, campaigns) for FUZZ_SECONDS, failures in"
	@echo "                build/fuzz/crash-files-*"
	@echo "make fuzz-burst the same, 5 s each, into a scratch corpus (part of make test)"
	@echo "make target     the STM32F405/407 image build/target/rbfctl.{elf,bin,map}, with the"
	@echo "                size, stack and double-precision report (fails over budget)"
	@echo "                TARGET_PARAMS=FILE.json compiles another configuration in (checked"
	@echo "                as the firmware checks it; TARGET_PARAMS_UNCHECKED=1 skips that, for"
	@echo "                the boot test of the image's own rejection)"
	@echo "make pil        the control core on an emulated Cortex-M4F over recorded vectors"
	@echo "                (PLANT=my_plant.toml: that plant file's design only)"
	@echo "make target-boot  boot the image in qemu: safe state without a bxCAN model"
	@echo "make seedkey    the XCP seed & key library CANape, INCA and pyxcp load: the .so, and"
	@echo "                the Windows DLLs where MinGW-w64 is installed (the secret is read at"
	@echo "                run time from RBFCTL_XCP_SECRET_FILE; SEEDKEY_SECRET=FILE compiles it in)"
	@echo "make bench      benchmarks: controller step (ctl_bench, callgrind), SIL run, numpy"
	@echo "                comparison; it also builds the MCU image (make target), runs the PIL"
	@echo "                and a HIL run (in the emulated kernel where there is no vcan;"
	@echo "                TRANSPORT=canshim: over tools/with-bus)"
	@echo "make paper      reproduce the paper's Section 4 into out/paper/ (SIL)"
	@echo "make designs    rewrite host_sim/plants/designs/ (PARAMS.json and scenario of every"
	@echo "                library plant) from the plant files"
	@echo "make hil        the firmware process against the plant over SocketCAN (vcan0,"
	@echo "                or an emulated kernel when this one has no vcan) into out/hil/"
	@echo "                SCENARIO=FILE CASE=NAME: another scenario (a campaign's worst run)"
	@echo "                TRANSPORT=canshim: over the CAN-socket stand-in instead (tools/with-bus:"
	@echo "                no vcan, no root, real time at the firmware's rate; docs/bus.md)"
	@echo "make clean      remove build/ and out/, except build/vm (the downloaded kernel of the"
	@echo "                emulated one, about 400 MB, which works offline once fetched)"
	@echo "make distclean  remove build/vm too"
	@echo "make help       this list"

# The CAN frame layouts are generated from the DBC (the single source of truth), without any
# double-precision code, and compiled with the same warnings as the hand-written firmware.
$(GEN)/rbfctl_can.c $(GEN)/rbfctl_can.h &: $(DBC)
	@mkdir -p $(GEN)
	$(PY) -m cantools generate_c_source --no-floating-point-numbers --use-float \
	  --database-name rbfctl_can -o $(GEN) $(DBC) >/dev/null
$(BUILD)/fw/rbfctl_can.o: $(GEN)/rbfctl_can.c $(GEN)/rbfctl_can.h | $(BUILD)/fw
	$(CC) $(CFLAGS) -c $< -o $@
$(BUILD)/fw/%.o: firmware/%.c $(FW_HDR) $(GEN)/rbfctl_can.h | $(BUILD)/fw
	$(CC) $(CFLAGS) -c $< -o $@
$(BUILD)/fw/%.o: firmware/control/%.c $(FW_HDR) | $(BUILD)/fw
	$(CC) $(CFLAGS) -c $< -o $@
$(BUILD)/fw/%.o: firmware/comm/%.c $(FW_HDR) $(GEN)/rbfctl_can.h | $(BUILD)/fw
	$(CC) $(CFLAGS) -c $< -o $@
$(BUILD)/tools/%.o: tools/c/%.c $(wildcard $(FW_HDR) tools/c/*.h config/*.h) $(GEN)/rbfctl_can.h | $(BUILD)/tools
	$(CC) $(CFLAGS) -c $< -o $@
$(BUILD)/config/%.o: config/%.c $(wildcard $(FW_HDR) config/*.h) $(GEN)/rbfctl_can.h | $(BUILD)/config
	$(CC) $(BASE_CFLAGS) -c $< -o $@
$(BUILD)/hal/%.o: hal/%.c $(wildcard hal/*.h $(FW_HDR)) $(GEN)/rbfctl_can.h | $(BUILD)/hal
	$(CC) $(BASE_CFLAGS) -Ihal -c $< -o $@
$(BUILD)/hal/%.o: hal/linux/%.c $(wildcard hal/*.h hal/linux/*.h $(FW_HDR)) $(GEN)/rbfctl_can.h | $(BUILD)/hal
	$(CC) $(HAL_CFLAGS) -I$(BUILD)/gen -c $< -o $@
$(BUILD)/hal/main.o: $(BUILD)/gen/build_id.h
# Linked non-PIE: the application (rbfctl_app) sits at the ELF's link address, below 4 GiB, so
# the XCP addresses are the symbols' own and the A2L's survive a2ltool --update (app_xcp.h).
$(BUILD)/firmware: $(HAL_OBJ) $(CONFIG_OBJ) $(BUILD)/libctl.a
	$(CC) -no-pie $^ -lcjson $(LDLIBS) -o $@

# The build identity of each image (its EPK, in the A2L and readable over XCP): the first 12
# hexadecimal digits of the SHA-256 of every source it is built from, rewritten only when
# they change. The MCU image's includes its configuration (fw_config.c).
HOST_ID_SRC := $(sort $(FW_SRC) $(FW_HDR) $(HAL_SRC) $(HAL_SHARED) $(wildcard hal/*.h \
               hal/linux/*.h) $(CONFIG_SRC) $(DBC))
define build_id
	@mkdir -p $(@D)
	@id=$$(cat $(1) | sha256sum | cut -c1-12); \
	  echo "#define RBFCTL_BUILD_ID \"$$id\"" | cmp -s - $@ || \
	  echo "#define RBFCTL_BUILD_ID \"$$id\"" > $@
endef
$(BUILD)/gen/build_id.h: $(HOST_ID_SRC)
	$(call build_id,$(HOST_ID_SRC))
# The A2L of each image, from its symbols and DWARF (host_sim/xcp/a2l.py): the XCP addresses
# are rbfctl_app's own (app_t differs between the 64-bit host and the Cortex-M4), the EPK is
# the image's, the DAQ event's cycle the configuration's Ts: the host's from the PARAMS.json
# the HIL runs, the MCU's from TARGET_PARAMS or, without it, the one compiled in.
A2L_DEPS := $(addprefix host_sim/xcp/,a2l.py a2l_write.py a2l_xcp.py) host_sim/cli/a2l.py $(DBC)
A2L_HOST_PARAMS := host_sim/scenarios/paper_params.json
$(BUILD)/rbfctl.a2l: $(BUILD)/firmware $(A2L_DEPS) $(A2L_HOST_PARAMS)
	$(PY) -m host_sim a2l $< -o $@ --params $(A2L_HOST_PARAMS)
$(TGT)/rbfctl.a2l: $(TGT)/rbfctl.elf $(A2L_DEPS) $(wildcard $(TARGET_PARAMS))
	$(PY) -m host_sim a2l $< -o $@ $(if $(TARGET_PARAMS),--params $(TARGET_PARAMS))
$(BUILD)/libctl.a: $(FW_OBJ)
	$(AR) rcs $@ $^
$(BUILD)/ctl_replay: $(BUILD)/tools/ctl_replay.o $(BUILD)/tools/replay.o $(HOST_OBJ) $(BUILD)/libctl.a
	$(CC) $^ -lcjson $(LDLIBS) -o $@
$(BUILD)/libctl_sil.so: $(BUILD)/tools/ctl_sil.o $(BUILD)/tools/ctl_batch.o $(BUILD)/tools/ctl_chunk.o \
                      $(HOST_OBJ) $(FW_OBJ)
	$(CC) -shared $^ -lcjson $(LDLIBS) -o $@
$(BUILD)/ctl_bench: $(BUILD)/tools/ctl_bench.o $(HOST_OBJ) $(BUILD)/libctl.a
	$(CC) $^ -lcjson $(LDLIBS) -o $@
# The MCU backend's pure parts (bit timing, the receive queue) are tested on the host too.
MCU_PURE := $(BUILD)/mcu/bxcan_timing.o $(BUILD)/mcu/frame_queue.o $(BUILD)/hal/lateness.o
$(BUILD)/mcu/%.o: hal/stm32f4/%.c $(wildcard hal/*.h hal/stm32f4/*.h) | $(BUILD)/mcu
	$(CC) $(CFLAGS) -Ihal -Ihal/stm32f4 -c $< -o $@
# Drivers against RAM standing in for their registers (qemu models neither the bxCAN, the
# RCC nor the IWDG): built with STM32F4_TEST_REGS, see hal/stm32f4/stm32f4.h.
FAKE_DEPS := tests/c/stm32f4_fake.c hal/stm32f4/hal_status.c hal/stm32f4/gpio.c $(MCU_PURE) $(BUILD)/libctl.a \
             $(wildcard hal/*.h hal/stm32f4/*.h tests/c/*.h)
FAKE_CC = $(CC) $(CFLAGS) -DSTM32F4_TEST_REGS -Ihal -Ihal/stm32f4 $(filter %.c %.o %.a,$^) \
          -lcmocka $(LDLIBS) -o $@
$(BUILD)/tests/test_bxcan_driver: tests/c/test_bxcan_driver.c hal/stm32f4/hal_can.c $(FAKE_DEPS) | $(BUILD)/tests
	$(FAKE_CC)
$(BUILD)/tests/test_stm32f4_setup: tests/c/test_stm32f4_setup.c hal/stm32f4/clock.c \
    hal/stm32f4/iwdg.c $(FAKE_DEPS) | $(BUILD)/tests
	$(FAKE_CC)
$(BUILD)/tests/test_stm32f4_random: tests/c/test_stm32f4_random.c hal/stm32f4/hal_random.c \
    $(FAKE_DEPS) | $(BUILD)/tests
	$(FAKE_CC)
$(BUILD)/tests/test_app_bridge: tests/c/test_app_bridge.c $(BUILD)/hal/app_bridge.o $(HOST_OBJ) \
    $(BUILD)/libctl.a | $(BUILD)/tests
	$(CC) $(CFLAGS) -Ihal $^ -lcmocka -lcjson $(LDLIBS) -o $@
$(BUILD)/tests/%: tests/c/%.c $(HOST_OBJ) $(MCU_PURE) $(BUILD)/libctl.a $(wildcard tests/c/*.h) | $(BUILD)/tests
	$(CC) $(CFLAGS) -Ihal -Ihal/stm32f4 $(filter-out %.h,$^) -lcmocka -lcjson $(LDLIBS) -o $@
$(BUILD) $(BUILD)/fw $(BUILD)/tools $(BUILD)/config $(BUILD)/tests $(BUILD)/hal $(BUILD)/mcu:
	mkdir -p $@

test: all cppcheck lint target-check target pil target-boot test-c fuzz-burst test-py test-hil test-vm

# Python lint and types (configured in pyproject.toml).
lint:
	$(PY) -m ruff check host_sim tests tools
	$(PY) -m mypy

# ---- fuzzing: one harness per input surface (tests/fuzz), under ASan and UBSan ----------------
FUZZ_SECONDS ?= 60
FUZZ_NAMES := params replay can step
FUZZ_DIR   := build/fuzz
FUZZ_SRC   := $(FW_SRC) $(GEN)/rbfctl_can.c config/params_json.c config/params_file.c config/json_strict.c \
              tools/c/replay.c tools/c/ctl_record.c
FUZZ_CLANG := $(shell command -v clang 2>/dev/null)
FUZZ_LIBFUZZER := $(if $(FUZZ_CLANG),$(shell echo 'int LLVMFuzzerTestOneInput(const char *d, long n){(void)d;(void)n;return 0;}' \
              | clang -x c -fsanitize=fuzzer - -o /dev/null 2>/dev/null && echo yes))
FUZZ_FLAGS := -std=c99 -D_DEFAULT_SOURCE -Wall -Wextra -Werror -O1 -g -ffp-contract=off \
              -fsanitize=address,undefined -fno-sanitize-recover=all $(FW_INC) -I$(GEN) -Iconfig -Itools/c \
              -Itests/fuzz
ifeq ($(FUZZ_LIBFUZZER),yes)
FUZZ_BUILD = clang $(FUZZ_FLAGS) -fsanitize=fuzzer $(FUZZ_SRC) tests/fuzz/fuzz_$*.c -lcjson -lm -o $@
else
FUZZ_BUILD = $(CC) $(FUZZ_FLAGS) $(FUZZ_SRC) tests/fuzz/fuzz_$*.c tests/fuzz/driver.c -lcjson -lm -o $@
endif
# Seeds beyond tests/fuzz/corpus/NAME: the loaders' shared corpus for params.
FUZZ_SEEDS_params := tests/corpus/params/good tests/corpus/params/bad tests/corpus/params/bad_semantic
$(FUZZ_DIR)/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_SRC) $(wildcard tests/fuzz/*.h $(FW_HDR) tools/c/*.h config/*.h) \
                    $(GEN)/rbfctl_can.h
	@mkdir -p $(FUZZ_DIR)
	$(FUZZ_BUILD)
# make fuzz runs each fuzzer from its corpus into a work folder, then (libFuzzer) merges into
# tests/fuzz/corpus/NAME only the inputs that reach new code, so the kept corpus stays small.
# The burst of make test works in a scratch folder and keeps nothing.
fuzz: $(addprefix $(FUZZ_DIR)/fuzz_,$(FUZZ_NAMES)) $(BUILD)/libctl_sil.so
	@set -e; $(foreach n,$(FUZZ_NAMES),\
	  echo "== fuzz_$(n), $(FUZZ_SECONDS) s ($(if $(FUZZ_LIBFUZZER),libFuzzer,random driver))"; \
	  mkdir -p $(FUZZ_DIR)/work-$(n); \
	  $(FUZZ_DIR)/fuzz_$(n) -max_total_time=$(FUZZ_SECONDS) -artifact_prefix=$(FUZZ_DIR)/crash-$(n)- \
	    -print_final_stats=1 $(FUZZ_DIR)/work-$(n) tests/fuzz/corpus/$(n) $(FUZZ_SEEDS_$(n)) \
	    > $(FUZZ_DIR)/fuzz-$(n).log 2>&1 \
	    || { tail -n 40 $(FUZZ_DIR)/fuzz-$(n).log; echo "fuzz_$(n): FAILED"; exit 1; }; \
	  grep -E "^Done|^driver:|stat::number_of_executed_units|stat::peak_rss" $(FUZZ_DIR)/fuzz-$(n).log || true; \
	  $(if $(FUZZ_LIBFUZZER),$(FUZZ_DIR)/fuzz_$(n) -merge=1 tests/fuzz/corpus/$(n) $(FUZZ_DIR)/work-$(n) \
	    > $(FUZZ_DIR)/merge-$(n).log 2>&1 && grep -E "MERGE-OUTER: [0-9]+ new files" $(FUZZ_DIR)/merge-$(n).log;,) )
	@echo "== fuzz_files, $(FUZZ_SECONDS) s (plant files, scenarios, campaigns: tests/fuzz/fuzz_files.py)"
	@$(PY) tests/fuzz/fuzz_files.py --seconds $(FUZZ_SECONDS) --out $(FUZZ_DIR)
fuzz-burst: $(addprefix $(FUZZ_DIR)/fuzz_,$(FUZZ_NAMES)) $(BUILD)/libctl_sil.so
	@set -e; $(foreach n,$(FUZZ_NAMES),\
	  rm -rf $(FUZZ_DIR)/scratch-$(n); mkdir -p $(FUZZ_DIR)/scratch-$(n); \
	  $(FUZZ_DIR)/fuzz_$(n) -max_total_time=5 -artifact_prefix=$(FUZZ_DIR)/crash-$(n)- \
	    $(FUZZ_DIR)/scratch-$(n) tests/fuzz/corpus/$(n) $(FUZZ_SEEDS_$(n)) > $(FUZZ_DIR)/burst-$(n).log 2>&1 \
	    || { tail -n 40 $(FUZZ_DIR)/burst-$(n).log; echo "fuzz_$(n): FAILED (log: $(FUZZ_DIR)/burst-$(n).log)"; exit 1; }; \
	  echo "fuzz_$(n): 5 s, $$(grep -Eo '([0-9]+ runs)' $(FUZZ_DIR)/burst-$(n).log | tail -n 1), no property failed";)
	@$(PY) tests/fuzz/fuzz_files.py --seconds 5 --out $(FUZZ_DIR)

test-c: $(TEST_BIN)
	@set -e; for t in $(TEST_BIN); do echo "== $$t"; $$t; done

# cppcheck over the firmware and the host C, warnings as errors.
cppcheck:
	cppcheck --quiet --error-exitcode=1 --std=c99 --enable=warning,style,performance,portability \
	  --inline-suppr --suppress=missingIncludeSystem $(FW_INC) -I$(GEN) -Itools/c -Ihal \
	  -Ihal/linux -Itools/seedkey firmware tools/c tools/canshim tools/seedkey hal

# The firmware sources must compile cleanly for the Cortex-M4F too (full target build: issue 4).
target-check: $(GEN)/rbfctl_can.h
	@if command -v $(ARM_CC) >/dev/null 2>&1; then \
	  for f in $(FW_SRC) $(GEN)/rbfctl_can.c; do \
	    $(ARM_CC) $(WARN) -O2 -ffp-contract=off -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 \
	      -mfloat-abi=hard $(FW_INC) -I$(GEN) -c $$f -o /dev/null || exit 1; \
	  done; echo "target-check: firmware/ compiles for Cortex-M4F with $(ARM_CC)"; \
	else echo "target-check: $(ARM_CC) not installed (tools/setup.sh installs it)"; exit 1; fi

# Processor in the loop: the control core on an emulated Cortex-M4F over recorded vectors,
# compared with the host build's outputs (exit status checked).
# One vector set and one image per switching mode: PIL checks both against the host build.
$(TGT)/pil_vectors_%.c: tools/pil/make_vectors.py $(BUILD)/ctl_replay $(BUILD)/libctl_sil.so \
                      host_sim/scenarios/paper.toml host_sim/scenarios/paper_params.json
	@mkdir -p $(TGT)
	$(PY) tools/pil/make_vectors.py $@ --switching-mode $*
$(TGT)/pil_%.elf: $(PIL_SRC) $(TGT)/pil_vectors_%.c $(wildcard $(FW_HDR) hal/stm32f4/*.h tools/pil/*.h) \
                  hal/stm32f4/stm32f405.ld
	$(ARM_CC) $(WARN) -O2 -ffp-contract=off $(ARM_FLAGS) $(FW_INC) -Ihal -Ihal/stm32f4 -Itools/pil \
	  -ffunction-sections -fdata-sections -nostartfiles --specs=nano.specs --specs=nosys.specs -u _printf_float \
	  -T hal/stm32f4/stm32f405.ld -Wl,--gc-sections -Wl,-Map=$(TGT)/pil_$*.map $(PIL_SRC) \
	  $(TGT)/pil_vectors_$*.c -lm -o $@
# and one per library plant of orders 1, 3 and 4, from its host_sim design, 2 s from the start
$(TGT)/pil_vectors_plant_%.c: tools/pil/make_vectors.py $(BUILD)/ctl_replay $(BUILD)/libctl_sil.so \
                            host_sim/plants/%.toml $(wildcard host_sim/design/*.py)
	@mkdir -p $(TGT)
	$(PY) tools/pil/make_vectors.py $@ --plant $* --switching-mode discrete --start 0
# make pil PLANT=my_plant.toml (or a library name): that plant file's design only, its
# first 2 s, the vectors made again on every call (the file is yours to change)
ifeq ($(PLANT),)
PIL_RUN := $(PIL_MODES) $(addprefix plant_,$(PIL_PLANTS))
else
PIL_RUN := own
endif
$(TGT)/pil_vectors_own.c: FORCE tools/pil/make_vectors.py $(BUILD)/ctl_replay $(BUILD)/libctl_sil.so
	@mkdir -p $(TGT)
	$(PY) tools/pil/make_vectors.py $@ --plant $(PLANT) --switching-mode discrete --start 0
pil: $(addprefix $(TGT)/pil_,$(addsuffix .elf,$(PIL_RUN)))
	@set -e; $(foreach m,$(PIL_RUN),echo "== pil $(m)"; \
	  timeout 300 $(QEMU_M4) -icount shift=0 -kernel $(TGT)/pil_$(m).elf;)

# Which configuration the image holds is a dependency too: a different TARGET_PARAMS (even an
# older file) regenerates fw_config.c.
$(TGT)/fw_config.source: FORCE
	@mkdir -p $(TGT)
	@echo '$(abspath $(TARGET_PARAMS)) $(TARGET_PARAMS_UNCHECKED) $(abspath $(TARGET_XCP_SECRET))' \
	  | cmp -s - $@ || echo '$(abspath $(TARGET_PARAMS)) $(TARGET_PARAMS_UNCHECKED) \
	  $(abspath $(TARGET_XCP_SECRET))' > $@
# A missing TARGET_PARAMS is make_config's to report (wildcard: not make's "No rule").
$(TGT)/fw_config.c: $(TGT)/fw_config.source tools/target/make_config.py tools/target/cinit.py \
                    $(wildcard $(TARGET_PARAMS)) host_sim/scenarios/paper.toml \
                    host_sim/scenarios/paper_params.json $(BUILD)/libctl_sil.so
	$(PY) tools/target/make_config.py $@ $(if $(TARGET_PARAMS),--params $(TARGET_PARAMS)) \
	  $(if $(TARGET_PARAMS_UNCHECKED),--unchecked) \
	  $(if $(TARGET_XCP_SECRET),--xcp-secret-file $(TARGET_XCP_SECRET))
FORCE:
# Built -Os: the XCP slave (xcp.o, xcp_daq.o, xcp_budget.o, xcp_memory.o), which includes the
# DAQ sampling of every period, xcp_event (xcp_daq.o at -O2 takes 220 B more flash, of the
# 316 B left); seed & key and calibration (siphash.o, app_xcp.o, tuning.o); the generated
# frame packing that protocol.c calls for every frame (rbfctl_can.o); main.o (the boot and
# status loop, and control_tick, the tick's glue); clock, console, bit timing, GPIO, watchdog
# and start-up code (startup.o); the re-entry blend after a stale fault (reentry.o). Everything
# else stays at -O2: firmware/control but tuning.c and reentry.c (the law),
# protocol.c and crc8.c, app.c, lateness.c and app_bridge.c, the STM32F4 timer, CAN driver,
# frame queue and status code, and fw_config.c.
TGT_SIZE_OBJ := $(addprefix $(TGT)/obj/,xcp.o xcp_daq.o xcp_budget.o xcp_memory.o siphash.o \
                app_xcp.o tuning.o rbfctl_can.o main.o clock.o console.o bxcan_timing.o gpio.o hal_random.o \
                iwdg.o startup.o reentry.o)
$(TGT_SIZE_OBJ): TGT_OPT := -Os
# Makefile too: which objects are -Os is decided here, and a change must rebuild them.
$(TGT)/obj/%.o: %.c $(wildcard $(FW_HDR) hal/*.h hal/stm32f4/*.h) $(GEN)/rbfctl_can.h Makefile
	@mkdir -p $(TGT)/obj
	$(ARM_CC) $(TGT_CFLAGS) -I$(TGT)/gen $(TGT_OPT) -c $< -o $@
$(TGT)/obj/main.o: $(TGT)/gen/build_id.h
TGT_ID_SRC = $(sort $(filter-out $(TGT)/fw_config.c,$(TGT_SRC)) $(FW_HDR) $(wildcard hal/*.h \
             hal/stm32f4/*.h hal/stm32f4/*.ld) $(DBC)) $(TGT)/fw_config.c
$(TGT)/gen/build_id.h: $(TGT_ID_SRC)
	$(call build_id,$(TGT_ID_SRC))
$(TGT)/rbfctl.elf: $(TGT_OBJ) hal/stm32f4/stm32f405.ld
	$(ARM_CC) $(TGT_LDFLAGS) -Wl,-Map=$(TGT)/rbfctl.map $(TGT_OBJ) -lm -o $@
$(TGT)/rbfctl.bin: $(TGT)/rbfctl.elf
	arm-none-eabi-objcopy -O binary $< $@
# The image, its size against the budget, the control path's stack depth and its freedom
# from double-precision helpers (the report fails the build when a budget is broken).
target: $(TGT)/rbfctl.bin $(TGT)/rbfctl.a2l
	$(PY) tools/target/report.py --elf $(TGT)/rbfctl.elf --su-dir $(TGT)/obj \
	  --indirect SysTick_Handler=control_tick --indirect xcp_command=cal_write \
	  --indirect xcp_command=cal_page --indirect app_xcp_init=hal_random \
	  --indirect xcp_command=xcp_clock --indirect xcp_clock=hal_time_us --json $(TGT)/report.json
# The full image boots in qemu (no bxCAN there): the test checks the safe state.
target-boot: $(TGT)/rbfctl.elf
	$(PY) -m pytest -q tests/target

test-py: all
	$(PY) -m pytest -q tests/py

# HIL tests need SocketCAN: vcan0 here if this kernel has it, else an emulated kernel.
test-hil: all
	tools/with-vcan.sh $(PY) -m pytest -q --color=no -p no:cacheprovider tests/hil

# The emulated kernel's own behaviour (Ctrl-C reaching the command inside, its output), from
# this machine: only where the HIL goes through it, i.e. this kernel has no vcan0.
test-vm: all
	@if ip link show vcan0 >/dev/null 2>&1 || \
	    { ip link add dev vcan0 type vcan && ip link set up vcan0; } >/dev/null 2>&1; then \
	  echo "test-vm: skipped: this kernel has vcan0, so the HIL does not use the emulated kernel"; \
	else $(PY) -m pytest -q --color=no -p no:cacheprovider tests/vm; fi

# Real time in the emulated kernel (about 1.5% of real speed) runs the firmware at 25 Hz: the
# plant integrates in the firmware's Ts on FW_SYNC, so it is the same run, slowed down. There
# the plant asks for no SCHED_FIFO: at FIFO it delays the emulated kernel's deferred delivery
# of vcan frames, which then reach the firmware in bursts (measured: 5 of 40 controlled).
# There the 20 s lockstep run's bus log is not converted to .mf4 either: python-can's MF4
# writer takes about 50 us a frame, 6 s here and some minutes in the emulator.
# SCENARIO= and CASE= run another scenario (default: the paper's, adapt_sw), for example a
# campaign's worst run: make hil SCENARIO=out/campaign/paper/worst/run-000042.toml CASE=adapt_sw
# TRANSPORT=canshim: the same two runs over the CAN-socket stand-in (tools/with-bus, no vcan,
# no root), natively at the firmware's own rate; inside tools/with-bus that is the default.
TRANSPORT ?= $(if $(filter canshim,$(RBFCTL_TRANSPORT)),canshim,vcan)
ifeq ($(TRANSPORT),canshim)
BUS_WRAP := tools/with-bus --
else ifeq ($(TRANSPORT),vcan)
BUS_WRAP := tools/with-vcan.sh
else
BUS_WRAP = $(error TRANSPORT=$(TRANSPORT): use vcan (the default) or canshim)
endif
hil: all
	$(BUS_WRAP) sh -c 'lf=; if [ -n "$$RBFCTL_IN_VM" ]; then lf="--log-formats log,asc,blf"; fi; \
	  $(PY) -m host_sim hil $(SCENARIO) $(if $(CASE),--case $(CASE)) --mode lockstep --compare-sil --out out/hil $$lf && \
	  if [ -n "$$RBFCTL_IN_VM" ]; then rt="--rate 25 --steps 1000 --plant-no-rt"; \
	  else rt="--steps 5000"; fi; \
	  $(PY) -m host_sim hil $(SCENARIO) $(if $(CASE),--case $(CASE)) --mode realtime $$rt --compare-sil --out out/hil'


bench: all
	$(BUILD)/ctl_bench host_sim/scenarios/paper_params.json
	@if command -v valgrind >/dev/null 2>&1; then \
	  valgrind --tool=callgrind --toggle-collect=ctl_step --callgrind-out-file=$(BUILD)/callgrind.out \
	    $(BUILD)/ctl_bench --steps 20000 host_sim/scenarios/paper_params.json >/dev/null 2>&1 && \
	  $(PY) tools/callgrind_per_step.py $(BUILD)/callgrind.out 20000; \
	else echo "bench: valgrind not installed, no instruction counts"; fi
	$(PY) -m host_sim bench
	@$(MAKE) -s target | grep -E '^  (flash|static RAM|control tick)|^xcp:'
	@$(MAKE) -s pil 2>&1 | grep -E 'out of tolerance|calibration|instructions per'
	$(BUS_WRAP) $(PY) -m host_sim hil --steps 2000 --compare-sil -q --out build/bench-hil
	$(PY) -m host_sim rtbench

paper: all
	$(PY) -m host_sim paper --out out/paper

# The library's designs (PARAMS.json and scenario per plant), as tests/py expects them.
designs: all
	$(PY) -c 'from pathlib import Path; from host_sim.plant import plantfile; \
	from host_sim.sil import params as pm; from host_sim.design.designer import train, scenario_text; \
	from host_sim.support.atomic import write_text_atomic; out = Path("host_sim/plants/designs"); \
	[(pm.save(train(m).params, out / f"{m.name}_params.json"), \
	  write_text_atomic(out / f"{m.name}_scenario.toml", \
	                    scenario_text(m, f"{m.name}_params.json", out)), print(m.name)) \
	 for m in plantfile.library()]'
	$(PY) -m host_sim plants

clean:
	rm -rf build/host build/gen build/target build/fuzz build/bench-hil out

distclean: clean
	rm -rf build
