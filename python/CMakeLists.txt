# The Python package's compiled part, jamflow._jamflow (pybind11 over the library's level-independent interface:
# simulation.hpp and the analysis functions). Compiled like the CLI: for the baseline level, linked to the
# baseline library, whose copy the loader picks (cmake/JamflowIsa.cmake). The module and the library copies are
# laid out under BUILD/python/jamflow/ (the module's run path is $ORIGIN/lib), which python/setup.py copies into
# the package; `pip install --no-build-isolation ./python` builds that layout itself when not given a build.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
set(JAMFLOW_PY_DIR ${CMAKE_BINARY_DIR}/python/jamflow)
pybind11_add_module(jamflow_python MODULE NO_EXTRAS src/module.cpp ${CMAKE_BINARY_DIR}/app/git_commit.cpp)
set_source_files_properties(${CMAKE_BINARY_DIR}/app/git_commit.cpp PROPERTIES GENERATED TRUE)
add_dependencies(jamflow_python jamflow_git_commit)
target_include_directories(jamflow_python PRIVATE ${PROJECT_SOURCE_DIR}/app)
target_link_libraries(jamflow_python PRIVATE jamflow_cli_core jamflow_warnings)
set_target_properties(jamflow_python PROPERTIES OUTPUT_NAME _jamflow LIBRARY_OUTPUT_DIRECTORY ${JAMFLOW_PY_DIR}
                      BUILD_RPATH "$ORIGIN/lib" INSTALL_RPATH "$ORIGIN/lib")
if(JAMFLOW_PORTABLE)
  # Every copy of the library beside the module, in the loader's layout (lib/, lib/glibc-hwcaps/<level>/).
  foreach(t IN LISTS JAMFLOW_VARIANT_TARGETS)
    get_target_property(level ${t} JAMFLOW_LEVEL)
    if(t STREQUAL JAMFLOW_BASELINE_TARGET)
      set(dest ${JAMFLOW_PY_DIR}/lib)
    else()
      set(dest ${JAMFLOW_PY_DIR}/lib/glibc-hwcaps/${level})
    endif()
    add_custom_command(TARGET jamflow_python POST_BUILD
      COMMAND ${CMAKE_COMMAND} -E make_directory ${dest}
      COMMAND ${CMAKE_COMMAND} -E copy_if_different $<TARGET_FILE:${t}> ${dest}/$<TARGET_SONAME_FILE_NAME:${t}>
      VERBATIM)
  endforeach()
endif()

if(JAMFLOW_TESTS)
  # make test installs the package as a user would (pip, offline, no build isolation, from this build tree) into
  # BUILD/python-site, then runs its pytest suite against the CLI of the same build.
  set(JAMFLOW_PY_SITE ${CMAKE_BINARY_DIR}/python-site)
  add_test(NAME python.install
           COMMAND ${CMAKE_COMMAND} -E env JAMFLOW_CMAKE_BUILD_DIR=${CMAKE_BINARY_DIR} PIP_NO_INDEX=1
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/install-package ${Python3_EXECUTABLE}
                   ${CMAKE_CURRENT_SOURCE_DIR} ${JAMFLOW_PY_SITE})
  set_tests_properties(python.install PROPERTIES FIXTURES_SETUP jamflow_python_package LABELS python TIMEOUT 300)
  add_test(NAME python.pytest
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${JAMFLOW_PY_SITE} JAMFLOW_BIN=$<TARGET_FILE:jamflow>
                   PYTHONDONTWRITEBYTECODE=1
                   ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES FIXTURES_REQUIRED jamflow_python_package LABELS python TIMEOUT 600)
endif()
