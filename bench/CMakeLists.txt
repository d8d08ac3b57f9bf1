# Benchmarks: independent executables, not tests (they print measured figures and ratios; nothing asserts on time).

# (a) exact flat L2 search vs the machine's sgemm rate and vs faiss IndexFlatL2.
add_executable(bench_search search_bench.cc)
target_link_libraries(bench_search PRIVATE vpr_search CLI11::CLI11)

# (b) PCA fit at the paper's scale on synthetic data with a known spectrum (randomized vs exact solver).
add_executable(bench_pca_fit pca_fit_bench.cc)
target_link_libraries(bench_pca_fit PRIVATE vpr_aggregate CLI11::CLI11)

# (b) per-image SuperSegment VLAD + PCA on the Pitts30K-shaped synthetic preset vs the sgemm lower bound.
add_executable(bench_aggregate aggregate_bench.cc)
target_link_libraries(bench_aggregate PRIVATE vpr_describe vpr_synth CLI11::CLI11)

# Per-image cost of each aggregation of issue 6 (hard / soft VLAD, SAP, sap-mask, GAP, GeM) vs its GEMM bound.
add_executable(bench_aggregate_variants aggregate_variants_bench.cc)
target_link_libraries(bench_aggregate_variants PRIVATE vpr_aggregate CLI11::CLI11)

# Issue 8: every stage of a Pitts30K cell vs its bound, and the projected cell time (README "Scale").
add_executable(bench_scale scale_bench.cc)
target_link_libraries(bench_scale PRIVATE vpr_describe vpr_synth vpr_search vpr_rank vpr_experiment CLI11::CLI11)
