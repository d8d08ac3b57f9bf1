#!/bin/bash
# fuzz/run.sh BUILD_FUZZ SECONDS [RUNS]: runs every libFuzzer target of BUILD_FUZZ (configured with
# -DVPRBENCH_FUZZ=ON) for SECONDS each, seeded with FUZZ_SEED (default 1), at most RUNS executions each
# (-1 = no cap), on a fresh corpus made from the seeds (tests/data, datasets/, experiments/ and
# fuzz_make_seeds). RUNS=smoke: a fixed number of executions per target, sized to take about 15 s each on a
# 2-core machine, so that the smoke run of `make test` tries as many inputs on a loaded machine as on a fast one
# (a time cap made it try far fewer under load); SECONDS is then only a safety cap. Which inputs still varies
# from run to run: libFuzzer is not bit-reproducible even with a fixed seed. A finding (crash, sanitizer report, leak, timeout, out-of-memory) fails the run; the target
# and the input file are named. Prints one line per target: executions, corpus size, findings.
# FUZZ_TARGETS="pickle npy" limits the targets; FUZZ_KEEP=1 keeps the work folder.
set -u
build=$(cd "$1" && pwd); seconds=$2; runs=${3:--1}
src=$(cd "$(dirname "$0")/.." && pwd)
seed=${FUZZ_SEED:-1}
targets=${FUZZ_TARGETS:-"pickle npy zip_torch sklearn_pca mat hdf5 dataset_yaml run_yaml experiment_yaml"}
work=$build/fuzz-work
findings=$build/fuzz-findings
rm -rf "$work" "$findings"; mkdir -p "$work/seeds" "$findings"

# Seeds: files a program makes, plus the project's own test data.
"$build/fuzz/fuzz_make_seeds" "$work/seeds" || { echo "fuzz: fuzz_make_seeds failed"; exit 1; }
add() { local t=$1; shift; mkdir -p "$work/seeds/$t"; for f in "$@"; do [ -f "$f" ] && cp "$f" "$work/seeds/$t/"; done; }
add pickle "$src"/tests/data/io/*.pkl
add npy "$src"/tests/data/io/*.npy
add zip_torch "$src"/tests/data/io/*.npz
add sklearn_pca "$src"/tests/data/io/pca_*.pkl
add mat "$src"/tests/data/datasets/*.mat
add dataset_yaml "$src"/datasets/*.yaml
add experiment_yaml "$src"/experiments/*.yaml
add run_yaml "$src"/experiments/demo.yaml "$src"/experiments/variants_small.yaml
for t in $targets; do [ -d "$src/tests/data/fuzz/$t" ] && add "$t" "$src/tests/data/fuzz/$t"/*; done

# libhdf5 leaks on its own error paths and asks for absurd allocations before failing (see
# ../shared/corrupt-files/README.md); matio and yaml-cpp are not ours either.
export ASAN_OPTIONS="allocator_may_return_null=1:detect_leaks=1:abort_on_error=0:${ASAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$src/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export VPRBENCH_H5_CHECK_TIMEOUT=${VPRBENCH_H5_CHECK_TIMEOUT:-10}
export XDG_CACHE_HOME=$work/cache

failed=""
printf '%-16s %12s %8s  %s\n' target executions corpus result
for t in $targets; do
  corpus=$work/corpus/$t; mkdir -p "$corpus" "$findings/$t"
  log=$work/$t.log
  n=$runs
  if [ "$runs" = smoke ]; then
    case $t in mat) n=5000 ;; hdf5) n=60 ;; dataset_yaml) n=15000 ;; run_yaml) n=12000 ;; experiment_yaml) n=8000 ;;
      *) n=100000 ;; esac
  fi
  "$build/fuzz/fuzz_$t" -seed="$seed" -max_total_time="$seconds" -runs="$n" -timeout=30 -rss_limit_mb=3072 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$findings/$t/" "$corpus" "$work/seeds/$t" > "$log" 2>&1
  rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  size=$(ls "$corpus" | wc -l)
  if [ $rc -ne 0 ]; then
    input=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
    printf '%-16s %12s %8s  FINDING (exit %d): %s\n' "$t" "${execs:-?}" "$size" "$rc" "${input:-no input written}"
    grep -m1 -E "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|unnamed error" "$log" | sed 's/^/    /'
    echo "    log: $log; replay: $build/fuzz/fuzz_$t ${input:-}"
    failed="$failed $t"
  else
    printf '%-16s %12s %8s  ok\n' "$t" "${execs:-?}" "$size"
  fi
done
[ "${FUZZ_KEEP:-0}" = 1 ] || rm -rf "$work/corpus" "$work/seeds"
if [ -n "$failed" ]; then echo "fuzz: findings in:$failed (inputs under $findings/)"; exit 1; fi
echo "fuzz: no findings"
