# libFuzzer targets (a separate CMake project; fuzz/run-fuzzers configures it with clang++-14 and runs them):
#   fuzz_config      jamflow::parseConfig + Config::validate + applyOverride (fuzz_config.cpp)
#   fuzz_checkpoint  jamflow::deserializeCheckpoint / checkpointConfig on arbitrary bytes (fuzz_checkpoint.cpp)
# The engine's top-level sources (src/jamflow/*.cpp) are compiled with -fsanitize=fuzzer-no-link,address,undefined
# into a static library, so each target links only what it uses.
cmake_minimum_required(VERSION 3.25)
project(jamflow_fuzz LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "fuzz/: libFuzzer needs clang (configure with -DCMAKE_CXX_COMPILER=clang++-14)")
endif()

find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(HDF5 REQUIRED COMPONENTS C)

set(JAMFLOW_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../src)
set(SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(-g -O1 ${SAN})

file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${JAMFLOW_SRC}/jamflow/*.cpp)
add_library(fuzzcore STATIC ${CORE_SOURCES})
# build_info.cpp reports the project version; take it from the engine's own project() line, not a second copy.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/../CMakeLists.txt _jamflow_project REGEX "^project\\(jamflow VERSION ")
string(REGEX REPLACE ".*VERSION ([0-9.]+).*" "\\1" JAMFLOW_PROJECT_VERSION "${_jamflow_project}")
if(NOT JAMFLOW_PROJECT_VERSION MATCHES "^[0-9]+\\.[0-9]+\\.[0-9]+$")
  message(FATAL_ERROR "fuzz/: cannot read the project version from ../CMakeLists.txt")
endif()
set_source_files_properties(${JAMFLOW_SRC}/jamflow/build_info.cpp PROPERTIES
  COMPILE_DEFINITIONS JAMFLOW_VERSION="${JAMFLOW_PROJECT_VERSION}")
target_compile_options(fuzzcore PRIVATE -fsanitize=fuzzer-no-link)
target_include_directories(fuzzcore PUBLIC ${JAMFLOW_SRC})
target_include_directories(fuzzcore SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(fuzzcore PUBLIC OpenMP::OpenMP_CXX fmt::fmt PkgConfig::TOMLPP ${HDF5_C_LIBRARIES})

foreach(t fuzz_config fuzz_checkpoint)
  add_executable(${t} ${t}.cpp)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer ${SAN})
  target_link_libraries(${t} PRIVATE fuzzcore)
endforeach()
