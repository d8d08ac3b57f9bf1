# vprbench: the two set-up commands are `make demo` and `make test` (both install missing Debian packages
# first through `make deps`). Everything else is plain CMake in $(BUILD).
BUILD      ?= build
JOBS       ?= $(shell nproc)
CMAKE_ARGS ?=
VPRBENCH    = $(BUILD)/harness/vprbench
DEMO_OUT   ?= demo-out

# Debian 12 packages the build, the tests and the demo need (BUILD-NOTES.md); slurm-wlm and munge: the Slurm
# tests start a single-node Slurm (tests/slurm/local_slurm.sh); libopencv-dev: pictures (src/viz, synthetic
# images); chromium: the test that renders the HTML report headless; clang-14 and libclang-rt-14-dev: the
# libFuzzer targets (make fuzz, make fuzz-smoke; the normal build uses gcc).
DEB_PACKAGES = build-essential cmake pkg-config libeigen3-dev libhdf5-dev hdf5-tools libyaml-cpp-dev \
  googletest libgtest-dev libopenblas-dev libmatio-dev libcli11-dev nlohmann-json3-dev libfmt-dev \
  libfaiss-dev libflann-dev libqhull-dev zlib1g-dev gnuplot-nox \
  slurm-wlm munge libopencv-dev chromium clang-14 libclang-rt-14-dev

.PHONY: all deps configure build harness test demo tables bench sanitize fuzz-build fuzz fuzz-smoke clean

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

# The whole GoogleTest suite through ctest, then the fuzz smoke run.
test: build
	ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS)
	$(MAKE) fuzz-smoke

# libFuzzer targets (fuzz/, docs/robustness.md) in $(FUZZ_BUILD)/, built with clang-14, ASan and UBSan.
# `make fuzz` runs each target for FUZZ_SECONDS; `make fuzz-smoke` (part of `make test`) a fixed number of
# seeded (FUZZ_SEED) executions per target (fuzz/run.sh: about 15 s each), so a loaded machine tries as many
# inputs as a fast one (libFuzzer's runs are not bit-reproducible even with a seed: which inputs differs).
FUZZ_BUILD      ?= build-fuzz
FUZZ_SECONDS    ?= 300
FUZZ_SMOKE_RUNS ?= smoke
fuzz-build: deps
	cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang-14 \
	  -DCMAKE_CXX_COMPILER=clang++-14 -DVPRBENCH_FUZZ=ON -DVPRBENCH_BUILD_TESTS=OFF -DVPRBENCH_BUILD_BENCH=OFF $(CMAKE_ARGS)
	cmake --build $(FUZZ_BUILD) -j$(JOBS) --target fuzz_all

fuzz: fuzz-build
	fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

fuzz-smoke: fuzz-build
	fuzz/run.sh $(FUZZ_BUILD) 120 $(FUZZ_SMOKE_RUNS)

# The quickstart experiment (experiments/quickstart.yaml) on its Pitts30K stand-in world: results, the
# Markdown/LaTeX/CSV report and the plots in $(DEMO_OUT)/, then the HTML page (tables, plots, gallery), a
# picture of the best and of the worst query and a SuperSegment picture; their paths are printed last. A
# second `make demo` recomputes no result.
DEMO_Q = $(DEMO_OUT)/quickstart
demo: harness
	$(VPRBENCH) run experiments/quickstart.yaml --stand-in --out $(DEMO_Q)
	$(VPRBENCH) -q report experiments/quickstart.yaml --stand-in --results $(DEMO_Q) --html > /dev/null
	@ds=$$(ls $(DEMO_Q)/stand-in-worlds/pitts30k-*/pitts30k.yaml | head -1); \
	  img=$$(ls $(DEMO_Q)/stand-in-worlds/world-*/images/queries | sed -n 9p); \
	  $(VPRBENCH) -q show --segments "$$img" --dataset "$$ds" --order 0..3 --out $(DEMO_Q)/pictures > $(DEMO_Q)/pictures.txt
	@echo "demo: HTML page:            $(DEMO_Q)/report/quickstart.html"
	@for p in $(DEMO_Q)/report/gallery/*-best-2.png $(DEMO_Q)/report/gallery/*-worst-1.png; do \
	  [ -f "$$p" ] && echo "demo: query picture:        $$p"; done; true
	@echo "demo: SuperSegment picture: $$(cat $(DEMO_Q)/pictures.txt)"

# Every paper experiment whose data is under $$VPRBENCH_DATA (or DATA_ROOT=...); the others are listed as
# skipped with the files they miss.
DATA_ROOT ?= $(VPRBENCH_DATA)
tables: harness
	@ran=""; skipped=""; \
	for f in experiments/table*.yaml experiments/figure*.yaml; do \
	  if $(VPRBENCH) -q plan $$f $(if $(DATA_ROOT),--data-root $(DATA_ROOT)) --check-data > $(BUILD)/plan.txt 2>&1; then \
	    $(VPRBENCH) run $$f $(if $(DATA_ROOT),--data-root $(DATA_ROOT)) || exit 1; ran="$$ran $$f"; \
	  else \
	    echo "tables: skipping $$f: data missing:"; sed -n '/^Missing data/,$$p' $(BUILD)/plan.txt | sed 's/^/  /'; \
	    skipped="$$skipped $$f"; \
	  fi; \
	done; \
	echo "tables: ran:$${ran:- none}"; echo "tables: skipped (data missing):$${skipped:- none}"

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
	rm -rf $(BUILD) build-asan $(FUZZ_BUILD) $(DEMO_OUT)
