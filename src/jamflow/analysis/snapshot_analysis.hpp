// SnapshotAnalysis: everything measured on whole-system snapshots of a run (on the fly, on_the_fly.cpp) or of a
// trajectory (`jamflow analyze`, analyze.cpp), so that both give the same numbers from the same frames:
//   m_i = exp(−v_i²/⟨v²⟩), δm_i = m_i − ⟨m⟩ (v the fluctuation velocity)
//   H(r) and its tail length ξ, amplitude A, zero crossing (heterogeneity.hpp)  → hr.csv
//   S_m(k) and its Ornstein–Zernike fit ξ_k, χ_m (structure_factor.hpp)        → sk.csv
//   Q6 and the layering order parameter (order_parameters.hpp) per snapshot
// Ordering guard: a run is `ordered` when the mean over its measured snapshots of Q6 exceeds kOrderedQ6 or that
// of the layering exceeds kOrderedLayering (evidence for the thresholds in docs/analysis.md).
#pragma once

#include <string>
#include <vector>

#include "jamflow/analysis/heterogeneity.hpp"
#include "jamflow/analysis/state_io.hpp"
#include "jamflow/analysis/structure_factor.hpp"
#include "jamflow/box.hpp"

namespace jamflow::analysis {

constexpr double kOrderedQ6 = 0.15;
constexpr double kOrderedLayering = 0.25;

class SnapshotAnalysis {
 public:
  SnapshotAnalysis() = default;
  explicit SnapshotAnalysis(double max_radius) : hr_(0.05, 2.0 * max_radius) {}

  // Positions wrapped into the box; velocities are fluctuation velocities. Returns m_i (for pictures).
  std::vector<double> add(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                          const std::vector<double>& vx, const std::vector<double>& vy, const std::vector<double>& vz,
                          const LeesEdwardsBox& box);
  std::size_t snapshots() const { return hr_.snapshots(); }
  const HrAccumulator& hr() const { return hr_; }
  const StructureFactorAccumulator& sk() const { return sk_; }
  bool ordered() const;
  ValueError q6() const;
  ValueError layering() const;

  // "xi", "xi_amp", "xi_offset", "xi_zero", "xi_k", "chi_m", "q6", "layering" ({"mean", "err"}) and "ordered", as JSON
  // members without the enclosing braces, one per line, each followed by ",\n  ".
  std::string summaryMembers() const;
  void writeFiles(const std::string& dir) const;  // hr.csv, sk.csv

  void save(StateWriter& w) const;
  void load(StateReader& r);
  // A checkpoint of format 3 (before S_m(k) and the order parameters) holds H(r) only: those snapshots enter
  // H(r) and ξ; S_m(k), Q6 and the layering start with the snapshots after the resume.
  void loadHrOnly(StateReader& r);
  void saveHrOnly(StateWriter& w) const { hr_.save(w); }  // format 3, for the tests of loadHrOnly
  std::size_t snapshotsWithoutOrder() const { return hr_only_; }

 private:
  HrAccumulator hr_;
  StructureFactorAccumulator sk_;
  std::vector<double> q6_, layering_;
  std::size_t hr_only_ = 0;  // leading snapshots restored from a format-3 checkpoint (H(r) only)
};

}  // namespace jamflow::analysis
