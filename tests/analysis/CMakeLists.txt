# Analysis tests (on-the-fly dynamics and heterogeneity module; GoogleTest, discovered by CTest).
#   jamflow_analysis_tests  correlator vs brute force, MSD of ballistic/diffusive motion, dynamics estimators,
#                           H(r) vs the O(N²) brute force, analytic fields, Lees–Edwards re-imaging, ξ, PNG,
#                           on-the-fly state round trip and tracer tracking, `jamflow analyze` on the command line.
#   CTest names "analysis.<Suite>.<Test>".
add_executable(jamflow_analysis_tests
  test_correlator.cpp
  test_hr.cpp
  test_on_the_fly.cpp
  test_analyze_cli.cpp
  test_order_parameters.cpp
  test_xi_estimators.cpp
)
target_link_libraries(jamflow_analysis_tests PRIVATE jamflow_core ZLIB::ZLIB GTest::gtest_main jamflow_warnings)
target_compile_definitions(jamflow_analysis_tests PRIVATE JAMFLOW_BIN="$<TARGET_FILE:jamflow>")
add_dependencies(jamflow_analysis_tests jamflow)
jamflow_scaled_timeout(ANALYSIS_TIMEOUT 900)  # the xi known-answer tests: ~300 s on a loaded 2-core Xeon
gtest_discover_tests(jamflow_analysis_tests TEST_PREFIX "analysis." DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS analysis TIMEOUT ${ANALYSIS_TIMEOUT}
                     ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
