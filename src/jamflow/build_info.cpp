#include "jamflow/build_info.hpp"

#include <fmt/format.h>

#include <dlfcn.h>

#include "jamflow/simd.hpp"

namespace jamflow {

namespace {

// From the compiler's target macros (the -march of this translation unit, the same as the whole copy's).
constexpr const char* compiledLevel() {
#if defined(__AVX512F__) && defined(__AVX512BW__) && defined(__AVX512CD__) && defined(__AVX512DQ__) && \
    defined(__AVX512VL__) && defined(__AVX2__) && defined(__FMA__) && defined(__BMI2__)
  return "x86-64-v4";
#elif defined(__AVX2__) && defined(__FMA__) && defined(__BMI__) && defined(__BMI2__) && defined(__F16C__) && \
    defined(__LZCNT__) && defined(__MOVBE__)
  return "x86-64-v3";
#elif defined(__SSE4_2__) && defined(__POPCNT__) && defined(__SSSE3__)
  return "x86-64-v2";
#elif defined(__x86_64__)
  return "x86-64";
#else
  return "generic";
#endif
}

constexpr const char* kernelName() {
  switch (simd::kKernelLanes) {
    case 8: return "AVX-512";
    case 4: return "AVX2+FMA";
    default: return "scalar";
  }
}

}  // namespace

BuildInfo buildInfo() {
  BuildInfo b{compiledLevel(), kernelName(), simd::kKernelLanes,
#if defined(JAMFLOW_PORTABLE_BUILD)
              true,
#else
              false,
#endif
              "unknown"};
  Dl_info info{};
  if (::dladdr(reinterpret_cast<const void*>(&buildInfo), &info) != 0 && info.dli_fname && *info.dli_fname)
    b.file = info.dli_fname;
  return b;
}

const char* projectVersion() { return JAMFLOW_VERSION; }

std::string describeBuild() {
  const BuildInfo b = buildInfo();
  return fmt::format("{} kernel, {} double{} per vector ({} {}: {})", b.kernel, b.lanes, b.lanes == 1 ? "" : "s",
                     b.level, b.portable ? "copy of a portable build" : "host-tuned build", b.file);
}

}  // namespace jamflow
