cmake_minimum_required(VERSION 3.25)
project(jamflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(JAMFLOW_WERROR "Treat warnings as errors" ON)
option(JAMFLOW_TESTS "Build the tests" ON)
option(JAMFLOW_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(JAMFLOW_SANITIZE "Build with AddressSanitizer + UBSan" OFF)

find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)  # checkpoint CRCs, PNG pictures of the m_i field
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

add_library(jamflow_warnings INTERFACE)
target_compile_options(jamflow_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(JAMFLOW_WERROR)
  target_compile_options(jamflow_warnings INTERFACE -Werror)
endif()
if(JAMFLOW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# Instruction-set levels: the portable build (library copies per x86-64 level, picked at run time) or one
# build tuned for this host (JAMFLOW_PORTABLE, JAMFLOW_ARCH_FLAGS; cmake/JamflowIsa.cmake).
include(cmake/JamflowIsa.cmake)

add_subdirectory(src)
add_subdirectory(app)
include(cmake/JamflowInstall.cmake)  # cmake --install: binary, library, headers, CMake package
if(JAMFLOW_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(JAMFLOW_BENCH)
  add_subdirectory(bench)
endif()
