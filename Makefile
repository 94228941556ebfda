# The two commands of the README: `make demo` and `make test`. Both install what is missing.
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release

.PHONY: deps configure build test bench demo clean

deps:
	@missing=$$(grep -v '^#' packages.txt | while read -r p; do \
	  [ -n "$$p" ] && ! dpkg-query -W -f='$${Status}' "$$p" 2>/dev/null | grep -q 'install ok installed' && echo "$$p"; \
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

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --repeat until-pass:2

bench: build
	$(BUILD)/bench/armbench_bench

# The paper's studies through the CLI: metrics tables on stdout; CSV, JSON and figures under out/.
demo: build
	$(BUILD)/client/armbench compare --preset paper-arm3 \
	  --controllers proposed,proposed_known,song_huang --out out/paper-arm3
	$(BUILD)/client/armbench compare --preset paper-mimo2 \
	  --controllers proposed,proposed_known,song_huang --out out/paper-mimo2
	$(BUILD)/client/armbench compare --preset paper-mimo2-reversed \
	  --controllers proposed,proposed_known,song_huang --out out/paper-mimo2-reversed

clean:
	rm -rf $(BUILD)
