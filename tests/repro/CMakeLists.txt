# The reproduction program behind docs/paper-reproduction.md (also a CSV
# generator for the simulated protocol: --csv FILE).
add_executable(magcal_paper_repro paper_repro.cc)
target_link_libraries(magcal_paper_repro PRIVATE magcal::options magcal::core)
# Smoke test: a reduced-size run must succeed (the full run takes a few seconds).
add_test(NAME ${MAGCAL_TEST_PREFIX}PaperReproRunsOnAReducedProtocol
         COMMAND magcal_paper_repro --samples-per-turn 24)

# The comparison behind docs/estimators.md (every estimator, sweep summaries,
# the scenario-B angle-error scope). The full run takes a few minutes.
add_executable(magcal_estimator_comparison estimator_comparison.cc)
target_link_libraries(magcal_estimator_comparison PRIVATE magcal::options magcal::core)
add_test(NAME ${MAGCAL_TEST_PREFIX}EstimatorComparisonRunsOnAReducedProtocol
         COMMAND magcal_estimator_comparison --seeds 2 --samples-per-turn 24 --turns 1)
