# Instruction-set levels of the build (README "Install", docs/model.md "Force kernel and portability").
#
# JAMFLOW_PORTABLE=ON (the default): the whole library is built once per x86-64 level of JAMFLOW_PORTABLE_LEVELS,
#   each copy a shared library of the same soname: the first level (the baseline) in lib/, the others in
#   lib/glibc-hwcaps/<level>/. The dynamic loader (glibc >= 2.33) searches those subdirectories of every library
#   directory and loads the widest copy the CPU runs, so one binary runs on any x86-64 machine of at least the
#   baseline level and still gets the AVX2 or AVX-512 kernel. Every file of the library is built per level
#   because the neighbour list's layout and the kernel's lane width are compile-time choices (simd.hpp,
#   NeighborList::kLanes) that all code handling those types must agree on. The CLI is compiled for the
#   baseline (it uses only the level-independent interface); the tests and benchmarks are compiled for the level
#   this machine loads (JAMFLOW_HOST_LEVEL) and linked to that copy directly.
# JAMFLOW_PORTABLE=OFF, a given JAMFLOW_ARCH_FLAGS, or JAMFLOW_SANITIZE: one static build with JAMFLOW_ARCH_FLAGS
#   (default: the widest level this host has, x86-64-v4 or x86-64-v3), runnable only on machines that have it.
option(JAMFLOW_PORTABLE "One library per x86-64 level, picked at run time by the loader (glibc-hwcaps)" ON)
set(JAMFLOW_PORTABLE_LEVELS "x86-64-v2;x86-64-v3;x86-64-v4" CACHE STRING
    "Levels of the portable build: the baseline first, then levels with a glibc-hwcaps subdirectory")

if(JAMFLOW_PORTABLE)
  set(_why "")
  if(JAMFLOW_SANITIZE)
    set(_why "a sanitizer build")
  elseif(DEFINED JAMFLOW_ARCH_FLAGS)
    set(_why "JAMFLOW_ARCH_FLAGS is set (unset it with -UJAMFLOW_ARCH_FLAGS for the portable build)")
  elseif(NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
    set(_why "not an x86-64 target")
  else()
    # The loader's own list of glibc-hwcaps subdirectories and which this CPU supports.
    set(JAMFLOW_LOADER /lib64/ld-linux-x86-64.so.2)
    set(_help "")
    if(EXISTS ${JAMFLOW_LOADER})
      execute_process(COMMAND ${JAMFLOW_LOADER} --help OUTPUT_VARIABLE _help ERROR_QUIET RESULT_VARIABLE _rc)
    endif()
    if(NOT _help MATCHES "glibc-hwcaps")
      set(_why "the dynamic loader has no glibc-hwcaps support (glibc < 2.33)")
    endif()
  endif()
  if(_why)
    message(STATUS "jamflow: single build (JAMFLOW_PORTABLE off): ${_why}")
    set(JAMFLOW_PORTABLE OFF)
  endif()
endif()

if(JAMFLOW_PORTABLE)
  list(GET JAMFLOW_PORTABLE_LEVELS 0 JAMFLOW_BASELINE_LEVEL)
  set(JAMFLOW_HWCAPS_LEVELS ${JAMFLOW_PORTABLE_LEVELS})
  list(REMOVE_AT JAMFLOW_HWCAPS_LEVELS 0)
  foreach(level IN LISTS JAMFLOW_HWCAPS_LEVELS)
    if(NOT level MATCHES "^x86-64-v[234]$")
      message(FATAL_ERROR "JAMFLOW_PORTABLE_LEVELS: '${level}' has no glibc-hwcaps subdirectory (x86-64-v2/v3/v4)")
    endif()
  endforeach()
  # The copy the loader takes here: the last listed level it marks "supported", else the baseline.
  set(JAMFLOW_HOST_LEVEL ${JAMFLOW_BASELINE_LEVEL})
  foreach(level IN LISTS JAMFLOW_HWCAPS_LEVELS)
    if(_help MATCHES "  ${level} \\(supported")
      set(JAMFLOW_HOST_LEVEL ${level})
    endif()
  endforeach()
  set(JAMFLOW_ARCH_FLAGS "")  # per target: -march=<level>
  message(STATUS "jamflow: portable build: library copies for ${JAMFLOW_PORTABLE_LEVELS} (baseline "
                 "${JAMFLOW_BASELINE_LEVEL}); this machine loads ${JAMFLOW_HOST_LEVEL}")
else()
  # One build for this host: the widest vector set it has, AVX-512 (x86-64-v4) or AVX2+FMA (x86-64-v3); the force
  # kernel picks its lane width from it (simd.hpp). -DJAMFLOW_ARCH_FLAGS=... overrides it ("" for no -march).
  if(NOT DEFINED JAMFLOW_ARCH_FLAGS)
    set(JAMFLOW_ARCH_FLAGS "")
    if(EXISTS /proc/cpuinfo)
      file(READ /proc/cpuinfo _cpuinfo)
      if(_cpuinfo MATCHES " avx512f " AND _cpuinfo MATCHES " avx512vl " AND _cpuinfo MATCHES " avx512bw "
         AND _cpuinfo MATCHES " avx512dq " AND _cpuinfo MATCHES " avx512cd ")
        set(JAMFLOW_ARCH_FLAGS "-march=x86-64-v4")
      elseif(_cpuinfo MATCHES " avx2 " AND _cpuinfo MATCHES " fma ")
        set(JAMFLOW_ARCH_FLAGS "-march=x86-64-v3")
      endif()
    endif()
  endif()
  message(STATUS "jamflow: host-tuned build: architecture flags '${JAMFLOW_ARCH_FLAGS}'")
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 ${JAMFLOW_ARCH_FLAGS} -DNDEBUG")
