# Packaging tests (Python 3, standard library only; exit 77 = skipped):
#   install.find_package   cmake --install of this build into a temporary prefix; the installed jamflow runs
#                          (and, in the portable build, loads its library copy from the prefix); the project in
#                          consumer/ finds the package (find_package(jamflow)), builds and runs against it
#   portable.dispatch      (portable build only) the loader picks the widest library copy this CPU runs (from
#                          /proc/cpuinfo); each narrower copy, forced with GLIBC_TUNABLES, runs too and its
#                          thermo.csv agrees with the widest's within the documented tolerance
set(INSTALL_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
# What the installed library reports: the level this machine loads, or "host-tuned" for the single build.
if(JAMFLOW_PORTABLE)
  set(_expect ${JAMFLOW_HOST_LEVEL})
else()
  set(_expect host-tuned)
endif()
add_test(NAME install.find_package
         COMMAND ${JAMFLOW_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_install.py ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${INSTALL_WORK} ${CMAKE_GENERATOR} ${CMAKE_CXX_COMPILER}
                 ${_expect})
jamflow_scaled_timeout(_t 120)
set_tests_properties(install.find_package PROPERTIES LABELS install TIMEOUT ${_t} SKIP_RETURN_CODE 77
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;OMP_WAIT_POLICY=PASSIVE")
if(JAMFLOW_PORTABLE)
  add_test(NAME portable.dispatch
           COMMAND ${JAMFLOW_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_dispatch.py ${JAMFLOW_BIN} ${INSTALL_WORK}
                   "${JAMFLOW_PORTABLE_LEVELS}")
  set_tests_properties(portable.dispatch PROPERTIES LABELS "install;portable" TIMEOUT ${_t} SKIP_RETURN_CODE 77
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;OMP_WAIT_POLICY=PASSIVE;PYTHONPATH=${PROJECT_SOURCE_DIR}/tests/cli")
endif()
