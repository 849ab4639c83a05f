// SnapshotAnalysis (see snapshot_analysis.hpp).
#include "jamflow/analysis/snapshot_analysis.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "jamflow/format.hpp"
#include "jamflow/analysis/order_parameters.hpp"
#include "jamflow/analysis/pair_correlation.hpp"
#include "jamflow/files.hpp"
#include "jamflow/statistics.hpp"

namespace jamflow::analysis {

namespace {
std::string member(const char* key, double mean, double err) {
  return fmt::format("\"{}\": {},\n  ", key, jsonMeanErr(mean, err, 10));
}
ValueError meanError(const std::vector<double>& v) {
  const MeanError m = blockAverage(v);
  return {m.mean, m.err};
}
}  // namespace

std::vector<double> SnapshotAnalysis::add(const std::vector<double>& x, const std::vector<double>& y,
                                          const std::vector<double>& z, const std::vector<double>& vx,
                                          const std::vector<double>& vy, const std::vector<double>& vz,
                                          const LeesEdwardsBox& box) {
  std::vector<double> m = mobility(vx, vy, vz);
  const std::vector<double> dm = mobilityFluctuation(m);
  hr_.add(pairHistogram(x, y, z, dm, box));
  sk_.add(fieldStructureFactor(x, y, z, dm, box));
  const OrderParameters o = orderParameters(x, y, z, box);
  q6_.push_back(o.q6);
  layering_.push_back(o.layering);
  return m;
}

ValueError SnapshotAnalysis::q6() const { return meanError(q6_); }
ValueError SnapshotAnalysis::layering() const { return meanError(layering_); }

bool SnapshotAnalysis::ordered() const {
  return !q6_.empty() && (q6().mean > kOrderedQ6 || layering().mean > kOrderedLayering);
}

std::string SnapshotAnalysis::summaryMembers() const {
  const bool any = snapshots() > 0, any_k = !q6_.empty();
  const ValueError nan{NAN, NAN};
  const TailEstimate tail = any ? hr_.tail() : TailEstimate{nan, nan, nan};
  const ValueError &xi = tail.xi, &amp = tail.amplitude, &off = tail.offset, xi0 = any ? hr_.xiZero() : nan;
  const XiChi k = any_k ? sk_.estimate() : XiChi{NAN, NAN, NAN, NAN};
  const ValueError q = any_k ? q6() : nan, l = any_k ? layering() : nan;
  return member("xi", xi.mean, xi.err) + member("xi_amp", amp.mean, amp.err) + member("xi_offset", off.mean, off.err) +
         member("xi_zero", xi0.mean, xi0.err) +
         member("xi_k", k.xi, k.xi_err) + member("chi_m", k.chi, k.chi_err) + member("q6", q.mean, q.err) +
         member("layering", l.mean, l.err) + fmt::format("\"ordered\": {},\n  ", ordered() ? "true" : "false");
}

void SnapshotAnalysis::writeFiles(const std::string& dir) const {
  if (snapshots() == 0) return;
  namespace fs = std::filesystem;
  writeFileAtomically((fs::path(dir) / "hr.csv").string(), hr_.csv());
  writeFileAtomically((fs::path(dir) / "sk.csv").string(), sk_.csv());
}

void SnapshotAnalysis::save(StateWriter& w) const {
  hr_.save(w);
  w.u64(hr_only_);
  sk_.save(w);
  w.vec(q6_);
  w.vec(layering_);
}

void SnapshotAnalysis::load(StateReader& r) {
  hr_.load(r);
  hr_only_ = r.u64();
  sk_.load(r);
  r.vec(q6_);
  r.vec(layering_);
  if (q6_.size() + hr_only_ != hr_.snapshots() || layering_.size() != q6_.size() || sk_.snapshots() != q6_.size())
    StateReader::fail("order parameters are inconsistent");
}

void SnapshotAnalysis::loadHrOnly(StateReader& r) {
  hr_.load(r);
  hr_only_ = hr_.snapshots();
  sk_ = StructureFactorAccumulator();
  q6_.clear();
  layering_.clear();
}

}  // namespace jamflow::analysis
