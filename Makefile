# urtrace — the two commands a new user needs: `make test` and `make demo`.
# Both install what is missing (Debian 12, apt-get as root or through sudo), configure, build with
# both cores and run.

BUILD      ?= build
BUILD_SAN  ?= build-sanitize
JOBS       ?= 2
CMAKE_ARGS ?=

# Debian 12 packages the build and the tests need (see README "Dependencies").
PACKAGES := cmake make g++ libeigen3-dev libmujoco-dev libqhull-dev libtomlplusplus-dev \
            nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev \
            libpagmo-dev libompl-dev libboost-filesystem-dev libboost-system-dev chromium \
            python3-yaml python3-numpy python3-genpy python3-trajectory-msgs python3-rosbag \
            librosbag-storage-dev libtrajectory-msgs-dev pluginlib-dev libclass-loader-dev \
            librcpputils-dev libament-index-cpp-dev libopenmpi-dev openmpi-bin \
            pybind11-dev python3-dev python3-scipy python3-pytest
# Node.js and npm (the report's JavaScript in package.json, the export's MCAP client test in
# tools/export-check): Debian's nodejs and npm, unless a node with its own npm is installed already
# (NodeSource's nodejs provides npm and conflicts with Debian's)
NODE_PACKAGES := $(shell command -v npm >/dev/null 2>&1 || echo nodejs npm)

SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: deps configure build test test-release test-sanitize demo bench bench-tuners fuzz format clean

deps:
	@missing=$$(for p in $(PACKAGES) $(NODE_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null \
	    | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing: $$missing"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y --no-install-recommends $$missing; \
	fi
	@# plotly, three, esbuild and playwright-core, exactly as package-lock.json pins them
	@if [ ! -f node_modules/.package-lock.json ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then \
	  npm ci --no-audit --no-fund; \
	fi
	@[ -d tools/export-check/node_modules/@mcap/core ] || \
	  npm ci --prefix tools/export-check --no-audit --no-fund

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_ARGS)

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j$(JOBS)

test-release: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# The sanitizer build is optimised (-O1, line tables only; the tests' and the CLI's own code -O0):
# Eigen and MuJoCo at -O0 under AddressSanitizer run the suite about 4x slower (13 min against
# 3.3 on this 2-core machine), which costs more than -O1's longer compile. It leaves out the
# Python and browser clients (labels clients, browser: other languages), `paper --quick` end to
# end (label study: 135 s sanitized; tests/paper/ runs the same code at tiny budgets) and three long
# cases, so that `make test` stays within CI's 30 minutes: the tuned and the
# tracked contour plans (30-40 s; the contour field and the arm's clearance along a tool path run
# sanitized in ContourField's and WholeArm's tests) and Ctrl-C during a full tuning (32 s; resume
# runs sanitized in CliTune's other tests); the examples are not built, nor the core-only package
# test (label package: it builds its own unoptimised, uninstrumented core from a copy of the
# sources, so it checks nothing the sanitizers add), nor tune --mpi under mpirun (label mpi:
# OpenMPI's own libraries are not instrumented: the sanitizer build is configured without MPI,
# -DURTRACE_MPI=OFF, and checks that build's refusal of --mpi instead, test cli_no_mpi), nor the
# Python module (label python: the interpreter is not instrumented; the module is built with
# -DURTRACE_PYTHON=OFF). The release run keeps them all.
SANITIZE_FLAGS ?= -O1 -g1
SANITIZE_SKIP  ?= CliPlan.TheTunedContourField|CliPlan.TheTrackedArmKeeps|CliTune.CtrlCCheckpoints

test-sanitize: deps
	cmake -S . -B $(BUILD_SAN) -DCMAKE_BUILD_TYPE=Debug -DURTRACE_SANITIZE=ON -DURTRACE_BENCH=OFF \
	  -DURTRACE_EXAMPLES=OFF -DURTRACE_PYTHON=OFF -DURTRACE_MPI=OFF \
	  "-DCMAKE_CXX_FLAGS_DEBUG=$(SANITIZE_FLAGS)"
	cmake --build $(BUILD_SAN) -j$(JOBS)
	cd $(BUILD_SAN) && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ctest --output-on-failure -j$(JOBS) -LE 'clients|browser|study|package|mpi|python' $(if $(SANITIZE_SKIP),-E '$(SANITIZE_SKIP)')

# one build at a time, even under make -j
test:
	$(MAKE) test-release
	$(MAKE) test-sanitize

demo: build
	$(BUILD)/apps/urtrace paper --seeds 3 --resume --out demo-out

bench: build
	$(BUILD)/bench/urtrace_bench --benchmark_filter='-WholeArmRandomScenes' \
	  --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
	$(BUILD)/bench/urtrace_bench --benchmark_filter='WholeArmRandomScenes'

# docs/tuning.md's tuner comparison: every tuner at the paper's budget on both paper contours, 5 seeds,
# time to the paper DE's median result (about 20 minutes on a quiet 2-core machine)
bench-tuners: build
	$(BUILD)/bench/urtrace_time_to_target --csv $(BUILD)/time_to_target.csv

# the scenario fuzzer at length (ctest runs 150 of its cases): 3000 cases, about 10 minutes;
# FUZZ_SEED picks another set. Findings are listed and their scenarios kept in build/fuzz-findings/
FUZZ_CASES ?= 3000
FUZZ_SEED  ?= 2
fuzz: build
	$(BUILD)/tests/urtrace_fuzz $(BUILD)/apps/urtrace --cases $(FUZZ_CASES) --seed $(FUZZ_SEED) \
	  --time-limit-s 60 --memory-mb 1536 --findings $(BUILD)/fuzz-findings

format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')

clean:
	rm -rf $(BUILD) $(BUILD_SAN)
