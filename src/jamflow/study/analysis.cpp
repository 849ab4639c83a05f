// Study analysis (see analysis.hpp).
#include "jamflow/study/analysis.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "jamflow/format.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/study/collapse.hpp"
#include "jamflow/study/fit.hpp"
#include "jamflow/study/json.hpp"

namespace fs = std::filesystem;

namespace jamflow::study {

const std::vector<double>* CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return &columns[i];
  return nullptr;
}

namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '"')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '"')) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> splitComma(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(line);
  while (std::getline(in, cur, ',')) out.push_back(trim(cur));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double parseNumber(const std::string& s) {
  if (s.empty() || s == "nan" || s == "NaN" || s == "null") return NAN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end == s.c_str() ? NAN : v;
}

}  // namespace

CsvTable readCsv(const std::string& path) {
  CsvTable t;
  std::ifstream in(path);
  if (!in) return t;
  std::string line;
  bool have_header = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto cells = splitComma(line);
    if (!have_header) {
      t.header = cells;
      t.columns.assign(cells.size(), {});
      have_header = true;
      continue;
    }
    if (cells.size() < t.header.size()) continue;  // a cut-off last line
    for (std::size_t i = 0; i < t.header.size(); ++i) t.columns[i].push_back(parseNumber(cells[i]));
  }
  t.ok = have_header;
  return t;
}

namespace {

// The per-point quantities, one row each, in summary.csv's column order (a column `name`, then `name_err`
// where there is an error member): where each comes from —
//   MeanErr   summary.json {"mean", "err"} member `name`;
//   Snapshot  the same, from summary.json and superseded by the point's analysis.json (`jamflow analyze`);
//   Number    a plain summary.json number;
//   Study     computed by the study itself (the scale collapse), not read.
// A new per-point quantity is a PointResult member and a row here.
enum class Source { MeanErr, Snapshot, Number, Study };
struct PointColumn {
  const char* name;
  double PointResult::*value;
  double PointResult::*err;  // nullptr: none
  Source source;
};

const std::vector<PointColumn>& pointColumns() {
  using R = PointResult;
  static const std::vector<PointColumn> c = {
      {"S", &R::S, &R::S_err, Source::MeanErr},
      {"P", &R::P, &R::P_err, Source::MeanErr},
      {"T", &R::T, &R::T_err, Source::MeanErr},
      {"z", &R::z, &R::z_err, Source::MeanErr},
      {"tau", &R::tau, &R::tau_err, Source::MeanErr},
      {"tau_int", &R::tau_int, nullptr, Source::MeanErr},
      {"tau_collapse", &R::tau_collapse, &R::tau_collapse_err, Source::Study},
      {"D", &R::D, &R::D_err, Source::MeanErr},
      {"D_y", &R::D_y, &R::D_y_err, Source::MeanErr},
      {"D_z", &R::D_z, &R::D_z_err, Source::MeanErr},
      {"l_c", &R::l_c, &R::l_c_err, Source::MeanErr},
      {"xi", &R::xi, &R::xi_err, Source::Snapshot},
      {"xi_collapse", &R::xi_collapse, &R::xi_collapse_err, Source::Study},
      {"xi_amp", &R::xi_amp, nullptr, Source::Snapshot},
      {"xi_offset", &R::xi_offset, nullptr, Source::Snapshot},
      {"xi_k", &R::xi_k, &R::xi_k_err, Source::Snapshot},
      {"chi_m", &R::chi_m, &R::chi_m_err, Source::Snapshot},
      {"q6", &R::q6, nullptr, Source::Snapshot},
      {"layering", &R::layering, nullptr, Source::Snapshot},
      {"ordered", &R::ordered, nullptr, Source::Study},  // read below: a boolean, 1 / 0
      {"measured_strain", &R::measured_strain, nullptr, Source::Number},
      {"max_profile_deviation", &R::max_profile_deviation, nullptr, Source::Number},
      {"energy_balance", &R::energy_balance, nullptr, Source::Number},
      {"steps", &R::steps, nullptr, Source::Number},
      {"wall_seconds", &R::wall_seconds, nullptr, Source::Number},
      {"ns_per_particle_step", &R::ns_per_particle_step, nullptr, Source::Number},
  };
  return c;
}

// The thermo fields that summary.json averages and pointColumns() does not name: read and written generically,
// so that a new thermo observable (a kThermoFields row) reaches summary.csv with no study code.
const std::vector<const char*>& extraThermoFields() {
  static const std::vector<const char*> names = [] {
    std::vector<const char*> out;
    for (const ThermoField& f : kThermoFields) {
      if (!f.summary) continue;
      const bool own = std::any_of(pointColumns().begin(), pointColumns().end(),
                                   [&](const PointColumn& c) { return std::string(c.name) == f.summary; });
      if (!own) out.push_back(f.summary);
    }
    return out;
  }();
  return names;
}

}  // namespace

bool readPointSummary(const std::string& point_dir, PointResult& r) {
  const std::string path = (fs::path(point_dir) / "summary.json").string();
  if (!fileExists(path)) return false;
  const Json j = Json::parse(readFile(path), path);
  r.L = j.numberAt("L");
  r.rate = j.numberAt("rate");
  if (const double n = j.numberAt("n"); std::isfinite(n)) r.n = static_cast<std::int64_t>(n);
  auto read = [&r](const Json& src, Source which) {
    for (const PointColumn& c : pointColumns()) {
      if (c.source != which) continue;
      if (which == Source::Number) {
        r.*c.value = src.numberAt(c.name);
        continue;
      }
      r.*c.value = src.meanAt(c.name);
      if (c.err) r.*c.err = src.errAt(c.name);
    }
  };
  read(j, Source::MeanErr);
  read(j, Source::Number);
  r.thermo_mean.clear();
  r.thermo_err.clear();
  for (const char* name : extraThermoFields()) {
    r.thermo_mean.push_back(j.meanAt(name));
    r.thermo_err.push_back(j.errAt(name));
  }
  // The snapshot measures; a later `jamflow analyze` of the point (analysis.json) supersedes them.
  auto snapshotMeasures = [&](const Json& src) {
    read(src, Source::Snapshot);
    if (const Json* o = src.find("ordered")) r.ordered = o->boolean() ? 1.0 : 0.0;
  };
  snapshotMeasures(j);
  const std::string analysis_path = (fs::path(point_dir) / "analysis.json").string();
  if (fileExists(analysis_path)) snapshotMeasures(Json::parse(readFile(analysis_path), analysis_path));
  return true;
}

namespace {


// Seed average of one quantity.
ValueError average(const std::vector<const PointResult*>& pts, double PointResult::*v, double PointResult::*e) {
  ValueError out;
  std::vector<double> vals, errs;
  for (const auto* p : pts)
    if (std::isfinite(p->*v)) {
      vals.push_back(p->*v);
      errs.push_back(e ? p->*e : NAN);
    }
  if (vals.empty()) return out;
  const double k = static_cast<double>(vals.size());
  double mean = 0;
  for (double x : vals) mean += x / k;
  out.value = mean;
  double prop = 0;
  bool all_err = true;
  for (double x : errs) {
    if (!std::isfinite(x)) all_err = false;
    prop += x * x;
  }
  const double err_prop = all_err ? std::sqrt(prop) / k : NAN;
  if (vals.size() == 1) {
    out.err = err_prop;
    return out;
  }
  double var = 0;
  for (double x : vals) var += (x - mean) * (x - mean) / (k - 1);
  const double err_sd = std::sqrt(var / k);
  out.err = std::isfinite(err_prop) ? std::max(err_prop, err_sd) : err_sd;
  return out;
}

struct Aggregate {
  std::int64_t n = 0;
  double L = NAN, rate = NAN;
  int seeds = 0;
  std::map<std::string, ValueError> q;
};

std::string rangeJson(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return "null";
  return fmt::format("[{}, {}]", jsonNumber(lo), jsonNumber(hi));
}

struct Entry {
  std::string key;
  double value = NAN, err = NAN, lo = NAN, hi = NAN;
  std::string method;
  std::vector<std::pair<std::string, std::string>> extra;  // already JSON-encoded values
};

std::string entryJson(const Entry& e) {
  std::string s = fmt::format("  {}: {{\"value\": {}, \"err\": {}, \"fit_range\": {}, \"method\": {}", jsonString(e.key),
                              jsonNumber(e.value), jsonNumber(e.err), rangeJson(e.lo, e.hi), jsonString(e.method));
  for (const auto& [k, v] : e.extra) s += fmt::format(", {}: {}", jsonString(k), v);
  return s + "}";
}

}  // namespace

std::string summaryCsvHeader() {
  std::string h = "N,L,rate,seed";
  for (const auto& c : pointColumns()) h += fmt::format(",{}{}", c.name, c.err ? fmt::format(",{}_err", c.name) : "");
  for (const char* name : extraThermoFields()) h += fmt::format(",{},{}_err", name, name);
  return h + ",dir\n";
}

StudyAnalysis analyseStudy(const std::string& dir, const StudySpec& spec) {
  StudyAnalysis out;
  // 1. Point summaries.
  std::vector<int> point_of_result;
  for (std::size_t i = 0; i < spec.points.size(); ++i) {
    const StudyPoint& sp = spec.points[i];
    PointResult r;
    r.dir = sp.dir;
    r.n = sp.n;
    r.seed = sp.seed;
    r.rate = sp.rate;
    if (!readPointSummary((fs::path(dir) / sp.dir).string(), r)) {
      ++out.unfinished;
      continue;
    }
    r.n = sp.n;
    r.seed = sp.seed;
    if (!std::isfinite(r.rate)) r.rate = sp.rate;
    if (!std::isfinite(r.L)) r.L = sp.config.boxLength();
    out.points.push_back(r);
    point_of_result.push_back(static_cast<int>(i));
  }
  if (out.unfinished > 0)
    out.notes.push_back(fmt::format("{} of {} points are not finished and are left out", out.unfinished, spec.points.size()));

  // 2. Collapses per chain.
  int missing_vacf = 0, missing_hr = 0;
  std::string cv_method, h_method;
  std::vector<std::string> chain_json;
  for (const auto& chain : spec.chains) {
    std::vector<std::size_t> members;  // indices into out.points
    for (int pi : chain.points)
      for (std::size_t k = 0; k < point_of_result.size(); ++k)
        if (point_of_result[k] == pi) members.push_back(k);
    if (members.empty()) continue;
    std::vector<Curve> cv, hr;
    std::vector<std::size_t> cv_idx, hr_idx;
    bool h_by_max = false;
    for (std::size_t k : members) {
      const std::string pdir = (fs::path(dir) / out.points[k].dir).string();
      const CsvTable v = readCsv((fs::path(pdir) / "vacf.csv").string());
      const auto* t = v.column("t");
      const auto* c = v.column("C_V");
      if (v.ok && t && c && !t->empty()) {
        cv.push_back({*t, *c});
        cv_idx.push_back(k);
      } else {
        ++missing_vacf;
      }
      const CsvTable h = readCsv((fs::path(pdir) / "hr.csv").string());
      const auto* r = h.column("r");
      const auto* H = h.column("H");
      const auto* cnt = h.column("pair_count");
      if (h.ok && r && H && !r->empty()) {
        // H(r)/H(0): H(0) = <dm^2> is the r = 0 row (the i = j terms) when present.
        Curve curve;
        double h0 = NAN;
        for (std::size_t b = 0; b < r->size(); ++b) {
          if ((*r)[b] == 0.0) {
            h0 = (*H)[b];
          } else if (!cnt || (*cnt)[b] > 0) {
            curve.x.push_back((*r)[b]);
            curve.y.push_back((*H)[b]);
          }
        }
        if (std::isfinite(h0) && h0 > 0)
          for (double& y : curve.y) y /= h0;
        else
          h_by_max = true;
        hr.push_back(curve);
        hr_idx.push_back(k);
      } else {
        ++missing_hr;
      }
    }
    double cv_q = NAN, h_q = NAN;
    if (!cv.empty()) {
      ScaleCollapseOptions o;
      o.floor = spec.cv_floor;
      o.error_floors = {std::min(0.95, 2 * spec.cv_floor), std::min(0.95, 4 * spec.cv_floor)};
      const ScaleCollapse c = collapseByScale(cv, o);
      for (std::size_t m = 0; m < cv_idx.size(); ++m) {
        out.points[cv_idx[m]].tau_collapse = c.scale[m];
        out.points[cv_idx[m]].tau_collapse_err = c.scale_err[m];
      }
      cv_method = c.method;
      cv_q = c.quality;
    }
    if (!hr.empty()) {
      ScaleCollapseOptions o;
      o.floor = spec.h_floor;
      o.normalise = h_by_max;  // curves without an H(0) row: each normalised by its maximum instead
      o.error_floors = {std::min(0.95, 2 * spec.h_floor), std::min(0.95, 4 * spec.h_floor)};
      const ScaleCollapse c = collapseByScale(hr, o);
      for (std::size_t m = 0; m < hr_idx.size(); ++m) {
        out.points[hr_idx[m]].xi_collapse = c.scale[m];
        out.points[hr_idx[m]].xi_collapse_err = c.scale_err[m];
      }
      h_method = c.method;
      h_q = c.quality;
    }
    chain_json.push_back(fmt::format("{{\"N\": {}, \"seed\": {}, \"cv_curves\": {}, \"cv_quality\": {}, \"h_curves\": {}, "
                                     "\"h_quality\": {}}}",
                                     chain.n, chain.seed, cv.size(), jsonNumber(cv_q), hr.size(), jsonNumber(h_q)));
  }
  if (missing_vacf > 0)
    out.notes.push_back(fmt::format("vacf.csv missing or unreadable in {} point(s): no C_V collapse there", missing_vacf));
  if (missing_hr > 0)
    out.notes.push_back(fmt::format("hr.csv missing or unreadable in {} point(s): no H(r) collapse there", missing_hr));

  std::sort(out.points.begin(), out.points.end(), [](const PointResult& a, const PointResult& b) {
    if (a.n != b.n) return a.n < b.n;
    if (a.seed != b.seed) return a.seed < b.seed;
    return a.rate > b.rate;
  });

  // 3. summary.csv
  out.summary_csv = summaryCsvHeader();
  for (const auto& p : out.points) {
    std::string row = fmt::format("{},{},{},{}", p.n, csvNumber(p.L), csvNumber(p.rate), p.seed);
    for (const auto& c : pointColumns()) row += "," + csvNumber(p.*c.value) + (c.err ? "," + csvNumber(p.*c.err) : "");
    for (std::size_t f = 0; f < extraThermoFields().size(); ++f)
      row += "," + csvNumber(f < p.thermo_mean.size() ? p.thermo_mean[f] : NAN) + "," +
             csvNumber(f < p.thermo_err.size() ? p.thermo_err[f] : NAN);
    out.summary_csv += row + "," + p.dir + "\n";
  }

  // 4. Seed averages per (N, rate).
  // Points whose steady state ordered (the ordering guard) enter no average and no fit.
  std::map<std::pair<std::int64_t, std::string>, std::vector<const PointResult*>> groups;
  std::vector<std::string> ordered_points;
  for (const auto& p : out.points) {
    if (p.ordered == 1.0) {
      ordered_points.push_back(p.dir);
      continue;
    }
    groups[{p.n, rateLabel(p.rate)}].push_back(&p);
  }
  if (!ordered_points.empty())
    out.notes.push_back(fmt::format("{} point(s) ordered (Q6 or layering above the guard) and are left out of every "
                                    "fit",
                                    ordered_points.size()));
  struct QDef {
    const char* name;
    double PointResult::*v;
    double PointResult::*e;
  };
  const std::vector<QDef> qdefs = {
      {"S", &PointResult::S, &PointResult::S_err},
      {"P", &PointResult::P, &PointResult::P_err},
      {"T", &PointResult::T, &PointResult::T_err},
      {"tau", &PointResult::tau, &PointResult::tau_err},
      {"tau_collapse", &PointResult::tau_collapse, &PointResult::tau_collapse_err},
      {"D", &PointResult::D, &PointResult::D_err},
      {"D_y", &PointResult::D_y, &PointResult::D_y_err},
      {"D_z", &PointResult::D_z, &PointResult::D_z_err},
      {"l_c", &PointResult::l_c, &PointResult::l_c_err},
      {"xi", &PointResult::xi, &PointResult::xi_err},
      {"xi_collapse", &PointResult::xi_collapse, &PointResult::xi_collapse_err},
      {"xi_k", &PointResult::xi_k, &PointResult::xi_k_err},
      {"chi_m", &PointResult::chi_m, &PointResult::chi_m_err},
  };
  std::vector<Aggregate> aggs;
  for (const auto& [key, pts] : groups) {
    Aggregate a;
    a.n = key.first;
    a.L = pts.front()->L;
    a.rate = pts.front()->rate;
    a.seeds = static_cast<int>(pts.size());
    for (const auto& q : qdefs) a.q[q.name] = average(pts, q.v, q.e);
    aggs.push_back(a);
  }

  // 5. Main size: most rates with a finite S (ties: larger N).
  std::map<std::int64_t, int> rates_per_size;
  for (const auto& a : aggs)
    if (std::isfinite(a.q.at("S").value)) rates_per_size[a.n]++;
  std::int64_t main_n = spec.main_size;
  int best = -1;
  if (main_n == 0)
    for (const auto& [n, c] : rates_per_size)
      if (c > best || (c == best && n > main_n)) {
        best = c;
        main_n = n;
      }

  std::vector<Entry> entries;
  auto fitEntry = [&](const std::string& key, const std::string& quantity, double sign, const std::string& range_key) {
    std::vector<double> x, y, e;
    for (const auto& a : aggs)
      if (a.n == main_n) {
        x.push_back(a.rate);
        y.push_back(a.q.at(quantity).value);
        e.push_back(a.q.at(quantity).err);
      }
    PowerLawOptions o;
    if (const auto it = spec.fit_ranges.find(range_key); it != spec.fit_ranges.end()) {
      o.x_lo = it->second.lo;
      o.x_hi = it->second.hi;
    }
    o.min_points = spec.fit_min_points;
    const PowerLawFit f = fitPowerLaw(x, y, e, o);
    Entry en;
    en.key = key;
    en.value = f.ok ? sign * f.slope : NAN;
    en.err = f.err;
    en.lo = f.x_min;
    en.hi = f.x_max;
    en.method = fmt::format("{} vs rate at N = {}: {}", quantity, main_n, f.method);
    en.extra = {{"quantity", jsonString(quantity)},
                {"N", fmt::format("{}", main_n)},
                {"slope", jsonNumber(f.slope)},
                {"amplitude", jsonNumber(f.amplitude)},
                {"n_points", fmt::format("{}", f.n_points)},
                {"stat_err", jsonNumber(f.stat_err)},
                {"window_err", jsonNumber(f.window_err)},
                {"chi2_dof", jsonNumber(f.chi2_dof)}};
    return en;
  };
  auto count = [&](const std::string& quantity) {
    int c = 0;
    for (const auto& a : aggs)
      if (a.n == main_n && std::isfinite(a.q.at(quantity).value) && a.q.at(quantity).value > 0) ++c;
    return c;
  };
  entries.push_back(fitEntry("inv_delta_S", "S", 1.0, "S"));
  entries.push_back(fitEntry("inv_delta_P", "P", 1.0, "P"));
  entries.push_back(fitEntry("y_T", "T", 1.0, "T"));
  const Entry beta_c = fitEntry("beta_collapse", "tau_collapse", -1.0, "tau");
  const Entry beta_s = fitEntry("beta_summary", "tau", -1.0, "tau");
  Entry beta = count("tau_collapse") >= 2 ? beta_c : beta_s;
  beta.key = "beta";
  entries.push_back(beta);
  Entry yD = fitEntry("y_D", count("D") >= 2 ? "D" : "D_y", 1.0, "D");
  entries.push_back(yD);
  // α from the tail length of H(r) (the paper's route, beyond the packing's shells); α_k from the OZ length of
  // S_m(k); the collapse of the whole H(r)/H(0) (dominated by the contact peak) is kept as alpha_collapse.
  const Entry alpha_c = fitEntry("alpha_collapse", "xi_collapse", -1.0, "xi");
  const Entry alpha_s = fitEntry("alpha_summary", "xi", -1.0, "xi");
  Entry alpha = alpha_s;
  alpha.key = "alpha";
  entries.push_back(alpha);
  entries.push_back(fitEntry("alpha_k", "xi_k", -1.0, "xi_k"));
  entries.push_back(fitEntry("gamma_chi", "chi_m", -1.0, "chi_m"));
  {
    const ValueError q = ratio({beta.value, beta.err}, {alpha.value, alpha.err});
    Entry z;
    z.key = "z";
    z.value = q.value;
    z.err = q.err;
    z.lo = std::max(beta.lo, alpha.lo);
    z.hi = std::min(beta.hi, alpha.hi);
    if (!(z.lo <= z.hi)) z.lo = z.hi = NAN;
    z.method = std::isfinite(q.value) ? "z = beta/alpha (tau ~ xi^z), errors of beta and alpha propagated as independent"
                                      : "not available: needs beta and alpha";
    entries.push_back(z);
  }

  // 6. Finite-size scaling.
  {
    FssOptions o;
    o.a_lo = spec.fss_a_lo;
    o.a_hi = spec.fss_a_hi;
    o.b_lo = spec.fss_b_lo;
    o.b_hi = spec.fss_b_hi;
    o.bootstrap = spec.fss_bootstrap;
    std::vector<FssDataset> sets(2);
    sets[0].name = "S";
    sets[1].name = "P";
    double lo = INFINITY, hi = -INFINITY;
    std::set<std::int64_t> sizes;
    for (const auto& a : aggs) {
      if (a.rate < spec.fss_rates.lo * (1 - 1e-9) || a.rate > spec.fss_rates.hi * (1 + 1e-9)) continue;
      const ValueError S = a.q.at("S"), P = a.q.at("P");
      if (std::isfinite(S.value) && std::isfinite(P.value)) {
        sets[0].points.push_back({a.L, a.rate, S.value, S.err});
        sets[1].points.push_back({a.L, a.rate, P.value, P.err});
        lo = std::min(lo, a.rate);
        hi = std::max(hi, a.rate);
        sizes.insert(a.n);
      }
    }
    const FssResult r = fssCollapse(sets, o);
    std::string size_list;
    for (auto n : sizes) size_list += (size_list.empty() ? "" : ", ") + fmt::format("{}", n);
    const std::string sizes_json = "[" + size_list + "]";
    const std::vector<std::pair<std::string, std::string>> common = {
        {"sizes", sizes_json},
        {"quality", jsonNumber(r.total_quality)},
        {"ill_determined", r.ill_determined ? "true" : "false"},
        {"replicas", fmt::format("{}", r.replicas)}};
    auto fssEntry = [&](const std::string& key, double v, double e, const std::string& what) {
      Entry en;
      en.key = key;
      en.value = r.ok ? v : NAN;
      en.err = r.ok ? e : NAN;
      if (r.ok) {
        en.lo = lo;
        en.hi = hi;
      }
      en.method = what + ": " + r.method;
      en.extra = common;
      return en;
    };
    const double aS = r.a.size() > 0 ? r.a[0] : NAN, aP = r.a.size() > 1 ? r.a[1] : NAN;
    const double eS = r.a_err.size() > 0 ? r.a_err[0] : NAN, eP = r.a_err.size() > 1 ? r.a_err[1] : NAN;
    entries.push_back(fssEntry("inv_y_S", aS, eS, "1/y_S in S = L^(-1/y_S) f_S(rate L^(1/y_rate))"));
    entries.push_back(fssEntry("inv_y_P", aP, eP, "1/y_P in P = L^(-1/y_P) f_P(rate L^(1/y_rate))"));
    entries.push_back(fssEntry("inv_y_rate", r.b, r.b_err, "1/y_rate, shared by the S and P collapses"));
    if (!r.ok) out.notes.push_back("finite-size scaling: " + r.method);
  }
  entries.push_back(beta_c);
  entries.push_back(beta_s);
  entries.push_back(alpha_c);
  entries.push_back(alpha_s);
  entries.push_back(fitEntry("x_lc", "l_c", 1.0, "l_c"));
  if (count("D_y") >= 2) entries.push_back(fitEntry("y_D_y", "D_y", 1.0, "D"));
  if (count("D_z") >= 2) entries.push_back(fitEntry("y_D_z", "D_z", 1.0, "D"));

  // 7. exponents.json
  std::string j = "{\n";
  for (const auto& e : entries) j += entryJson(e) + ",\n";
  std::string notes;
  for (const auto& n : out.notes) notes += (notes.empty() ? "" : ", ") + jsonString(n);
  std::string chains;
  for (const auto& c : chain_json) chains += (chains.empty() ? "" : ", ") + c;
  std::string ordered_list;
  for (const auto& d : ordered_points) ordered_list += (ordered_list.empty() ? "" : ", ") + jsonString(d);
  j += fmt::format("  \"study\": {{\"main_size\": {}, \"points\": {}, \"finished\": {}, \"cv_collapse\": {}, "
                   "\"h_collapse\": {}, \"ordered_points\": [{}], \"chains\": [{}], \"notes\": [{}]}}\n}}\n",
                   main_n, spec.points.size(), out.points.size(), jsonString(cv_method), jsonString(h_method),
                   ordered_list, chains, notes);
  out.exponents_json = j;
  return out;
}

}  // namespace jamflow::study
