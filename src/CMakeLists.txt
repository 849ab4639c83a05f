# The library in layers (ARCHITECTURE.md), each a target that links only the layers below it, so that an
# include that reaches upwards fails to link:
#   jamflow_base      config (toml++ private), files (zlib CRC-32 private), the binary serialiser, number
#                     formatting, statistics, minimisers, thread model
#   jamflow_engine    particles, box, contact law, neighbour list, forces, System, thermo observables, build info
#   jamflow_io        checkpoint, H5MD trajectory (HDF5 private), interchange: GSD / LAMMPS / XYZ export and
#                     import (gsd_file: the GSD file layer; toml++ private, for the keys a config file states)
#   jamflow_analysis  analysis/: correlators, H(r), S_m(k), order parameters, pictures (zlib private), analyze
#   jamflow_driver    run.cpp: one run (the step loop and its outputs); run_schedule: its measured steps and
#                     thermo rows; simulation: the same step loop in-process, without a directory (Python)
#   jamflow_study     study/: many runs, their analysis and fits
# jamflow_core is all of them, for the tests and the benchmarks; jamflow_cli_core what the CLI links.
# The portable build (JAMFLOW_PORTABLE, cmake/JamflowIsa.cmake) makes the layers once per x86-64 level V as
# object libraries jamflow_<layer>_V and joins each set into the shared library jamflow_V (libjamflow.so.0, the
# baseline in lib/, the others in lib/glibc-hwcaps/<level>/); the single build makes them once, static.
file(GLOB JAMFLOW_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/jamflow/analysis/*.cpp)
file(GLOB JAMFLOW_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/jamflow/study/*.cpp)
set(JAMFLOW_LAYERS base engine io analysis driver study)
set(JAMFLOW_LAYERS ${JAMFLOW_LAYERS} PARENT_SCOPE)  # for cmake/JamflowInstall.cmake
# The project version and whether this build is a portable one (build_info.cpp reports both).
set(_build_info_defs JAMFLOW_VERSION="${PROJECT_VERSION}")
if(JAMFLOW_PORTABLE)
  list(APPEND _build_info_defs JAMFLOW_PORTABLE_BUILD=1)
endif()
set_source_files_properties(jamflow/build_info.cpp PROPERTIES COMPILE_DEFINITIONS "${_build_info_defs}")

# The layers, suffix V ("" for the single build), KIND STATIC or OBJECT.
macro(jamflow_add_layers V KIND)
add_library(jamflow_base${V} ${KIND}
  jamflow/config.cpp
  jamflow/files.cpp
  jamflow/format.cpp
  jamflow/statistics.cpp
  jamflow/optimize.cpp
  jamflow/thread_model.cpp
  jamflow/thread_probe.cpp
)
target_include_directories(jamflow_base${V} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(jamflow_base${V} PUBLIC fmt::fmt PRIVATE PkgConfig::TOMLPP ZLIB::ZLIB $<BUILD_INTERFACE:jamflow_warnings>)

add_library(jamflow_engine${V} ${KIND}
  jamflow/particles.cpp
  jamflow/neighbor_list.cpp
  jamflow/decomposition.cpp
  jamflow/forces.cpp
  jamflow/work_split.cpp
  jamflow/system.cpp
  jamflow/observables.cpp
  jamflow/build_info.cpp
)
target_link_libraries(jamflow_engine${V} PUBLIC jamflow_base${V} OpenMP::OpenMP_CXX PRIVATE $<BUILD_INTERFACE:jamflow_warnings>)

add_library(jamflow_io${V} ${KIND}
  jamflow/checkpoint.cpp
  jamflow/trajectory.cpp
  jamflow/gsd_file.cpp
  jamflow/interchange.cpp
)
target_include_directories(jamflow_io${V} SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(jamflow_io${V} PUBLIC jamflow_engine${V} PRIVATE ${HDF5_C_LIBRARIES} PkgConfig::TOMLPP $<BUILD_INTERFACE:jamflow_warnings>)

add_library(jamflow_analysis${V} ${KIND} ${JAMFLOW_ANALYSIS_SOURCES})
target_link_libraries(jamflow_analysis${V} PUBLIC jamflow_io${V} PRIVATE ZLIB::ZLIB $<BUILD_INTERFACE:jamflow_warnings>)

add_library(jamflow_driver${V} ${KIND} jamflow/run.cpp jamflow/run_schedule.cpp jamflow/simulation.cpp)
target_link_libraries(jamflow_driver${V} PUBLIC jamflow_analysis${V} PRIVATE $<BUILD_INTERFACE:jamflow_warnings>)

add_library(jamflow_study${V} ${KIND} ${JAMFLOW_STUDY_SOURCES})
target_link_libraries(jamflow_study${V} PUBLIC jamflow_driver${V} PRIVATE PkgConfig::TOMLPP $<BUILD_INTERFACE:jamflow_warnings>)
endmacro()

add_library(jamflow_core INTERFACE)
add_library(jamflow_cli_core INTERFACE)
if(NOT JAMFLOW_PORTABLE)
  jamflow_add_layers("" STATIC)
  target_link_libraries(jamflow_core INTERFACE jamflow_study)
  # Code built against the installed static library must see the same lane width (simd.hpp).
  separate_arguments(_arch UNIX_COMMAND "${JAMFLOW_ARCH_FLAGS}")
  target_compile_options(jamflow_core INTERFACE $<INSTALL_INTERFACE:${_arch}>)
  if(JAMFLOW_SANITIZE)  # an installed sanitizer build needs the sanitizer runtimes in what links it
    target_link_options(jamflow_core INTERFACE $<INSTALL_INTERFACE:-fsanitize=address,undefined>)
  endif()
  target_link_libraries(jamflow_cli_core INTERFACE jamflow_core)
else()
  foreach(level IN LISTS JAMFLOW_PORTABLE_LEVELS)
    string(REGEX REPLACE "^x86-64-?" "" v "${level}")
    if(v STREQUAL "")
      set(v v1)
    endif()
    jamflow_add_layers(_${v} OBJECT)
    set(layer_targets "")
    foreach(layer IN LISTS JAMFLOW_LAYERS)
      # -fno-semantic-interposition: calls inside the library may be inlined as in the static build.
      target_compile_options(jamflow_${layer}_${v} PRIVATE -march=${level} -fno-semantic-interposition)
      set_target_properties(jamflow_${layer}_${v} PROPERTIES POSITION_INDEPENDENT_CODE ON)
      list(APPEND layer_targets jamflow_${layer}_${v})
    endforeach()
    add_library(jamflow_${v} SHARED)
    target_link_libraries(jamflow_${v} PRIVATE ${layer_targets} PUBLIC fmt::fmt OpenMP::OpenMP_CXX)
    target_include_directories(jamflow_${v} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    if(level STREQUAL JAMFLOW_BASELINE_LEVEL)
      set(dir ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR})
    else()
      set(dir ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/glibc-hwcaps/${level})
    endif()
    # One soname for every copy; the library binds its own functions (the CLI, compiled for the baseline,
    # defines some of the same inline and template functions).
    set_target_properties(jamflow_${v} PROPERTIES OUTPUT_NAME jamflow VERSION ${PROJECT_VERSION}
                          SOVERSION ${PROJECT_VERSION_MAJOR} LIBRARY_OUTPUT_DIRECTORY ${dir}
                          JAMFLOW_LEVEL ${level})
    target_link_options(jamflow_${v} PRIVATE -Wl,-Bsymbolic-functions -Wl,--no-undefined)
    list(APPEND JAMFLOW_VARIANT_TARGETS jamflow_${v})
    if(level STREQUAL JAMFLOW_BASELINE_LEVEL)
      set(JAMFLOW_BASELINE_TARGET jamflow_${v})
    endif()
    if(level STREQUAL JAMFLOW_HOST_LEVEL)
      set(JAMFLOW_HOST_TARGET jamflow_${v})
    endif()
  endforeach()
  set(JAMFLOW_VARIANT_TARGETS ${JAMFLOW_VARIANT_TARGETS} PARENT_SCOPE)
  set(JAMFLOW_BASELINE_TARGET ${JAMFLOW_BASELINE_TARGET} PARENT_SCOPE)
  # Tests and benchmarks: compiled for this machine's level and linked to that copy (its directory is their
  # run path), so that their view of the kernel layout is the library's.
  target_link_libraries(jamflow_core INTERFACE ${JAMFLOW_HOST_TARGET})
  target_compile_options(jamflow_core INTERFACE -march=${JAMFLOW_HOST_LEVEL})
  # The CLI: compiled for the baseline, linked to the baseline's name; the loader picks the copy.
  target_link_libraries(jamflow_cli_core INTERFACE ${JAMFLOW_BASELINE_TARGET})
  target_compile_options(jamflow_cli_core INTERFACE -march=${JAMFLOW_BASELINE_LEVEL})
endif()

# The MPI exchange of the domain decomposition (docs/parallel.md), for this machine's copy like the tests.
if(JAMFLOW_HAVE_MPI)
  set(JAMFLOW_MPI_SOURCES jamflow/parallel/halo_exchange.cpp jamflow/parallel/migration.cpp
      jamflow/parallel/distributed_system.cpp jamflow/parallel/distributed_run.cpp
      jamflow/parallel/study_ranks.cpp)
  add_library(jamflow_mpi STATIC ${JAMFLOW_MPI_SOURCES})
  target_link_libraries(jamflow_mpi PUBLIC jamflow_core MPI::MPI_CXX PRIVATE jamflow_warnings)
  # The CLI's copy: compiled like the CLI (the portable build's baseline level) and linked to its library. The
  # parallel code reads the list only through library functions (ellRow, restore), never the lane layout.
  add_library(jamflow_mpi_cli STATIC ${JAMFLOW_MPI_SOURCES})
  target_link_libraries(jamflow_mpi_cli PUBLIC jamflow_cli_core MPI::MPI_CXX PRIVATE jamflow_warnings)
endif()
