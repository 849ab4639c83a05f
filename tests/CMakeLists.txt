# Test suites (all run by `make test` through CTest). Each folder owns its CMakeLists.txt.
find_package(GTest REQUIRED)
include(GoogleTest)
# Location of the CLI binary and the source tree, for tests that drive the command line.
set(JAMFLOW_BIN $<TARGET_FILE:jamflow>)
# Per-test time limits are written for the Release build; the sanitizer build (ASan + UBSan, RelWithDebInfo)
# runs the same tests 3–5× slower, so every limit is scaled by JAMFLOW_TEST_TIME_SCALE there.
if(JAMFLOW_SANITIZE)
  set(JAMFLOW_TEST_TIME_SCALE 4)
else()
  set(JAMFLOW_TEST_TIME_SCALE 1)
endif()
function(jamflow_scaled_timeout out seconds)
  math(EXPR _t "${seconds} * ${JAMFLOW_TEST_TIME_SCALE}")
  set(${out} ${_t} PARENT_SCOPE)
endfunction()
add_subdirectory(unit)
add_subdirectory(cli)
add_subdirectory(analysis)
add_subdirectory(study)
add_subdirectory(install)
# The library's layers (src/CMakeLists.txt, ARCHITECTURE.md): no include reaches a higher layer.
add_test(NAME unit.layering COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-layers ${CMAKE_SOURCE_DIR})
set_tests_properties(unit.layering PROPERTIES LABELS unit TIMEOUT 60)
