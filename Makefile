# The two commands of the README: `make demo` and `make test`. Both install what is missing.
# `make install` (PREFIX, /usr/local by default) and `make deb` install or package the build.
BUILD ?= build
PREFIX ?= /usr/local
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

# One clang-14 build serves the sanitizer pass and the fuzzers: every target with ASan + UBSan
# (asserts on: -O1, no NDEBUG) and libFuzzer's coverage instrumentation, the fuzz targets linked
# with libFuzzer's main. One build instead of two is what keeps CI under 30 minutes on 2 cores.
SANITIZE_BUILD ?= build-sanitize
# lld links the large instrumented test executables several times faster than ld.bfd. No debug
# information by default (CI's time): reports name functions, not lines; for lines,
# make test-sanitize SANITIZE_DEBUG=-g1.
SANITIZE_DEBUG ?= -g0
SANITIZE_FLAGS = -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 $(SANITIZE_DEBUG)" -DARMBENCH_SANITIZE=ON -DARMBENCH_FUZZ=ON \
  -DCMAKE_EXE_LINKER_FLAGS=-fuse-ld=lld
# Every sanitizer report fails its test: ASan reports and leaks abort, UBSan halts with a stack.
SANITIZE_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1:$(ASAN_OPTIONS) \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:$(UBSAN_OPTIONS) \
  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitize/lsan.supp:print_suppressions=0:$(LSAN_OPTIONS)

FUZZ_SECONDS ?= 60
FUZZ_TARGETS = request scenario_file expression urdf

.PHONY: deps configure build test sanitize-build test-sanitize fuzz bench demo install deb clean

# deps: the packages of packages.txt's groups DEPS_GROUPS that are not installed yet.
DEPS_GROUPS ?= run build
deps:
	@missing=$$(awk -v groups=" $(DEPS_GROUPS) " \
	  '/^\[.*\]$$/ { group = substr($$0, 2, length($$0) - 2); next } \
	   /^#/ || NF == 0 { next } \
	   index(groups, " " group " ") { print $$1 }' packages.txt | while read -r p; do \
	  ! dpkg-query -W -f='$${Status}' "$$p" 2>/dev/null | grep -q 'install ok installed' && echo "$$p"; \
	done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  SUDO=$$( [ "$$(id -u)" -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing; \
	fi

configure: deps
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: DEPS_GROUPS = run build test
test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

sanitize-build test-sanitize fuzz: DEPS_GROUPS = run build test dev
sanitize-build: deps
	cmake -S . -B $(SANITIZE_BUILD) $(SANITIZE_FLAGS)
	cmake --build $(SANITIZE_BUILD) -j $(JOBS)

# Every test again under ASan + UBSan, in build-sanitize/. Not repeated here: the ctests
# labelled paper, the paper's claims over their whole 5–20 s horizons (the sim paper tests
# PaperArm3.*, PaperMimo2.*, and bench/paper.yaml, bench/urdf.yaml through the CLI): millions of
# steps each, about 5 minutes of CI under ASan. The same presets, laws, faults and recording run
# under ASan over shorter horizons in the sim, server and CLI tests (divergence tails, Compare,
# the CLI's runs, the URDF arm tests); make test runs the paper tests whole.
test-sanitize: sanitize-build
	cd $(SANITIZE_BUILD) && $(SANITIZE_ENV) ctest --output-on-failure -j $(JOBS) -LE paper

# The libFuzzer targets (tests/fuzz/) of the same build, each run for FUZZ_SECONDS on its
# committed corpus (tests/fuzz/corpus/<target>/; what it finds new goes to
# build-sanitize/corpus/). A crash, a UB or ASan report, a hang (> 10 s) or > 2 GB fails,
# leaving the input in build-sanitize/artifacts/<target>/: add it to the corpus and a
# regression test.
fuzz: sanitize-build
	@for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(SANITIZE_BUILD)/corpus/$$t $(SANITIZE_BUILD)/artifacts/$$t; \
	  echo "fuzzing $$t for $(FUZZ_SECONDS) s"; \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  $(SANITIZE_BUILD)/tests/fuzz/armbench_$${t}_fuzzer -max_total_time=$(FUZZ_SECONDS) -timeout=10 \
	    -rss_limit_mb=2048 -print_final_stats=1 -dict=tests/fuzz/$$t.dict \
	    -artifact_prefix=$(SANITIZE_BUILD)/artifacts/$$t/ $(SANITIZE_BUILD)/corpus/$$t tests/fuzz/corpus/$$t \
	    || { echo "fuzz target $$t failed: its input is in $(SANITIZE_BUILD)/artifacts/$$t/"; exit 1; }; \
	done

bench: build
	$(BUILD)/bench/armbench_bench

# The paper's studies through the CLI: metrics tables on stdout; CSV, JSON and figures under out/;
# the runs and their samples in the CLI's store, for `armbench dashboard`.
demo: build
	$(BUILD)/client/armbench --store-samples compare --preset paper-arm3 \
	  --controllers proposed,proposed_known,song_huang --out out/paper-arm3
	$(BUILD)/client/armbench --store-samples compare --preset paper-mimo2 \
	  --controllers proposed,proposed_known,song_huang --out out/paper-mimo2
	$(BUILD)/client/armbench --store-samples compare --preset paper-mimo2-reversed \
	  --controllers proposed,proposed_known,song_huang --out out/paper-mimo2-reversed

# The binaries, models, Python module, headers, libraries and CMake package under PREFIX
# (docs/operations.md, "Installing"); through sudo when PREFIX (or, while it does not exist, the
# directory that would hold it) is not writable.
install: build
	@dir="$(PREFIX)"; while [ ! -e "$$dir" ]; do dir=$$(dirname "$$dir"); done; \
	SUDO=$$( [ "$$(id -u)" -eq 0 ] || [ -w "$$dir" ] || echo sudo ); \
	echo "$$SUDO cmake --install $(BUILD) --prefix $(PREFIX)"; \
	$$SUDO cmake --install $(BUILD) --prefix $(PREFIX)

# The Debian package (CPack): $(BUILD)/armbench_<version>-1_<arch>.deb.
deb: build
	cd $(BUILD) && cpack -G DEB

clean:
	rm -rf $(BUILD) $(SANITIZE_BUILD)
