# Thin wrapper over CMake, keeping the Swarmulator habit:
#   make CONTROLLER=UWBSIM_controller AGENT=quadrotor BEACON=cicu ANIMATION=OFF LOG=ON
# Each flag set gets its own out-of-source build directory under build/, so
# switching flags never needs `make clean`; ninja tracks header dependencies.
CONTROLLER ?= UWBSIM_controller
AGENT      ?= quadrotor
BEACON     ?= cicu
ANIMATION  ?= OFF
LOG        ?= OFF
JOBS       ?= $(shell nproc 2>/dev/null || echo 2)
PYTHON     ?= $(shell [ -x /usr/bin/python3 ] && echo /usr/bin/python3 || echo python3)

# A flag that names no plug-in folder stops here, before any build folder is made.
plugin_names = $(sort $(notdir $(patsubst %/,%,$(dir $(wildcard src/$(1)/*/*.cpp)))))
check_plugin = $(if $(filter $(2),$(call plugin_names,$(1))),,$(error $(3)=$(2): no plug-in folder src/$(1)/$(2)/ (expected one of: $(call plugin_names,$(1)))))
$(call check_plugin,agents,$(AGENT),AGENT)
$(call check_plugin,controllers,$(CONTROLLER),CONTROLLER)
$(call check_plugin,beacons,$(BEACON),BEACON)
$(if $(filter ON OFF,$(ANIMATION)),,$(error ANIMATION=$(ANIMATION): expected ON or OFF))
$(if $(filter ON OFF,$(LOG)),,$(error LOG=$(LOG): expected ON or OFF))

FLAGS_DIR  := $(CONTROLLER)-$(AGENT)-$(BEACON)-anim$(ANIMATION)-log$(LOG)
BUILD_DIR  := build/$(FLAGS_DIR)
GENERATOR  := $(shell command -v ninja >/dev/null 2>&1 && echo Ninja || echo "Unix Makefiles")
CMAKE_FLAGS := -DCONTROLLER=$(CONTROLLER) -DAGENT=$(AGENT) -DBEACON=$(BEACON) -DANIMATION=$(ANIMATION) -DLOG=$(LOG)

FULL ?=

.PHONY: build-tests channel-fit sweep figures all build run test test-sanitize test-asan test-tsan firmware-check firmware-image firmware-stack bench deps deps-test clean help

all: build

help:
	@echo "make [CONTROLLER=..] [AGENT=..] [BEACON=simple|cu|cicu|ci|pairwise|central] [ANIMATION=ON|OFF] [LOG=ON|OFF]"
	@echo "make run        install missing packages, build, run the default scenario"
	@echo "make test       install missing packages, build and run every test"
	@echo "make test-sanitize   the tests under ASan+UBSan and under TSan"
	@echo "make firmware-check  compile the firmware for the Crazyflie's Cortex-M4F"
	@echo "make firmware-image  build the real cf2.bin against the crazyflie-firmware fixture, check its size"
	@echo "make firmware-stack  worst-case stack of our tasks and interrupt handlers in that image (margin >= 25 %)"
	@echo "make bench      engine speed benchmark (scripts/bench.sh)"
	@echo "make channel-fit     refit the UWB channel and the persistent errors to the shared data (conf/channel/util.xml, conf/errors/measured.xml, conf/errors/calibration/, docs/channel/)"

# Configured without the tests (a quicker configure; `make test` turns them on) and with the
# core in unity batches (CMakeLists.txt, UWBSIM_UNITY): what a fresh clone's `make run` builds.
$(BUILD_DIR)/build.ninja $(BUILD_DIR)/Makefile:
	cmake -S . -B $(BUILD_DIR) -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF -DUWBSIM_UNITY=ON $(CMAKE_FLAGS)

# `make`, `make run`, sweeps and figures build the two programs only; the tests
# (most of the targets) are built by `make test`.
RUN_TARGETS := swarmulator swarmulator-batch

build: $(if $(filter Ninja,$(GENERATOR)),$(BUILD_DIR)/build.ninja,$(BUILD_DIR)/Makefile)
	cmake --build $(BUILD_DIR) -j $(JOBS) --target $(RUN_TARGETS)
	ln -sfn $(BUILD_DIR)/swarmulator swarmulator

build-tests: build
	@grep -q '^BUILD_TESTING:BOOL=ON' $(BUILD_DIR)/CMakeCache.txt || cmake -S . -B $(BUILD_DIR) -DBUILD_TESTING=ON
	cmake --build $(BUILD_DIR) -j $(JOBS)

deps:
	@scripts/install_deps.sh run

deps-test:
	@scripts/install_deps.sh test

# `make run` needs the simulator only (not swarmulator-batch).
run: deps $(if $(filter Ninja,$(GENERATOR)),$(BUILD_DIR)/build.ninja,$(BUILD_DIR)/Makefile)
	cmake --build $(BUILD_DIR) -j $(JOBS) --target swarmulator
	ln -sfn $(BUILD_DIR)/swarmulator swarmulator
	./swarmulator

test: deps-test build-tests
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# Sanitizer builds of the tests (CI runs both).
test-asan:
	cmake -S . -B build/asan -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=Debug -DSANITIZE=address $(CMAKE_FLAGS)
	cmake --build build/asan -j $(JOBS)
	cd build/asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j $(JOBS) -LE no_sanitize

test-tsan:
	cmake -S . -B build/tsan -G "$(GENERATOR)" -DCMAKE_BUILD_TYPE=Debug -DSANITIZE=thread $(CMAKE_FLAGS)
	cmake --build build/tsan -j $(JOBS)
	cd build/tsan && TSAN_OPTIONS=halt_on_error=1 ctest --output-on-failure -j $(JOBS) -LE no_sanitize

test-sanitize: deps-test test-asan test-tsan

firmware-check: deps-test
	$(MAKE) -C firmware check

# The real cf2 image against ../shared/fixtures (firmware/README.md, "Building").
firmware-image: deps-test
	firmware/tools/build_image.sh

# Stack of our tasks and IRQ handlers in that image (firmware/README.md, "Stack budget").
firmware-stack: deps-test
	firmware/tools/stack_check.sh

bench: build
	scripts/bench.sh

# Batch sweeps and figures (scripts/sweep.sh, scripts/plots/).
sweep: deps-test build
	scripts/sweep/make_sweep.sh $(BUILD_DIR)

figures: deps-test build
	FULL=$(FULL) scripts/plots/make_figures.sh $(BUILD_DIR)

# UWB channel fitted to the UTIL static dataset (SPEC 3.6, docs/channel.md).
channel-fit: deps-test
	$(PYTHON) scripts/channel/fit_channel.py
	$(PYTHON) scripts/channel/fit_persistent.py

clean:
	rm -rf build swarmulator
