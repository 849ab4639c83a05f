# Test suites (all run by `make test` through CTest). Each folder owns its CMakeLists.txt.
find_package(GTest REQUIRED)
include(GoogleTest)
# Location of the CLI binary and the source tree, for tests that drive the command line.
set(JAMFLOW_BIN $<TARGET_FILE:jamflow>)
add_subdirectory(unit)
add_subdirectory(cli)
add_subdirectory(analysis)
add_subdirectory(study)
