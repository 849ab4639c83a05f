// What this copy of the library was compiled for. A portable build (the default; README "Install") holds the
// library once per x86-64 level and the dynamic loader picks the widest copy the CPU runs (glibc-hwcaps), so
// the answer is decided at start-up; `jamflow --version` prints it.
// The kernel-layout parts of the interface (simd.hpp's Lanes, NeighborList::kLanes and the group accessors)
// are compile-time per level: code outside the library that uses them must be compiled for the level of the
// copy it runs with (kernelLanes() says which). Everything else is the same at every level.
#pragma once

#include <string>

namespace jamflow {

struct BuildInfo {
  const char* level;   // x86-64 level the compiler targeted: "x86-64-v4", "x86-64-v3", "x86-64-v2", "x86-64"
  const char* kernel;  // the force kernel's lane type: "AVX-512", "AVX2+FMA" or "scalar"
  unsigned lanes;      // doubles per kernel vector (simd::kKernelLanes)
  bool portable;       // one copy of a portable build (else a single build, tuned for its build host)
  std::string file;    // the file this code was loaded from (the shared library, or the executable)
};
BuildInfo buildInfo();
// The project version (CMakeLists.txt's project(VERSION)), e.g. "0.1.0": what files record as their creator's.
const char* projectVersion();
// One line: "AVX-512 kernel, 8 doubles per vector (x86-64-v4 copy of a portable build: FILE)".
std::string describeBuild();

}  // namespace jamflow
