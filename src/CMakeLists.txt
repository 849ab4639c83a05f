# The library in layers (ARCHITECTURE.md), each a target that links only the layers below it, so that an
# include that reaches upwards fails to link:
#   jamflow_base      config (toml++ private), files (zlib CRC-32 private), the binary serialiser, number
#                     formatting, statistics, minimisers, thread model
#   jamflow_engine    particles, box, contact law, neighbour list, forces, System, thermo observables
#   jamflow_io        checkpoint, H5MD trajectory (HDF5 private)
#   jamflow_analysis  analysis/: correlators, H(r), S_m(k), order parameters, pictures (zlib private), analyze
#   jamflow_driver    run.cpp: one run (the step loop and its outputs)
#   jamflow_study     study/: many runs, their analysis and fits
# jamflow_core is all of them, for the CLI, the tests and the benchmarks.
file(GLOB JAMFLOW_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/jamflow/analysis/*.cpp)
file(GLOB JAMFLOW_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/jamflow/study/*.cpp)

add_library(jamflow_base STATIC
  jamflow/config.cpp
  jamflow/files.cpp
  jamflow/format.cpp
  jamflow/statistics.cpp
  jamflow/optimize.cpp
  jamflow/thread_model.cpp
)
target_include_directories(jamflow_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(jamflow_base PUBLIC fmt::fmt PRIVATE PkgConfig::TOMLPP ZLIB::ZLIB jamflow_warnings)

add_library(jamflow_engine STATIC
  jamflow/particles.cpp
  jamflow/neighbor_list.cpp
  jamflow/forces.cpp
  jamflow/work_split.cpp
  jamflow/system.cpp
  jamflow/observables.cpp
)
target_link_libraries(jamflow_engine PUBLIC jamflow_base OpenMP::OpenMP_CXX PRIVATE jamflow_warnings)

add_library(jamflow_io STATIC
  jamflow/checkpoint.cpp
  jamflow/trajectory.cpp
)
target_include_directories(jamflow_io SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(jamflow_io PUBLIC jamflow_engine PRIVATE ${HDF5_C_LIBRARIES} jamflow_warnings)

add_library(jamflow_analysis STATIC ${JAMFLOW_ANALYSIS_SOURCES})
target_link_libraries(jamflow_analysis PUBLIC jamflow_io PRIVATE ZLIB::ZLIB jamflow_warnings)

add_library(jamflow_driver STATIC jamflow/run.cpp)
target_link_libraries(jamflow_driver PUBLIC jamflow_analysis PRIVATE jamflow_warnings)

add_library(jamflow_study STATIC ${JAMFLOW_STUDY_SOURCES})
target_link_libraries(jamflow_study PUBLIC jamflow_driver PRIVATE PkgConfig::TOMLPP jamflow_warnings)

add_library(jamflow_core INTERFACE)
target_link_libraries(jamflow_core INTERFACE jamflow_study)
