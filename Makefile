# vprbench: the two set-up commands are `make demo` and `make test` (both install missing Debian packages
# first through `make deps`). Everything else is plain CMake in $(BUILD).
BUILD      ?= build
JOBS       ?= $(shell nproc)
CMAKE_ARGS ?=
VPRBENCH    = $(BUILD)/harness/vprbench
DEMO_OUT   ?= demo-out

# Debian 12 packages the build, the tests and the demo need (BUILD-NOTES.md); slurm-wlm and munge: the Slurm
# tests start a single-node Slurm (tests/slurm/local_slurm.sh).
DEB_PACKAGES = build-essential cmake pkg-config libeigen3-dev libhdf5-dev hdf5-tools libyaml-cpp-dev \
  googletest libgtest-dev libopenblas-dev libmatio-dev libcli11-dev nlohmann-json3-dev libfmt-dev \
  libfaiss-dev libflann-dev libqhull-dev zlib1g-dev gnuplot-nox \
  slurm-wlm munge

.PHONY: all deps configure build harness test demo bench sanitize clean

all: build

deps:
	@missing=""; for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -z "$$missing" ]; then echo "deps: all Debian packages present"; exit 0; fi; \
	echo "deps: missing Debian packages:$$missing"; \
	if [ "$$(id -u)" = "0" ]; then \
	  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $$missing; \
	else \
	  echo "deps: run as root:  apt-get update && apt-get install -y$$missing"; exit 1; \
	fi

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_ARGS)

build: configure
	cmake --build $(BUILD) -j$(JOBS)

# Only the vprbench program (what `make demo` needs).
harness: configure
	cmake --build $(BUILD) -j$(JOBS) --target vprbench

# The whole GoogleTest suite through ctest.
test: build
	ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS)

# Synthesise a small dataset in the original SegVLAD layout, run the demo experiment on it, print the
# Recall@K table and write the plots.
demo: harness
	$(VPRBENCH) synth --preset tiny --out $(DEMO_OUT)/data
	$(VPRBENCH) run experiments/demo.yaml --data-root $(DEMO_OUT)/data --out $(DEMO_OUT)/results
	$(VPRBENCH) report $(DEMO_OUT)/results --out $(DEMO_OUT)/report --plot both

# Benchmarks (not tests): ratios measured in one run, see README.md.
bench: build
	$(BUILD)/bench/bench_search
	$(BUILD)/bench/bench_aggregate

# AddressSanitizer + UBSan build and test run in build-asan/.
sanitize: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVPRBENCH_SANITIZE=ON $(CMAKE_ARGS)
	cmake --build build-asan -j$(JOBS)
	ctest --test-dir build-asan --output-on-failure -j$(JOBS)

clean:
	rm -rf $(BUILD) build-asan $(DEMO_OUT)
