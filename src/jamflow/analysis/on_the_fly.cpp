// OnTheFlyAnalysis: placeholder that measures nothing yet (the dynamics module replaces it).
#include "jamflow/analysis/on_the_fly.hpp"

namespace jamflow {

struct OnTheFlyAnalysis::Impl {};

OnTheFlyAnalysis::OnTheFlyAnalysis(const Config&, const System&) : impl_(new Impl) {}
OnTheFlyAnalysis::~OnTheFlyAnalysis() { delete impl_; }
void OnTheFlyAnalysis::sample(const System&, bool) {}
void OnTheFlyAnalysis::snapshot(const System&, bool) {}
std::vector<double> OnTheFlyAnalysis::saveState() const { return {}; }
void OnTheFlyAnalysis::loadState(const std::vector<double>&) {}
void OnTheFlyAnalysis::writeResults(const std::string&) const {}
std::string OnTheFlyAnalysis::summaryJson() const { return ""; }

}  // namespace jamflow
