// Study file parsing (see study_config.hpp).
#include "jamflow/study/study_config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "jamflow/errors.hpp"

namespace jamflow::study {

std::int64_t StudyPoint::steps() const {
  return config.stepsForStrain(warmup_strain) + config.stepsForStrain(strain);
}

std::string rateLabel(double rate) {
  std::string s = fmt::format("{:.6e}", rate);  // d.dddddde±XX
  const auto e = s.find('e');
  std::string mant = s.substr(0, e);
  const std::string expo = s.substr(e);
  while (!mant.empty() && mant.back() == '0') mant.pop_back();
  if (!mant.empty() && mant.back() == '.') mant.pop_back();
  return mant + expo;
}

namespace {

std::string where(const std::string& origin, const toml::node& n) {
  const auto line = n.source().begin.line;
  return line ? fmt::format("{}:{}", origin, line) : origin;
}

const std::vector<std::string>& studyKeys() {
  static const std::vector<std::string> k = {"rates",          "sizes", "seeds", "strains", "warmup_strains",
                                             "first_warmup_strain", "snapshot_every", "lowest_rates", "main_size",
                                             "fit", "fss", "collapse"};
  return k;
}

std::string suggest(const std::string& key, const std::vector<std::string>& allowed) {
  std::string best;
  std::size_t d = 1000;
  for (const auto& a : allowed) {
    const std::size_t e = editDistance(key, a);
    if (e < d) {
      d = e;
      best = a;
    }
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  if (d <= 3) return fmt::format(" (did you mean '{}'? allowed: {})", best, list);
  return fmt::format(" (allowed: {})", list);
}

double number(const toml::node& n, const std::string& name, const std::string& origin) {
  if (auto v = n.value<double>(); v && (n.is_floating_point() || n.is_integer())) {
    if (!std::isfinite(*v)) throw InputError(fmt::format("{}: {} must be finite", where(origin, n), name));
    return *v;
  }
  throw InputError(fmt::format("{}: {} must be a number", where(origin, n), name));
}

std::vector<double> numberList(const toml::node& n, const std::string& name, const std::string& origin) {
  const auto* arr = n.as_array();
  if (!arr) throw InputError(fmt::format("{}: {} must be an array of numbers, e.g. [1e-1, 1e-2]", where(origin, n), name));
  std::vector<double> out;
  for (const auto& el : *arr) out.push_back(number(el, name + " entries", origin));
  return out;
}

std::vector<std::int64_t> intList(const toml::node& n, const std::string& name, const std::string& origin) {
  const auto* arr = n.as_array();
  if (!arr) throw InputError(fmt::format("{}: {} must be an array of integers, e.g. [1, 2]", where(origin, n), name));
  std::vector<std::int64_t> out;
  for (const auto& el : *arr) {
    if (!el.is_integer()) throw InputError(fmt::format("{}: {} entries must be integers", where(origin, el), name));
    out.push_back(*el.value<std::int64_t>());
  }
  return out;
}

// A number or one number per rate.
std::vector<double> perRate(const toml::node& n, const std::string& name, std::size_t nrates, const std::string& origin) {
  if (n.is_array()) {
    std::vector<double> v = numberList(n, name, origin);
    if (v.size() != nrates)
      throw InputError(fmt::format("{}: {} has {} entries but rates has {} (give one per rate, in the order of "
                                   "rates, or a single number)",
                                   where(origin, n), name, v.size(), nrates));
    return v;
  }
  return std::vector<double>(nrates, number(n, name, origin));
}

FitRange range(const toml::node& n, const std::string& name, const std::string& origin) {
  const std::vector<double> v = numberList(n, name, origin);
  if (v.size() != 2 || !(v[0] > 0) || !(v[1] >= v[0]))
    throw InputError(fmt::format("{}: {} must be [lo, hi] with 0 < lo <= hi", where(origin, n), name));
  return {v[0], v[1]};
}

void blankLines(std::vector<std::string>& lines, const toml::node& n) {
  const auto& src = n.source();
  const std::size_t b = src.begin.line, e = std::max<std::size_t>(src.end.line, src.begin.line);
  for (std::size_t l = b; l <= e && l >= 1 && l <= lines.size(); ++l) lines[l - 1].clear();
  if (const auto* t = n.as_table())
    for (const auto& [k, v] : *t) blankLines(lines, v);
  if (const auto* a = n.as_array())
    for (const auto& v : *a) blankLines(lines, v);
}

bool hasKey(const toml::table& root, const char* section, const char* key) {
  const auto* t = root[section].as_table();
  return t && t->contains(key);
}

}  // namespace

StudySpec parseStudy(const std::string& text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(std::string_view(text), std::string_view(origin));
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: malformed TOML: {}", origin, e.source().begin.line, e.description()));
  }
  const toml::node* study_node = root.get("study");
  if (!study_node)
    throw InputError(fmt::format("{}: no [study] table: a study needs at least [study] rates = [...] (see 'jamflow "
                                 "study --help')",
                                 origin));
  const auto* st = study_node->as_table();
  if (!st) throw InputError(fmt::format("{}: 'study' must be a table ([study])", where(origin, *study_node)));

  // The base config: the same text with the study lines blanked (line numbers stay right for errors).
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  blankLines(lines, *study_node);
  std::string base_text;
  for (const auto& l : lines) base_text += l + "\n";

  StudySpec spec;
  spec.origin = origin;
  spec.text = text;
  spec.base = parseConfig(base_text, origin);

  for (const auto& [k, v] : *st) {
    const std::string key(k.str());
    if (std::find(studyKeys().begin(), studyKeys().end(), key) == studyKeys().end())
      throw InputError(fmt::format("{}: unknown key 'study.{}'{}", where(origin, v), key, suggest(key, studyKeys())));
  }

  // Grid.
  const toml::node* rates_node = st->get("rates");
  if (!rates_node) throw InputError(fmt::format("{}: [study] needs rates = [...] (shear rates)", where(origin, *study_node)));
  const std::vector<double> rates_given = numberList(*rates_node, "study.rates", origin);
  if (rates_given.empty()) throw InputError(fmt::format("{}: study.rates is empty: the grid has no points", where(origin, *rates_node)));
  for (double r : rates_given)
    if (!(r > 0)) throw InputError(fmt::format("{}: study.rates entry {} must be > 0", where(origin, *rates_node), r));
  {
    std::set<std::string> labels;
    for (double r : rates_given)
      if (!labels.insert(rateLabel(r)).second)
        throw InputError(fmt::format("{}: study.rates lists {} twice", where(origin, *rates_node), r));
  }
  if (hasKey(root, "shear", "rate"))
    throw InputError(fmt::format("{}: shear.rate is set per point by study.rates; remove it from [shear]", origin));

  if (const toml::node* n = st->get("sizes")) {
    if (hasKey(root, "system", "n"))
      throw InputError(fmt::format("{}: system.n is set per point by study.sizes; remove it from [system]", origin));
    spec.sizes = intList(*n, "study.sizes", origin);
    if (spec.sizes.empty()) throw InputError(fmt::format("{}: study.sizes is empty: the grid has no points", where(origin, *n)));
    std::set<std::int64_t> seen;
    for (auto s : spec.sizes) {
      if (s < 2) throw InputError(fmt::format("{}: study.sizes entry {} is impossible: need N >= 2", where(origin, *n), s));
      if (!seen.insert(s).second) throw InputError(fmt::format("{}: study.sizes lists {} twice", where(origin, *n), s));
    }
  } else {
    spec.sizes = {spec.base.n};
  }
  if (const toml::node* n = st->get("seeds")) {
    if (hasKey(root, "system", "seed"))
      throw InputError(fmt::format("{}: system.seed is set per point by study.seeds; remove it from [system]", origin));
    spec.seeds = intList(*n, "study.seeds", origin);
    if (spec.seeds.empty()) throw InputError(fmt::format("{}: study.seeds is empty: the grid has no points", where(origin, *n)));
    std::set<std::int64_t> seen;
    for (auto s : spec.seeds)
      if (!seen.insert(s).second) throw InputError(fmt::format("{}: study.seeds lists {} twice", where(origin, *n), s));
  } else {
    spec.seeds = {spec.base.seed};
  }

  // Strain budgets, aligned with rates_given.
  std::vector<double> strains(rates_given.size(), spec.base.strain);
  std::vector<double> warmups(rates_given.size(), spec.base.warmup_strain);
  if (const toml::node* n = st->get("strains")) {
    if (hasKey(root, "run", "strain"))
      throw InputError(fmt::format("{}: run.strain is set per rate by study.strains; remove it from [run]", origin));
    strains = perRate(*n, "study.strains", rates_given.size(), origin);
    for (double s : strains)
      if (!(s > 0)) throw InputError(fmt::format("{}: study.strains entry {} must be > 0 (the measured window)", where(origin, *n), s));
  } else if (!(spec.base.strain > 0)) {
    throw InputError(fmt::format("{}: run.strain = {} leaves nothing to measure", origin, spec.base.strain));
  }
  if (const toml::node* n = st->get("warmup_strains")) {
    if (hasKey(root, "run", "warmup_strain"))
      throw InputError(
          fmt::format("{}: run.warmup_strain is set per rate by study.warmup_strains; remove it from [run]", origin));
    warmups = perRate(*n, "study.warmup_strains", rates_given.size(), origin);
    for (double s : warmups)
      if (!(s >= 0)) throw InputError(fmt::format("{}: study.warmup_strains entry {} must be >= 0", where(origin, *n), s));
  }
  std::vector<double> snapshots(rates_given.size(), spec.base.snapshot_every);
  if (const toml::node* n = st->get("snapshot_every")) {
    if (hasKey(root, "output", "snapshot_every"))
      throw InputError(
          fmt::format("{}: output.snapshot_every is set per rate by study.snapshot_every; remove it from [output]", origin));
    snapshots = perRate(*n, "study.snapshot_every", rates_given.size(), origin);
    for (double s : snapshots)
      if (!(s >= 0)) throw InputError(fmt::format("{}: study.snapshot_every entry {} must be >= 0", where(origin, *n), s));
  }
  double first_warmup = NAN;
  if (const toml::node* n = st->get("first_warmup_strain")) {
    first_warmup = number(*n, "study.first_warmup_strain", origin);
    if (!(first_warmup >= 0)) throw InputError(fmt::format("{}: study.first_warmup_strain must be >= 0", where(origin, *n)));
  }

  // Per-size lowest rate: a size runs only the rates >= its entry (the cheap small sizes can go further down).
  std::vector<double> lowest(spec.sizes.size(), 0.0);
  if (const toml::node* n = st->get("lowest_rates")) {
    if (n->is_array()) {
      lowest = numberList(*n, "study.lowest_rates", origin);
      if (lowest.size() != spec.sizes.size())
        throw InputError(fmt::format("{}: study.lowest_rates has {} entries but sizes has {} (give one per size, in "
                                     "the order of sizes, or a single number)",
                                     where(origin, *n), lowest.size(), spec.sizes.size()));
    } else {
      lowest.assign(spec.sizes.size(), number(*n, "study.lowest_rates", origin));
    }
    for (double r : lowest)
      if (!(r > 0)) throw InputError(fmt::format("{}: study.lowest_rates entry {} must be > 0", where(origin, *n), r));
  }
  if (const toml::node* n = st->get("main_size")) {
    if (!n->is_integer())
      throw InputError(fmt::format("{}: study.main_size must be an integer (one of study.sizes)", where(origin, *n)));
    spec.main_size = *n->value<std::int64_t>();
    if (std::find(spec.sizes.begin(), spec.sizes.end(), spec.main_size) == spec.sizes.end())
      throw InputError(fmt::format("{}: study.main_size = {} is not one of study.sizes", where(origin, *n), spec.main_size));
  }

  // Analysis settings.
  if (const toml::node* n = st->get("fit")) {
    const auto* t = n->as_table();
    if (!t) throw InputError(fmt::format("{}: study.fit must be a table ([study.fit])", where(origin, *n)));
    const std::vector<std::string> allowed = {"S", "P", "T", "tau", "D", "xi", "xi_k", "chi_m", "l_c", "min_points"};
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        throw InputError(fmt::format("{}: unknown key 'study.fit.{}'{}", where(origin, v), key, suggest(key, allowed)));
      if (key == "min_points") {
        if (!v.is_integer() || *v.value<std::int64_t>() < 2)
          throw InputError(fmt::format("{}: study.fit.min_points must be an integer >= 2", where(origin, v)));
        spec.fit_min_points = static_cast<int>(*v.value<std::int64_t>());
      } else {
        spec.fit_ranges[key] = range(v, "study.fit." + key, origin);
      }
    }
  }
  if (const toml::node* n = st->get("fss")) {
    const auto* t = n->as_table();
    if (!t) throw InputError(fmt::format("{}: study.fss must be a table ([study.fss])", where(origin, *n)));
    const std::vector<std::string> allowed = {"a_range", "b_range", "bootstrap", "rates"};
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        throw InputError(fmt::format("{}: unknown key 'study.fss.{}'{}", where(origin, v), key, suggest(key, allowed)));
      if (key == "bootstrap") {
        if (!v.is_integer() || *v.value<std::int64_t>() < 0 || *v.value<std::int64_t>() > 100000)
          throw InputError(fmt::format("{}: study.fss.bootstrap must be an integer in [0, 100000]", where(origin, v)));
        spec.fss_bootstrap = static_cast<int>(*v.value<std::int64_t>());
      } else if (key == "rates") {
        spec.fss_rates = range(v, "study.fss.rates", origin);
      } else {
        const std::vector<double> r = numberList(v, "study.fss." + key, origin);
        if (r.size() != 2 || !(r[1] > r[0]))
          throw InputError(fmt::format("{}: study.fss.{} must be [lo, hi] with lo < hi", where(origin, v), key));
        (key == "a_range" ? spec.fss_a_lo : spec.fss_b_lo) = r[0];
        (key == "a_range" ? spec.fss_a_hi : spec.fss_b_hi) = r[1];
      }
    }
  }
  if (const toml::node* n = st->get("collapse")) {
    const auto* t = n->as_table();
    if (!t) throw InputError(fmt::format("{}: study.collapse must be a table ([study.collapse])", where(origin, *n)));
    const std::vector<std::string> allowed = {"cv_floor", "h_floor"};
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        throw InputError(fmt::format("{}: unknown key 'study.collapse.{}'{}", where(origin, v), key, suggest(key, allowed)));
      const double f = number(v, "study.collapse." + key, origin);
      if (!(f > 0 && f < 1)) throw InputError(fmt::format("{}: study.collapse.{} must lie in (0, 1)", where(origin, v), key));
      (key == "cv_floor" ? spec.cv_floor : spec.h_floor) = f;
    }
  }

  // Rates high → low, with their budgets.
  std::vector<std::size_t> order(rates_given.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return rates_given[a] > rates_given[b]; });
  for (std::size_t i : order) spec.rates.push_back(rates_given[i]);

  spec.base_toml = spec.base.toToml();
  for (std::size_t size_index = 0; size_index < spec.sizes.size(); ++size_index)
    for (const auto seed : spec.seeds) {
      const std::int64_t n = spec.sizes[size_index];
      StudyChain chain;
      chain.n = n;
      chain.seed = seed;
      const std::string chain_dir = fmt::format("N{}_seed{}", n, seed);
      for (std::size_t k = 0; k < order.size(); ++k) {
        const std::size_t i = order[k];
        if (rates_given[i] < lowest[size_index] * (1 - 1e-9)) continue;
        StudyPoint p;
        p.n = n;
        p.seed = seed;
        p.rate = rates_given[i];
        p.strain = strains[i];
        p.warmup_strain = chain.points.empty() && std::isfinite(first_warmup) ? first_warmup : warmups[i];
        p.chain = static_cast<int>(spec.chains.size());
        p.position = static_cast<int>(chain.points.size());
        p.dir = chain_dir + "/rate" + rateLabel(p.rate);
        p.from_dir = chain.points.empty() ? "" : spec.points.back().dir;
        p.overrides = {fmt::format("system.n={}", n), fmt::format("system.seed={}", seed),
                       fmt::format("shear.rate={:.17g}", p.rate), fmt::format("run.warmup_strain={:.17g}", p.warmup_strain),
                       fmt::format("run.strain={:.17g}", p.strain)};
        if (snapshots[i] != spec.base.snapshot_every)
          p.overrides.push_back(fmt::format("output.snapshot_every={:.17g}", snapshots[i]));
        p.config = spec.base;
        for (const auto& o : p.overrides) applyOverride(p.config, o);
        try {
          p.config.validate();
        } catch (const InputError& e) {
          throw InputError(fmt::format("{}: point {}: {}", origin, p.dir, e.what()));
        }
        chain.points.push_back(static_cast<int>(spec.points.size()));
        spec.points.push_back(std::move(p));
      }
      if (chain.points.empty())
        throw InputError(fmt::format("{}: size {} has no rate at or above its study.lowest_rates entry {}", origin, n,
                                     lowest[size_index]));
      spec.chains.push_back(std::move(chain));
    }
  return spec;
}

StudySpec loadStudyFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot read study file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return parseStudy(ss.str(), path);
}

}  // namespace jamflow::study
