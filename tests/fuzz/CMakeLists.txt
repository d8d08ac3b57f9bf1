# test_fuzz: replays the kept fuzz findings (tests/data/fuzz/<target>/) through the fuzzed entry points in the
# normal build, and runs vprbench on the shared corrupt files (../shared/corrupt-files).
vpr_add_test(test_fuzz SOURCES replay_test.cc corrupt_files_test.cc DEPS vpr_fuzz_entries vpr_synth)
target_compile_definitions(test_fuzz PRIVATE VPRBENCH_BIN="$<TARGET_FILE:vprbench>"
  VPRBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_fuzz vprbench)
