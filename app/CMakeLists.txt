add_executable(jamflow main.cpp cmd_run.cpp cmd_analyze.cpp cmd_study.cpp cmd_export.cpp)
target_include_directories(jamflow PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(jamflow PRIVATE jamflow_cli_core CLI11::CLI11 jamflow_warnings)
set_target_properties(jamflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# The commit for --version, written at every build but changed only when the commit or the dirty state
# changes (cmake/GitCommit.cmake), so only that file is recompiled then.
set(JAMFLOW_COMMIT_CPP ${CMAKE_CURRENT_BINARY_DIR}/git_commit.cpp)
add_custom_target(jamflow_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${JAMFLOW_COMMIT_CPP}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/GitCommit.cmake
  BYPRODUCTS ${JAMFLOW_COMMIT_CPP} VERBATIM)
target_sources(jamflow PRIVATE ${JAMFLOW_COMMIT_CPP})
add_dependencies(jamflow jamflow_git_commit)
if(JAMFLOW_PORTABLE)
  # Installed: the library directory relative to the binary's ($ORIGIN/../lib).
  file(RELATIVE_PATH _libdir /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
  set_target_properties(jamflow PROPERTIES INSTALL_RPATH "$ORIGIN/${_libdir}")
endif()
if(JAMFLOW_HAVE_MPI)
  # mpirun -np R jamflow run …: one state point over R ranks (docs/parallel.md).
  target_link_libraries(jamflow PRIVATE jamflow_mpi_cli)
  target_compile_definitions(jamflow PRIVATE JAMFLOW_HAVE_MPI=1)
endif()
