# One library per concept; data flows one way (util -> io -> segments/aggregate/search/rank/eval ->
# datasets/synth -> describe -> experiment -> report/harness). synth writes the original cache layout through io.
add_subdirectory(util)
add_subdirectory(io)
add_subdirectory(segments)
add_subdirectory(aggregate)
add_subdirectory(search)
add_subdirectory(rank)
add_subdirectory(eval)
add_subdirectory(datasets)
add_subdirectory(synth)
add_subdirectory(describe)
add_subdirectory(experiment)
add_subdirectory(report)
