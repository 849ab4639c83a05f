// jamflow._jamflow: the Python package's compiled part (pybind11). Binds the library's level-independent
// interface — Simulation (simulation.hpp), the config table, the Lees–Edwards box, and the analysis functions
// the engine itself uses — without rewriting any of it. Arrays in and out are numpy float64/int64 copies (the
// engine's storage is structure-of-arrays in a spatially sorted order, so no (N, 3) view of it exists).
// The GIL is released while a Simulation steps; Ctrl-C (SIGINT) stops it at the next check, state intact.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <omp.h>

#include <csignal>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "jamflow/analysis/heterogeneity.hpp"
#include "jamflow/analysis/order_parameters.hpp"
#include "jamflow/analysis/pair_correlation.hpp"
#include "jamflow/analysis/pairs.hpp"
#include "jamflow/box.hpp"
#include "jamflow/build_info.hpp"
#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/run.hpp"
#include "jamflow/simulation.hpp"
#include "jamflow/thread_model.hpp"
#include "version.hpp"  // app/: the version and commit, generated at build time (cmake/GitCommit.cmake)

namespace py = pybind11;
using jamflow::LeesEdwardsBox;
using jamflow::Simulation;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

template <class T>
py::array_t<T> toNumpy(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owned->data(), free_when_done);
}

// An (N, 3) array's columns.
void columns(const Array& a, const char* name, std::vector<double>& x, std::vector<double>& y, std::vector<double>& z) {
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error(std::string(name) + " must have shape (N, 3)");
  const auto n = static_cast<std::size_t>(a.shape(0));
  const auto r = a.unchecked<2>();
  x.resize(n);
  y.resize(n);
  z.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = r(static_cast<py::ssize_t>(i), 0);
    y[i] = r(static_cast<py::ssize_t>(i), 1);
    z[i] = r(static_cast<py::ssize_t>(i), 2);
  }
}

// Columns back into an (N, 3) array.
py::array_t<double> fromColumns(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z) {
  std::vector<double> out(3 * x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    out[3 * i] = x[i];
    out[3 * i + 1] = y[i];
    out[3 * i + 2] = z[i];
  }
  return toNumpy(std::move(out), {static_cast<py::ssize_t>(x.size()), 3});
}

LeesEdwardsBox makeBox(double length, double strain, double rate) {
  if (!(length > 0.0)) throw py::value_error("box: length must be > 0");
  LeesEdwardsBox box(length, rate);
  box.setStrain(strain);
  return box;
}

// Puts back the process's SIGINT and SIGTERM handlers (Python's) when it goes out of scope.
struct SignalHandlersKept {
  SignalHandlersKept() : sigint(std::signal(SIGINT, SIG_DFL)), sigterm(std::signal(SIGTERM, SIG_DFL)) {}
  ~SignalHandlersKept() {
    std::signal(SIGINT, sigint);
    std::signal(SIGTERM, sigterm);
  }
  SignalHandlersKept(const SignalHandlersKept&) = delete;
  SignalHandlersKept& operator=(const SignalHandlersKept&) = delete;
  void (*sigint)(int);
  void (*sigterm)(int);
};

jamflow::Config makeConfig(const std::string& path, const std::vector<std::string>& overrides) {
  jamflow::Config cfg;
  if (!path.empty()) cfg = jamflow::loadConfigFile(path);
  for (const auto& o : overrides) jamflow::applyOverride(cfg, o);
  cfg.validate();
  return cfg;
}

}  // namespace

PYBIND11_MODULE(_jamflow, m) {
  m.doc() = "jamflow's engine and analysis functions (compiled part; use the jamflow package)";
  py::register_exception<jamflow::NumericalError>(m, "NumericalError", PyExc_FloatingPointError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const jamflow::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  m.attr("__version__") = jamflow::cli::version();
  m.def("version", [] { return std::string("jamflow ") + jamflow::cli::version() + " (commit " + jamflow::cli::gitCommit() + ")"; },
        "The first line of `jamflow --version`: version and commit.");
  m.def("build_info", &jamflow::describeBuild, "The second line of `jamflow --version`: the library copy and its kernel.");
  m.def("set_threads", [](int threads) {
    if (threads < 1) throw py::value_error("threads must be >= 1");
    omp_set_num_threads(threads);
  }, py::arg("threads"), "OpenMP threads of this process's engine calls.");
  m.def("useful_threads", [](std::int64_t n) { return jamflow::usefulThreads(n, std::max(1, omp_get_num_procs())); },
        py::arg("n"), "The threads the model says pay at this N on this machine's cores (thread_model.hpp).");
  m.def("config_keys_help", &jamflow::configKeysHelp, "Every config key with its meaning, unit and default.");
  m.def("resolved_config", [](const std::string& path, const std::vector<std::string>& overrides) {
    return makeConfig(path, overrides).toToml();
  }, py::arg("path"), py::arg("overrides"), "The resolved config TOML of a file (or '') and section.key=value overrides.");
  m.def("thermo_fields", [] {
    std::vector<std::string> names;
    for (const auto& f : jamflow::kThermoFields) names.emplace_back(f.csv);
    return names;
  }, "The thermo.csv columns, in order.");

  // `jamflow run` in-process: the same function, the same files. Its SIGINT/SIGTERM handlers (checkpoint, then
  // exit code 130/143) replace Python's for the call and are put back after it.
  m.def("run_command", [](const std::string& directory, const std::string& config_path,
                          const std::vector<std::string>& overrides, const std::string& from_dir, int threads,
                          bool resume, bool force, bool quiet) {
    jamflow::RunOptions o;
    o.output_dir = directory;
    o.config_path = config_path;
    o.overrides = overrides;
    o.from_dir = from_dir;
    o.threads = threads;
    o.resume = resume;
    o.force = force;
    o.quiet = quiet;
    const SignalHandlersKept kept;
    py::gil_scoped_release release;
    return jamflow::runCommand(o);
  }, py::arg("directory"), py::arg("config_path"), py::arg("overrides"), py::arg("from_dir"), py::arg("threads"),
     py::arg("resume"), py::arg("force"), py::arg("quiet"));

  py::class_<Simulation>(m, "Simulation")
      .def(py::init([](const std::string& path, const std::vector<std::string>& overrides, bool quiet) {
             const jamflow::Config cfg = makeConfig(path, overrides);
             py::gil_scoped_release release;
             return std::make_unique<Simulation>(cfg, quiet);
           }),
           py::arg("path"), py::arg("overrides"), py::arg("quiet") = true)
      .def_static("from_run", [](const std::string& dir) {
        py::gil_scoped_release release;
        return Simulation::fromRun(dir);
      }, py::arg("dir"))
      .def("config_toml", [](const Simulation& s) { return s.config().toToml(); })
      .def_property_readonly("step", &Simulation::step)
      .def_property_readonly("total_steps", &Simulation::totalSteps)
      .def("steps_for_strain", &Simulation::stepsForStrain, py::arg("strain"))
      .def("run", [](Simulation& s, std::int64_t steps, const std::function<bool(std::int64_t)>& progress,
                     std::int64_t check_every) {
        bool interrupted = false;
        std::int64_t done = 0;
        {
          py::gil_scoped_release release;
          done = s.run(steps, [&](std::int64_t step) {
            py::gil_scoped_acquire acquire;
            if (PyErr_CheckSignals() != 0) {
              interrupted = true;
              return false;
            }
            return progress ? progress(step) : true;
          }, check_every);
        }
        if (interrupted) throw py::error_already_set();
        return done;
      }, py::arg("steps"), py::arg("progress") = nullptr, py::arg("check_every") = 100)
      .def("rows", [](const Simulation& s) {
        std::vector<double> flat = s.samples();
        const auto n = static_cast<py::ssize_t>(flat.size() / jamflow::ThermoSample::kFields);
        return toNumpy(std::move(flat), {n, jamflow::ThermoSample::kFields});
      })
      .def("thermo_csv", &Simulation::thermoCsv)
      .def_property_readonly("size", &Simulation::size)
      .def("ids", [](const Simulation& s) { return toNumpy(s.ids(), {static_cast<py::ssize_t>(s.size())}); })
      .def("positions", [](const Simulation& s) { return toNumpy(s.positions(), {static_cast<py::ssize_t>(s.size()), 3}); })
      .def("velocities", [](const Simulation& s) { return toNumpy(s.velocities(), {static_cast<py::ssize_t>(s.size()), 3}); })
      .def("diameters", [](const Simulation& s) { return toNumpy(s.diameters(), {static_cast<py::ssize_t>(s.size())}); })
      .def_property_readonly("box_length", &Simulation::boxLength)
      .def_property_readonly("strain", &Simulation::strain)
      .def_property_readonly("offset", &Simulation::offset)
      .def_property_readonly("shear_rate", &Simulation::shearRate)
      .def_property_readonly("time", &Simulation::time)
      .def("checkpoint", [](Simulation& s, const std::string& dir) {
        py::gil_scoped_release release;
        s.checkpoint(dir);
      }, py::arg("dir"));

  m.def("min_image", [](const Array& d, double length, double strain, double rate) {
    std::vector<double> x, y, z;
    columns(d, "separations", x, y, z);
    const LeesEdwardsBox box = makeBox(length, strain, rate);
    for (std::size_t i = 0; i < x.size(); ++i) {
      double dvx = 0.0;
      box.minImage(x[i], y[i], z[i], dvx);
    }
    return fromColumns(x, y, z);
  }, py::arg("separations"), py::arg("length"), py::arg("strain"), py::arg("rate"));

  m.def("wrap", [](const Array& positions, double length, double strain, double rate) {
    std::vector<double> x, y, z;
    columns(positions, "positions", x, y, z);
    const LeesEdwardsBox box = makeBox(length, strain, rate);
    for (std::size_t i = 0; i < x.size(); ++i) {
      std::int32_t ix = 0, iy = 0, iz = 0;
      box.wrapPeculiar(x[i], y[i], z[i], ix, iy, iz);
    }
    return fromColumns(x, y, z);
  }, py::arg("positions"), py::arg("length"), py::arg("strain"), py::arg("rate"));

  m.def("neighbor_pairs", [](const Array& positions, double length, double strain, double rate, double cutoff) {
    std::vector<double> x, y, z;
    columns(positions, "positions", x, y, z);
    const LeesEdwardsBox box = makeBox(length, strain, rate);
    jamflow::analysis::PairList p;
    {
      py::gil_scoped_release release;
      try {
        p = jamflow::analysis::pairsWithin(x, y, z, box, cutoff);
      } catch (const std::invalid_argument& e) {
        throw jamflow::InputError(e.what());
      }
    }
    const auto n = static_cast<py::ssize_t>(p.size());
    std::vector<std::int64_t> ij(2 * p.size());
    std::vector<double> d(3 * p.size());
    for (std::size_t k = 0; k < p.size(); ++k) {
      ij[2 * k] = static_cast<std::int64_t>(p.i[k]);
      ij[2 * k + 1] = static_cast<std::int64_t>(p.j[k]);
      d[3 * k] = p.dx[k];
      d[3 * k + 1] = p.dy[k];
      d[3 * k + 2] = p.dz[k];
    }
    return py::make_tuple(toNumpy(std::move(ij), {n, 2}), toNumpy(std::move(d), {n, 3}), toNumpy(std::move(p.r), {n}));
  }, py::arg("positions"), py::arg("length"), py::arg("strain"), py::arg("rate"), py::arg("cutoff"));

  m.def("mobility", [](const Array& velocities) {
    std::vector<double> x, y, z;
    columns(velocities, "velocities", x, y, z);
    return toNumpy(jamflow::analysis::mobility(x, y, z), {static_cast<py::ssize_t>(x.size())});
  }, py::arg("velocities"));

  m.def("order_parameters", [](const Array& positions, double length, double strain, double rate, double q6_cutoff) {
    std::vector<double> x, y, z;
    columns(positions, "positions", x, y, z);
    jamflow::analysis::OrderOptions opt;
    opt.q6_cutoff = q6_cutoff;
    const LeesEdwardsBox box = makeBox(length, strain, rate);
    try {
      const auto o = jamflow::analysis::orderParameters(x, y, z, box, opt);
      py::dict d;
      d["q6"] = o.q6;
      d["bonds"] = o.bonds;
      d["layering"] = o.layering;
      d["layer_spacing"] = o.layer_spacing;
      return d;
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
  }, py::arg("positions"), py::arg("length"), py::arg("strain"), py::arg("rate"), py::arg("q6_cutoff") = 1.2);

  py::class_<jamflow::analysis::HrAccumulator>(m, "HrAccumulator")
      .def(py::init<double, double>(), py::arg("bin"), py::arg("r_min"))
      .def("add", [](jamflow::analysis::HrAccumulator& acc, const Array& positions, const Array& velocities,
                     double length, double strain, double rate) {
        std::vector<double> x, y, z, vx, vy, vz;
        columns(positions, "positions", x, y, z);
        columns(velocities, "velocities", vx, vy, vz);
        if (vx.size() != x.size()) throw py::value_error("positions and velocities differ in length");
        const LeesEdwardsBox box = makeBox(length, strain, rate);
        jamflow::analysis::HrOptions opt;
        opt.bin = acc.bin();
        py::gil_scoped_release release;
        const std::vector<double> w = jamflow::analysis::mobilityFluctuation(jamflow::analysis::mobility(vx, vy, vz));
        acc.add(jamflow::analysis::pairHistogram(x, y, z, w, box, opt));
      }, py::arg("positions"), py::arg("velocities"), py::arg("length"), py::arg("strain"), py::arg("rate"))
      .def_property_readonly("snapshots", &jamflow::analysis::HrAccumulator::snapshots)
      .def("table", [](const jamflow::analysis::HrAccumulator& acc) {
        auto t = acc.table();
        const auto n = static_cast<py::ssize_t>(t.size());
        py::dict d;
        d["r"] = toNumpy(std::move(t.r), {n});
        d["H"] = toNumpy(std::move(t.H), {n});
        d["pair_count"] = toNumpy(std::move(t.pair_count), {n});
        d["H_err"] = toNumpy(std::move(t.H_err), {n});
        return d;
      })
      .def("xi", [](const jamflow::analysis::HrAccumulator& acc) {
        const auto v = acc.xi();
        return py::make_tuple(v.mean, v.err);
      })
      .def("xi_zero", [](const jamflow::analysis::HrAccumulator& acc) {
        const auto v = acc.xiZero();
        return py::make_tuple(v.mean, v.err);
      });
}
