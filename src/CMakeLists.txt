# Analysis and study modules are globbed so that each module's files can be added independently.
file(GLOB JAMFLOW_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/jamflow/analysis/*.cpp)
file(GLOB JAMFLOW_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/jamflow/study/*.cpp)
add_library(jamflow_core STATIC
  ${JAMFLOW_ANALYSIS_SOURCES}
  ${JAMFLOW_STUDY_SOURCES}
  jamflow/particles.cpp
  jamflow/neighbor_list.cpp
  jamflow/forces.cpp
  jamflow/work_split.cpp
  jamflow/system.cpp
  jamflow/config.cpp
  jamflow/observables.cpp
  jamflow/statistics.cpp
  jamflow/files.cpp
  jamflow/checkpoint.cpp
  jamflow/trajectory.cpp
  jamflow/run.cpp
  jamflow/thread_model.cpp
)
target_include_directories(jamflow_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(jamflow_core SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
find_package(ZLIB REQUIRED)  # PNG pictures of the m_i field (analysis/picture.cpp)
target_link_libraries(jamflow_core PUBLIC OpenMP::OpenMP_CXX fmt::fmt PkgConfig::TOMLPP ${HDF5_C_LIBRARIES} ZLIB::ZLIB
                      PRIVATE jamflow_warnings)
