# Thin front end to CMake. Every target that builds first makes sure the
# Debian packages of tools/debian-packages.txt are installed (make deps).

BUILD      ?= build
BUILD_ASAN ?= build-asan
BUILD_TSAN ?= build-tsan
JOBS       ?= $(shell nproc)
BENCH_ARGS ?=

CTEST = ctest --output-on-failure --no-tests=error

BUILD_FUZZ ?= build-fuzz
BUILD_ARM64 ?= build-arm64
FUZZ_SECONDS ?= 60

.PHONY: all deps deps-arm64 configure build test demo test-asan test-tsan test-vm fuzz bench bench-jitter \
        bench-log-jitter \
        cross-arm64 test-arm64 package-arm64 clean

all: build

deps:
	@./tools/deps.sh

# The arm64 side: the architecture in dpkg, the cross toolchain, qemu-user and the :arm64
# -dev packages (tools/debian-packages-arm64.txt; Concurrency Kit unpacked into the tree).
deps-arm64: deps
	@./tools/deps-arm64.sh $(BUILD_ARM64)/ck-arm64

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && $(CTEST) -j $(JOBS)

# The paper's experiment on the simulated robot, in real time (<= 5 min): aalr-sim, aalr-rt
# and aalr-supervisor as processes, experiments/paper-quick.lua through them, the table of
# mean speeds beside the paper's, the run folder (runs/) and its plots. --relaxed: the
# system tests' timing (servo timeout 1 s, Bus Watchdog 2.54 s, lease 2 s), since on a shared
# 2-core VM config/sim.ini's own 60 ms latched SERVO_COMM within a second.
demo: build
	$(BUILD)/bin/aalr sim experiments/paper-quick.lua --relaxed

# ASan + UBSan: every test.
test-asan: deps
	cmake -S . -B $(BUILD_ASAN) -DCMAKE_BUILD_TYPE=Debug -DAALR_SANITIZE=address,undefined
	cmake --build $(BUILD_ASAN) -j $(JOBS)
	cd $(BUILD_ASAN) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 $(CTEST) -j $(JOBS)

# TSan: the tests labelled "concurrent" (threads or processes sharing memory).
test-tsan: deps
	cmake -S . -B $(BUILD_TSAN) -DCMAKE_BUILD_TYPE=Debug -DAALR_SANITIZE=thread
	cmake --build $(BUILD_TSAN) -j $(JOBS)
	# setarch -R: without ASLR, TSan's fixed shadow layout fits even on kernels
	# whose vm.mmap_rnd_bits is above 28 (gcc 12's TSan aborts there).
	cd $(BUILD_TSAN) && TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
	  setarch $$(uname -m) -R $(CTEST) -L concurrent

# libFuzzer (clang, ASan + UBSan): each target for FUZZ_SECONDS (three targets: CI's
# FUZZ_SECONDS=60 is three minutes); a crash fails.
fuzz: deps
	CC=clang cmake -S . -B $(BUILD_FUZZ) -DCMAKE_BUILD_TYPE=Debug -DAALR_FUZZ=ON \
	  -DBUILD_TESTING=OFF -DAALR_SANITIZE=address,undefined
	cmake --build $(BUILD_FUZZ) -j $(JOBS) --target fuzz_dxl_parser fuzz_dxl_frames fuzz_dxl_emu
	mkdir -p $(BUILD_FUZZ)/corpus/parser $(BUILD_FUZZ)/corpus/frames $(BUILD_FUZZ)/corpus/emu
	$(BUILD_FUZZ)/bin/fuzz_dxl_parser -max_total_time=$(FUZZ_SECONDS) \
	  -print_final_stats=1 $(BUILD_FUZZ)/corpus/parser
	$(BUILD_FUZZ)/bin/fuzz_dxl_frames -max_total_time=$(FUZZ_SECONDS) \
	  -print_final_stats=1 $(BUILD_FUZZ)/corpus/frames
	$(BUILD_FUZZ)/bin/fuzz_dxl_emu -max_total_time=$(FUZZ_SECONDS) \
	  -print_final_stats=1 $(BUILD_FUZZ)/corpus/emu

bench: build
	$(BUILD)/bin/aalr-ringbench $(BENCH_ARGS)
	$(BUILD)/bin/aalr-dxlbench
	$(BUILD)/bin/aalr-swimbench

# The hardware paths in a qemu VM: Debian's PREEMPT_RT kernel, an emulated FTDI adapter
# (libserialport, unplug/replug), gpio-sim (libgpiod) and the RT setup. Needs root; the
# image is built from Debian packages and cached in $(BUILD)/vm (tools/vm/README.md).
test-vm: build
	./tools/vm/run.sh $(BUILD)

# Loop-timing verification: 1 kHz on CPU 1, stress-ng on both cores,
# cyclictest and aalr interleaved in 4 rounds of 10 s, PASS/FAIL on medians.
# Then the controller's own cycle (aalr-rt's, against aalr-sim, config/sim.ini's
# period, bus and timeouts as shipped) in 3 rounds beside the bare task and
# cyclictest under the same load: reported, not judged (the verdict is the first
# run's). sim.ini's servo timeout and Bus Watchdog outlast this VM's ~100 ms
# core stalls (its comments), so the rounds need no relaxed keys; the replies
# missed are in the report.
bench-jitter: build
	$(BUILD)/bin/aalr-jitter -i 1000 -a 1 -p 80 -D 10 --rounds 4 --load cpu \
	  --verify --json $(BUILD)/jitter.json --histfile $(BUILD)/jitter.hist
	$(BUILD)/bin/aalr-jitter --workload servo-sim -a 1 -p 80 -D 10 --rounds 3 --load cpu \
	  --compare-cyclictest --json $(BUILD)/jitter-servo.json

# Issue 15's benchmark: the bare RT task's wake latency (500 Hz, CPU 1) with
# aalr-supervisor logging a private aalr-rt + aalr-sim's telemetry beside it, and
# without, in alternated rounds; the noise band is the rounds without it against
# each other (bench/jitter/log_jitter.sh).
bench-log-jitter: build
	./bench/jitter/log_jitter.sh -D 10 -r 4 $(BUILD)

# The robot's computer, a Raspberry Pi 5: every program, test and benchmark cross-built
# for aarch64 (-mcpu=cortex-a76, the same -Werror), in $(BUILD_ARM64).
cross-arm64: deps-arm64
	cmake -S . -B $(BUILD_ARM64) -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake \
	  -DCMAKE_BUILD_TYPE=RelWithDebInfo
	cmake --build $(BUILD_ARM64) -j $(JOBS)

# The whole suite of that tree under qemu-user (qemu-aarch64-static -cpu cortex-a76);
# what cannot run emulated skips with its reason (README, "arm64").
test-arm64: cross-arm64
	cd $(BUILD_ARM64) && { $(CTEST) -j $(JOBS); rc=$$?; \
	  echo "Skipped under qemu-user (tests/arm64-skip.txt, tests/support/aalr_emu.h):"; \
	  grep -h '^SKIP under qemu-user' Testing/Temporary/LastTest.log | sort | uniq -c; \
	  exit $$rc; }

# The Debian package for the Pi (binaries, example configs, the udev rule and systemd
# units): $(BUILD_ARM64)/aalr_VERSION_arm64.deb, installed with `apt install ./FILE`.
package-arm64: cross-arm64
	cd $(BUILD_ARM64) && cpack -G DEB

# docs/config.md from common/conf's key table (ctest conf_reference compares the two).
.PHONY: config-reference
config-reference: build
	$(BUILD)/bin/aalr-conf-reference -o docs/config.md

clean:
	rm -rf $(BUILD) $(BUILD_ASAN) $(BUILD_TSAN) $(BUILD_FUZZ) $(BUILD_ARM64)
