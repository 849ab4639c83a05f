# Study module tests (GoogleTest, discovered by CTest as "study.<Suite>.<Test>"; the whole suite takes well under
# 90 s on 2 cores):
#   test_fit.cpp           power-law fits (weighted/unweighted, window error), JSON reader
#   test_collapse.cpp      C_V / H scale collapses and the finite-size-scaling collapse on synthetic data
#   test_study_config.cpp  study TOML parsing and its error messages
#   test_analysis.cpp      analyseStudy on a synthetic study directory (known exponents end to end)
#   test_scheduler.cpp     --jobs auto: the thread model, CorePool, the makespan simulation
#   test_study_e2e.cpp     the CLI on a tiny study (N = 500, two rates): run, SIGINT, --resume → identical
#                          summary.csv; --dry-run; refusal to overwrite; figures when matplotlib is present
add_executable(jamflow_study_tests
  test_fit.cpp
  test_collapse.cpp
  test_study_config.cpp
  test_analysis.cpp
  test_study_e2e.cpp
  test_scheduler.cpp
)
target_link_libraries(jamflow_study_tests PRIVATE jamflow_core GTest::gtest_main jamflow_warnings)
target_compile_definitions(jamflow_study_tests PRIVATE
  JAMFLOW_BIN_PATH="$<TARGET_FILE:jamflow>"
  JAMFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(jamflow_study_tests jamflow)
jamflow_scaled_timeout(STUDY_TIMEOUT 120)
gtest_discover_tests(jamflow_study_tests TEST_PREFIX "study." DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS study TIMEOUT ${STUDY_TIMEOUT}
                     ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
