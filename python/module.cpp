// _urtrace: the C++ library's file-free functions for Python (python/urtrace/__init__.py is the
// package users import). Every long call runs with the GIL released; urtrace::Error arrives as
// urtrace.BadInputError (a ValueError), urtrace.InfeasibleError or urtrace.Error, with the
// library's message, its `field` and the CLI's `exit_code`.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "scenario_toml.hpp"
#include "urtrace/error.hpp"
#include "urtrace/export/torque_program.hpp"
#include "urtrace/export/trajectory_export.hpp"
#include "urtrace/io/run_directory.hpp"
#include "urtrace/report/report.hpp"
#include "urtrace/robot/kinematics.hpp"
#include "urtrace/robot/mjcf.hpp"
#include "urtrace/scenario/plan.hpp"
#include "urtrace/scenario/track.hpp"
#include "urtrace/scenario/tuning.hpp"

namespace py = pybind11;
using namespace urtrace;

namespace {

PyObject* g_error = nullptr;       // urtrace.Error
PyObject* g_bad_input = nullptr;   // urtrace.BadInputError(Error, ValueError)
PyObject* g_infeasible = nullptr;  // urtrace.InfeasibleError(Error)

void define_exceptions(py::module_& m) {
  g_error = PyErr_NewExceptionWithDoc(
      "urtrace.Error",
      "A failure urtrace reports: `field` (the setting, or ''), `exit_code` (the CLI's)",
      PyExc_Exception, nullptr);
  py::tuple bad_bases = py::make_tuple(py::handle(g_error), py::handle(PyExc_ValueError));
  g_bad_input = PyErr_NewExceptionWithDoc(
      "urtrace.BadInputError",
      "Bad input: the message names the file, field or value and the limit", bad_bases.ptr(),
      nullptr);
  g_infeasible = PyErr_NewExceptionWithDoc(
      "urtrace.InfeasibleError",
      "A well-formed request the robot cannot do (reach, limits, monotonicity)", g_error, nullptr);
  m.add_object("Error", py::handle(g_error));
  m.add_object("BadInputError", py::handle(g_bad_input));
  m.add_object("InfeasibleError", py::handle(g_infeasible));
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyObject* type = e.kind() == ErrorKind::BadInput     ? g_bad_input
                       : e.kind() == ErrorKind::Infeasible ? g_infeasible
                                                           : g_error;
      py::object exc = py::reinterpret_borrow<py::object>(type)(e.what());
      exc.attr("field") = e.field();
      exc.attr("exit_code") = e.exit_code();
      PyErr_SetObject(type, exc.ptr());
    }
  });
}

int resolved_threads(int threads) {
  if (threads < 0)
    throw_bad_setting("threads",
                      "threads must be at least 1 (0: every core), got " + std::to_string(threads));
  return threads > 0 ? threads : std::max(1, int(std::thread::hardware_concurrency()));
}

// ---- arrays --------------------------------------------------------------------------------

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// rows of `width` values from a 1-D (one row) or 2-D array; `name` for the error
std::vector<const double*> rows_of(const Array& a, py::ssize_t width, const std::string& name,
                                   bool& single) {
  single = a.ndim() == 1;
  if (!(a.ndim() == 1 || a.ndim() == 2) || a.shape(a.ndim() - 1) != width)
    throw_bad_setting(name, name + ": expected shape (" + std::to_string(width) + ",) or (N, " +
                                std::to_string(width) + "), got " +
                                std::string(py::str(py::cast(
                                    std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim())))));
  std::vector<const double*> rows;
  const py::ssize_t n = single ? 1 : a.shape(0);
  for (py::ssize_t i = 0; i < n; ++i) rows.push_back(a.data() + i * width);
  return rows;
}

Array make_array(std::vector<py::ssize_t> shape) {
  return Array(shape);
}

// ---- metrics, logs, results ----------------------------------------------------------------

py::dict log_arrays(const RolloutLog& log) {
  const auto& names = log_columns();
  const std::size_t c = names.size();
  py::dict columns;
  for (std::size_t k = 0; k < c; ++k) {
    Array a = make_array({py::ssize_t(log.rows)});
    auto v = a.mutable_unchecked<1>();
    for (int i = 0; i < log.rows; ++i) v(i) = log.values[std::size_t(i) * c + k];
    columns[py::str(names[k])] = a;
  }
  return columns;
}

Array log_matrix(const RolloutLog& log) {
  const py::ssize_t c = py::ssize_t(log_columns().size());
  Array a = make_array({py::ssize_t(log.rows), c});
  std::copy(log.values.begin(), log.values.begin() + std::ptrdiff_t(log.rows) * c,
            a.mutable_data());
  return a;
}

// a run directory written whole under its lock, as the CLI writes it
template <class Write>
void write_run_directory(const std::filesystem::path& dir, const std::string& command,
                         Write&& write) {
  py::gil_scoped_release release;
  RunDirectory lock(dir, command, "dir");
  write();
  lock.commit();
}

// ---- progress: a Python callback, Ctrl-C --------------------------------------------------

// Calls the user's on_progress (GIL taken) after every generation; a true return, an exception
// or a pending Ctrl-C stops the tuning after that generation. rethrow() raises what stopped it.
class ProgressHook {
 public:
  explicit ProgressHook(py::object callback) : callback_(std::move(callback)) {}

  std::function<void(const tune::Progress&)> function() {
    return [this](const tune::Progress& p) {
      py::gil_scoped_acquire gil;
      if (error_) return;
      try {
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (!callback_.is_none()) {
          const py::object r = callback_(p);
          const int truth = PyObject_IsTrue(r.ptr());  // any true value, as Python's `if`
          if (truth < 0) throw py::error_already_set();
          if (truth) stop_ = true;
        }
      } catch (...) {
        error_ = std::current_exception();
        stop_ = true;
      }
    };
  }
  const std::atomic<bool>* stop() const { return &stop_; }
  void rethrow() {
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  py::object callback_;
  std::atomic<bool> stop_{false};
  std::exception_ptr error_;  // the callback's exception (or KeyboardInterrupt), GIL taken
};

struct AlgorithmArgs {
  std::optional<std::string> algorithm;
  std::optional<int> np, generations;
  std::optional<double> cr, f;
  std::optional<long long> seed;
  int threads = 0;
  std::optional<double> target_fitness;
  double max_seconds = 0;
  int stall_generations = 0;
  double stall_tolerance = 1e-3;
  std::optional<std::string> checkpoint;
  bool resume = false;
};

void apply_algorithm_args(const AlgorithmArgs& a, tune::TuningRequest& r) {
  tune::AlgorithmSettings& s = r.settings;
  if (a.np) s.np = *a.np;
  if (a.generations) s.generations = *a.generations;
  if (a.cr) s.cr = *a.cr;
  if (a.f) s.f = *a.f;
  if (a.seed) {
    if (*a.seed < 0)
      throw_bad_setting("seed", "seed must not be negative, got " + std::to_string(*a.seed));
    s.seed = std::uint64_t(*a.seed);
  }
  r.threads = resolved_threads(a.threads);
  if (a.target_fitness) r.criteria.target_fitness = *a.target_fitness;
  r.criteria.max_seconds = a.max_seconds;
  r.criteria.stall_generations = a.stall_generations;
  r.criteria.stall_tolerance = a.stall_tolerance;
  if (a.checkpoint) r.checkpoint = *a.checkpoint;
  r.resume = a.resume;
}

// ---- gain tuning ---------------------------------------------------------------------------

struct GainArgs {
  std::optional<std::string> controller, fitness;
  std::optional<std::vector<std::string>> params;
  std::optional<std::pair<double, double>> bounds;
  bool include_scenario_gains = false;
  std::optional<std::string> robust;
  int ensemble = 8;
  long long ensemble_seed = 1;
  int holdout = 16;
  std::optional<long long> holdout_seed;
};

GainTuningRequest gain_request(const Scenario& s, const GainArgs& g,
                               const std::optional<std::string>& algorithm) {
  if (algorithm) (void)tune::parse_algorithm(*algorithm);
  std::optional<ControllerKind> controller;
  if (g.controller) controller = parse_controller_kind(*g.controller);
  GainTuningRequest r = gain_tuning_request(s, algorithm.value_or(""), controller);
  if (g.fitness) r.fitness = parse_fitness(*g.fitness);
  if (g.params) {
    r.space.params.clear();
    for (const std::string& p : *g.params) r.space.params.push_back(parse_gain(p));
  }
  if (g.bounds) r.space.bounds = uniform_gain_bounds(g.bounds->first, g.bounds->second);
  r.space.include_base = g.include_scenario_gains;
  if (g.robust) {
    if (g.ensemble_seed < 0 || (g.holdout_seed && *g.holdout_seed < 0))
      throw_bad_setting("ensemble_seed", "ensemble_seed and holdout_seed must not be negative");
    std::optional<std::uint64_t> holdout_seed;
    if (g.holdout_seed) holdout_seed = std::uint64_t(*g.holdout_seed);
    r.robust = robust_tuning(*g.robust, g.ensemble, std::uint64_t(g.ensemble_seed), g.holdout,
                             holdout_seed);
  }
  return r;
}

struct TuneResult {
  GainTuningResult result;
  ControllerKind controller = ControllerKind::Pdc;
  std::string fitness;
};

/// The batch evaluator: the problem `tune` would tune, evaluated on urtrace's pool.
class Evaluator {
 public:
  Evaluator(const Scenario& scenario, const GainArgs& args, int threads)
      : scenario_(((void)resolved_threads(threads), scenario)),
        request_(gain_request(scenario_, args, std::nullopt)),
        prepared_(prepare_track(scenario_, request_.controller)),
        space_(tuning_space(scenario_, request_)),
        problem_(scenario_, prepared_, request_.fitness, space_, request_.robust),
        pool_(resolved_threads(threads)) {
    request_.space.validate();
  }

  std::size_t dimension() const { return space_.dimension(); }
  std::vector<std::pair<double, double>> bounds() const {
    const tune::Bounds b = space_.box();
    std::vector<std::pair<double, double>> out;
    for (std::size_t i = 0; i < b.lower.size(); ++i) out.emplace_back(b.lower[i], b.upper[i]);
    return out;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const std::string& p : space_.param_names())
      for (int j = 1; j <= 6; ++j) n.push_back(p + std::to_string(j));
    return n;
  }
  int threads() const { return pool_.workers(); }
  long evaluations() const { return evaluations_; }
  int parts() const { return problem_.parts(); }
  const char* fitness() const { return to_string(request_.fitness); }
  const char* controller() const { return to_string(request_.controller); }
  Gains gains(const Array& x) const {
    bool single = false;
    const auto rows = rows_of(x, py::ssize_t(dimension()), "x", single);
    if (!single) throw_bad_setting("x", "x: one decision vector, not a batch");
    return space_.gains_from(rows[0]);
  }
  Array evaluate(const Array& xs) {
    bool single = false;
    const auto rows = rows_of(xs, py::ssize_t(dimension()), "X", single);
    std::vector<tune::Vector> batch;
    for (const double* r : rows) batch.emplace_back(r, r + dimension());
    std::vector<double> fitness(batch.size());
    {
      py::gil_scoped_release release;
      // one batch at a time on the pool: Python threads may call this together
      const std::lock_guard<std::mutex> lock(mutex_);
      pool_.evaluate(problem_, batch, fitness);
      evaluations_ = pool_.evaluations();
    }
    Array out = make_array({py::ssize_t(fitness.size())});
    std::copy(fitness.begin(), fitness.end(), out.mutable_data());
    return out;
  }

 private:
  Scenario scenario_;
  GainTuningRequest request_;
  TrackingModel prepared_;
  GainSpace space_;
  GainTuningProblem problem_;
  tune::ThreadPoolEvaluator pool_;
  std::mutex mutex_;                  // one batch at a time
  std::atomic<long> evaluations_{0};  // read without waiting for a batch
};

// ---- kinematics ----------------------------------------------------------------------------

BaseFrame parse_frame(const std::string& frame) {
  if (frame == "base") return BaseFrame::Base;
  if (frame == "base_link") return BaseFrame::BaseLink;
  throw_bad_setting("frame", "frame must be base or base_link, got '" + frame + "'");
}

py::tuple py_fk(const Array& q, const std::string& robot, const std::string& frame) {
  const RobotModel& model = robot_model(robot);
  const BaseFrame f = parse_frame(frame);
  bool single = false;
  const auto rows = rows_of(q, 6, "q", single);
  const py::ssize_t n = py::ssize_t(rows.size());
  Array p = single ? make_array({3}) : make_array({n, 3});
  Array R = single ? make_array({3, 3}) : make_array({n, 3, 3});
  double* pd = p.mutable_data();
  double* Rd = R.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    const Joints qi(rows[std::size_t(i)]);
    if (!qi.allFinite()) throw_bad_setting("q", "q: row " + std::to_string(i) + " is not finite");
    const Pose pose = pose_in_frame(forward_kinematics(model, qi), f);
    for (int k = 0; k < 3; ++k) pd[3 * i + k] = pose.p[k];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Rd[9 * i + 3 * r + c] = pose.R(r, c);
  }
  return py::make_tuple(p, R);
}

py::dict py_ik(const Array& poses, const std::string& robot, std::optional<Joints> seed, bool rpy,
               const std::string& frame) {
  const RobotModel& model = robot_model(robot);
  const BaseFrame f = parse_frame(frame);
  bool single = false;
  const auto rows = rows_of(poses, 6, "pose", single);
  const py::ssize_t n = py::ssize_t(rows.size());
  Array q = single ? make_array({6}) : make_array({n, 6});
  double* qd = q.mutable_data();
  py::list status, reason, solutions;
  IkOptions options;
  options.seed = seed;
  for (py::ssize_t i = 0; i < n; ++i) {
    const double* r = rows[std::size_t(i)];
    Pose pose;
    pose.p = Vec3(r[0], r[1], r[2]);
    const Vec3 angles(r[3], r[4], r[5]);
    pose.R = rpy ? rotation_from_rpy(angles) : rotation_from_rotvec(angles);
    pose = pose_from_frame(pose, f);
    const IkResult result = inverse_kinematics(model, pose, options);
    Array all = make_array({py::ssize_t(result.count), 6});
    for (int s = 0; s < result.count; ++s)
      for (int j = 0; j < 6; ++j)
        all.mutable_data()[6 * s + j] = result.solutions[std::size_t(s)].q[j];
    for (int j = 0; j < 6; ++j) qd[6 * i + j] = result.count > 0 ? result.solutions[0].q[j] : NAN;
    status.append(to_string(result.status));
    reason.append(result.reason);
    solutions.append(all);
  }
  py::dict out;
  out["q"] = q;
  out["status"] = single ? status[0] : py::object(status);
  out["reason"] = single ? reason[0] : py::object(reason);
  out["solutions"] = single ? solutions[0] : py::object(solutions);
  return out;
}

}  // namespace

PYBIND11_MODULE(_urtrace, m) {
  m.doc() = "urtrace's C++ library (import the package urtrace, not this module)";
  install_mujoco_message_handlers();
  define_exceptions(m);

  // ---- scenarios ----
  py::class_<Scenario>(m, "_Scenario")
      .def_readonly("name", &Scenario::name)
      .def_readonly("description", &Scenario::description)
      .def_readonly("source", &Scenario::source)
      .def_readonly("text", &Scenario::text)
      .def_readonly("robot", &Scenario::robot)
      .def_readonly("has_contour", &Scenario::has_contour)
      .def_readonly("has_plan", &Scenario::has_plan)
      .def_readonly("has_uncertainty", &Scenario::has_uncertainty)
      .def_property_readonly("controller",
                             [](const Scenario& s) { return to_string(s.controller); })
      .def("document", &python::scenario_document)
      .def("effective", [](const Scenario& s) { return python::json_to_python(nlohmann::json(s)); })
      .def("edit", &python::edit_scenario)
      .def("with_document", &python::scenario_with_document)
      .def("reparse", &python::reparse_scenario);
  m.def("_load_scenario", &load_scenario);
  m.def("_parse_scenario", &parse_scenario);
  m.def("_scenario_from_text",
        [](const std::string& text, const std::string& source, const std::string& name) {
          Scenario s;  // only its source and name matter to reparse_scenario
          s.source = source;
          s.name = name;
          return python::reparse_scenario(s, text);
        });
  m.def("builtin_scenarios", &builtin_scenarios);

  // ---- gains, metrics, logs ----
  py::class_<Gains>(m, "Gains")
      .def(py::init([](const Joints& kp, const Joints& kd, const Joints& ki) {
             return Gains{kp, kd, ki};
           }),
           py::arg("kp"), py::arg("kd"), py::arg("ki"))
      .def_readwrite("kp", &Gains::kp)
      .def_readwrite("kd", &Gains::kd)
      .def_readwrite("ki", &Gains::ki)
      .def("to_toml",
           [](const Gains& g, const std::string& controller) {
             return gains_to_toml(g, parse_controller_kind(controller));
           })
      .def("__repr__",
           [](const Gains& g) {
             return "Gains(kp=" + paper_layout(g.kp) + ", kd=" + paper_layout(g.kd) +
                    ", ki=" + paper_layout(g.ki) + ")";
           })
      .def(py::pickle([](const Gains& g) { return py::make_tuple(g.kp, g.kd, g.ki); },
                      [](const py::tuple& t) {
                        return Gains{t[0].cast<Joints>(), t[1].cast<Joints>(), t[2].cast<Joints>()};
                      }));
  m.def("load_gains_file", [](const std::string& path) { return load_gains_file(path); });

  py::class_<Metrics>(m, "Metrics")
      .def_readonly("iae", &Metrics::iae)
      .def_readonly("ise", &Metrics::ise)
      .def_readonly("msdae", &Metrics::msdae)
      .def_readonly("ec_max_m", &Metrics::ec_max_m)
      .def_readonly("ec_mean_m", &Metrics::ec_mean_m)
      .def_readonly("ec_std_m", &Metrics::ec_std_m)
      .def_readonly("tau_mean_abs_Nm", &Metrics::tau_mean_abs_Nm)
      .def_readonly("joint_speed_max_rad_s", &Metrics::joint_speed_max_rad_s)
      .def_readonly("tracking_error_max_rad", &Metrics::tracking_error_max_rad)
      .def_readonly("steps", &Metrics::steps)
      .def("to_dict", [](const Metrics& x) { return python::json_to_python(nlohmann::json(x)); })
      .def("__repr__", [](const Metrics& x) {
        char text[160];
        std::snprintf(text, sizeof text, "Metrics(ec_max_m=%.6g, iae=%.6g, ise=%.6g, msdae=%.6g)",
                      x.ec_max_m, x.iae, x.ise, x.msdae);
        return std::string(text);
      });
  m.def("log_columns", &log_columns);

  // ---- track ----
  py::class_<TrackResult>(m, "_TrackResult")
      .def_property_readonly("metrics", [](const TrackResult& r) { return r.run.result.metrics; })
      .def_property_readonly("status",
                             [](const TrackResult& r) { return to_string(r.run.result.status); })
      .def_property_readonly("detail", [](const TrackResult& r) { return r.run.result.detail; })
      .def_property_readonly("end_time_s",
                             [](const TrackResult& r) { return r.run.result.end_time_s; })
      .def_property_readonly("wall_s", [](const TrackResult& r) { return r.run.wall_s; })
      .def_property_readonly("gains", [](const TrackResult& r) { return r.gains; })
      .def_property_readonly("summary",
                             [](const TrackResult& r) { return python::json_to_python(r.summary); })
      .def("log_columns", [](const TrackResult& r) { return log_arrays(r.run.log); })
      .def("log_matrix", [](const TrackResult& r) { return log_matrix(r.run.log); })
      .def("write", [](const TrackResult& r, const std::filesystem::path& dir) {
        write_run_directory(dir, "track", [&] { write_track(dir, r); });
      });
  m.def(
      "_track",
      [](const Scenario& s, std::optional<std::string> controller, std::optional<Gains> gains,
         std::string gains_source, int ensemble, long long ensemble_seed, int threads) {
        TrackRequest r;
        if (controller) r.controller = parse_controller_kind(*controller);
        r.gains = gains;
        r.gains_source = std::move(gains_source);
        if (ensemble < 0)
          throw_bad_setting("ensemble",
                            "ensemble must not be negative, got " + std::to_string(ensemble));
        if (ensemble_seed < 0)
          throw_bad_setting("ensemble_seed", "ensemble_seed must not be negative, got " +
                                                 std::to_string(ensemble_seed));
        r.ensemble = ensemble;
        r.ensemble_seed = std::uint64_t(ensemble_seed);
        r.threads = resolved_threads(threads);
        py::gil_scoped_release release;
        return track(s, r);
      },
      py::arg("scenario"), py::arg("controller"), py::arg("gains"), py::arg("gains_source"),
      py::arg("ensemble"), py::arg("ensemble_seed"), py::arg("threads"));

  // ---- tune ----
  py::class_<tune::Progress>(m, "Progress")
      .def_property_readonly("generation",
                             [](const tune::Progress& p) { return p.record.generation; })
      .def_property_readonly("evaluations",
                             [](const tune::Progress& p) { return p.record.evaluations; })
      .def_property_readonly("best", [](const tune::Progress& p) { return p.record.best; })
      .def_property_readonly("mean", [](const tune::Progress& p) { return p.record.mean; })
      .def_property_readonly("std", [](const tune::Progress& p) { return p.record.std; })
      .def_property_readonly("elapsed_s",
                             [](const tune::Progress& p) { return p.record.elapsed_s; })
      .def_readonly("generations", &tune::Progress::generations)
      .def_readonly("budget", &tune::Progress::budget)
      .def_readonly("evaluations_per_s", &tune::Progress::evaluations_per_s)
      .def_readonly("seconds_left", &tune::Progress::seconds_left)
      .def("__repr__", [](const tune::Progress& p) {
        char text[120];
        std::snprintf(text, sizeof text, "Progress(generation=%d/%d, best=%.6g)",
                      p.record.generation, p.generations, p.record.best);
        return std::string(text);
      });

  py::class_<TuneResult>(m, "_TuneResult")
      .def_property_readonly("gains", [](const TuneResult& r) { return r.result.gains; })
      .def_property_readonly("best_f",
                             [](const TuneResult& r) { return r.result.tuning.run.best_f; })
      .def_property_readonly("best_x",
                             [](const TuneResult& r) { return r.result.tuning.run.best_x; })
      .def_property_readonly("evaluations",
                             [](const TuneResult& r) { return r.result.tuning.run.evaluations; })
      .def_property_readonly("elapsed_s",
                             [](const TuneResult& r) { return r.result.tuning.run.elapsed_s; })
      .def_property_readonly("interrupted",
                             [](const TuneResult& r) { return r.result.interrupted(); })
      .def_property_readonly(
          "stop_reason",
          [](const TuneResult& r) { return to_string(r.result.tuning.run.stop_reason); })
      .def_property_readonly("stop_detail",
                             [](const TuneResult& r) { return r.result.tuning.run.stop_detail; })
      .def_property_readonly("hand_fitness",
                             [](const TuneResult& r) { return r.result.hand_fitness; })
      .def_property_readonly("warning", [](const TuneResult& r) { return r.result.warning; })
      .def_property_readonly("fitness", [](const TuneResult& r) { return r.fitness; })
      .def_property_readonly("controller",
                             [](const TuneResult& r) { return to_string(r.controller); })
      .def_property_readonly("threads", [](const TuneResult& r) { return r.result.tuning.threads; })
      .def_property_readonly(
          "algorithm",
          [](const TuneResult& r) { return python::json_to_python(r.result.tuning.algorithm); })
      .def_property_readonly("metrics",
                             [](const TuneResult& r) -> std::optional<Metrics> {
                               if (r.result.interrupted()) return std::nullopt;
                               return r.result.best.result.metrics;
                             })
      .def_property_readonly(
          "summary", [](const TuneResult& r) { return python::json_to_python(r.result.summary); })
      .def("history_csv",
           [](const TuneResult& r) { return tune::history_csv(r.result.tuning.run.history); })
      .def("history_columns",
           [](const TuneResult& r) {
             const auto& h = r.result.tuning.run.history;
             py::dict d;
             auto column = [&](const char* name, auto get) {
               Array a = make_array({py::ssize_t(h.size())});
               for (std::size_t i = 0; i < h.size(); ++i) a.mutable_data()[i] = double(get(h[i]));
               d[name] = a;
             };
             column("generation", [](const tune::GenerationRecord& g) { return g.generation; });
             column("evaluations", [](const tune::GenerationRecord& g) { return g.evaluations; });
             column("best", [](const tune::GenerationRecord& g) { return g.best; });
             column("mean", [](const tune::GenerationRecord& g) { return g.mean; });
             column("std", [](const tune::GenerationRecord& g) { return g.std; });
             column("elapsed_s", [](const tune::GenerationRecord& g) { return g.elapsed_s; });
             return d;
           })
      .def("log_columns", [](const TuneResult& r) { return log_arrays(r.result.best.log); })
      .def("log_matrix", [](const TuneResult& r) { return log_matrix(r.result.best.log); })
      .def("write", [](const TuneResult& r, const std::filesystem::path& dir) {
        write_run_directory(dir, "tune", [&] { write_tuning(dir, r.result, r.controller); });
      });

  py::class_<AlgorithmArgs>(m, "_AlgorithmArgs")
      .def(py::init<>())
      .def_readwrite("algorithm", &AlgorithmArgs::algorithm)
      .def_readwrite("np", &AlgorithmArgs::np)
      .def_readwrite("generations", &AlgorithmArgs::generations)
      .def_readwrite("cr", &AlgorithmArgs::cr)
      .def_readwrite("f", &AlgorithmArgs::f)
      .def_readwrite("seed", &AlgorithmArgs::seed)
      .def_readwrite("threads", &AlgorithmArgs::threads)
      .def_readwrite("target_fitness", &AlgorithmArgs::target_fitness)
      .def_readwrite("max_seconds", &AlgorithmArgs::max_seconds)
      .def_readwrite("stall_generations", &AlgorithmArgs::stall_generations)
      .def_readwrite("stall_tolerance", &AlgorithmArgs::stall_tolerance)
      .def_readwrite("checkpoint", &AlgorithmArgs::checkpoint)
      .def_readwrite("resume", &AlgorithmArgs::resume);
  py::class_<GainArgs>(m, "_GainArgs")
      .def(py::init<>())
      .def_readwrite("controller", &GainArgs::controller)
      .def_readwrite("fitness", &GainArgs::fitness)
      .def_readwrite("params", &GainArgs::params)
      .def_readwrite("bounds", &GainArgs::bounds)
      .def_readwrite("include_scenario_gains", &GainArgs::include_scenario_gains)
      .def_readwrite("robust", &GainArgs::robust)
      .def_readwrite("ensemble", &GainArgs::ensemble)
      .def_readwrite("ensemble_seed", &GainArgs::ensemble_seed)
      .def_readwrite("holdout", &GainArgs::holdout)
      .def_readwrite("holdout_seed", &GainArgs::holdout_seed);

  m.def("_tune",
        [](const Scenario& s, const GainArgs& g, const AlgorithmArgs& a, py::object on_progress) {
          GainTuningRequest r = gain_request(s, g, a.algorithm);
          apply_algorithm_args(a, r.tuning);
          ProgressHook hook(std::move(on_progress));
          r.tuning.on_progress = hook.function();
          r.tuning.stop = hook.stop();
          TuneResult out;
          out.controller = r.controller;
          out.fitness = to_string(r.fitness);
          {
            py::gil_scoped_release release;
            out.result = tune_gains(s, r);
          }
          hook.rethrow();
          return out;
        });

  py::class_<Evaluator>(m, "_Evaluator")
      .def(py::init<const Scenario&, const GainArgs&, int>(),
           py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("dimension", &Evaluator::dimension)
      .def_property_readonly("bounds", &Evaluator::bounds)
      .def_property_readonly("names", &Evaluator::names)
      .def_property_readonly("threads", &Evaluator::threads)
      .def_property_readonly("evaluations", &Evaluator::evaluations)
      .def_property_readonly("parts", &Evaluator::parts)
      .def_property_readonly("fitness", &Evaluator::fitness)
      .def_property_readonly("controller", &Evaluator::controller)
      .def("gains", &Evaluator::gains)
      .def("evaluate", &Evaluator::evaluate);

  // ---- plan ----
  py::class_<PlanOutput>(m, "_PlanResult")
      .def_property_readonly("status",
                             [](const PlanOutput& p) { return to_string(p.result.status); })
      .def_property_readonly("detail", [](const PlanOutput& p) { return p.result.detail; })
      .def_property_readonly("points",
                             [](const PlanOutput& p) {
                               Array a = make_array({py::ssize_t(p.result.points.size()), 3});
                               for (std::size_t i = 0; i < p.result.points.size(); ++i)
                                 for (int k = 0; k < 3; ++k)
                                   a.mutable_data()[3 * i + std::size_t(k)] = p.result.points[i][k];
                               return a;
                             })
      .def_property_readonly("q",
                             [](const PlanOutput& p) {
                               Array a = make_array({py::ssize_t(p.result.q.size()), 6});
                               for (std::size_t i = 0; i < p.result.q.size(); ++i)
                                 for (int k = 0; k < 6; ++k)
                                   a.mutable_data()[6 * i + std::size_t(k)] = p.result.q[i][k];
                               return a;
                             })
      .def_property_readonly("clearance_m",
                             [](const PlanOutput& p) { return p.result.clearance_m; })
      .def_property_readonly("length_m", [](const PlanOutput& p) { return p.result.length_m; })
      .def_property_readonly("min_clearance_m",
                             [](const PlanOutput& p) { return p.result.min_clearance_m; })
      .def_property_readonly("final_error_m",
                             [](const PlanOutput& p) { return p.result.final_error_m; })
      .def_readonly("interrupted", &PlanOutput::interrupted)
      .def_readonly("contour_toml", &PlanOutput::contour_toml)
      .def_property_readonly("summary",
                             [](const PlanOutput& p) { return python::json_to_python(p.summary); })
      .def("history_csv", [](const PlanOutput& p) { return tune::history_csv(p.history); })
      .def("write", [](const PlanOutput& p, const std::filesystem::path& dir) {
        write_run_directory(dir, "plan", [&] { write_plan(dir, p); });
      });
  m.def("_plan", [](const Scenario& s, std::optional<std::string> mode, bool tune,
                    const AlgorithmArgs& a, py::object on_progress) {
    PlanRequest r;
    if (mode) r.mode = parse_plan_mode(*mode);
    r.tune = tune;
    if (a.algorithm) r.tuning.settings.algorithm = tune::parse_algorithm(*a.algorithm);
    apply_algorithm_args(a, r.tuning);
    ProgressHook hook(std::move(on_progress));
    r.tuning.on_progress = hook.function();
    r.tuning.stop = hook.stop();
    PlanOutput out;
    {
      py::gil_scoped_release release;
      out = plan(s, r);
    }
    hook.rethrow();
    return out;
  });

  // ---- export ----
  py::class_<ExportSettings>(m, "ExportSettings")
      .def(py::init<>())
      .def_readwrite("robot_rate_hz", &ExportSettings::robot_rate_hz)
      .def_readwrite("speed_derating", &ExportSettings::speed_derating)
      .def_readwrite("accel_max_rad_s2", &ExportSettings::accel_max_rad_s2)
      .def_readwrite("jerk_max_rad_s3", &ExportSettings::jerk_max_rad_s3)
      .def_readwrite("torque_derating", &ExportSettings::torque_derating)
      .def_readwrite("payload_kg", &ExportSettings::payload_kg)
      .def_readwrite("payload_com_m", &ExportSettings::payload_com_m)
      .def_readwrite("tool_speed_max_m_s", &ExportSettings::tool_speed_max_m_s)
      .def_readwrite("time_scale", &ExportSettings::time_scale)
      .def_readwrite("lead_in_from_q", &ExportSettings::lead_in_from_q)
      .def_readwrite("lookahead_time_s", &ExportSettings::lookahead_time_s)
      .def_readwrite("servo_gain", &ExportSettings::servo_gain)
      .def_readwrite("knot_tolerance_rad", &ExportSettings::knot_tolerance_rad)
      .def_readwrite("movej_speed_rad_s", &ExportSettings::movej_speed_rad_s)
      .def_readwrite("movej_accel_rad_s2", &ExportSettings::movej_accel_rad_s2)
      .def_readwrite("start_tolerance_rad", &ExportSettings::start_tolerance_rad)
      .def_readwrite("rest_tolerance_rad_s", &ExportSettings::rest_tolerance_rad_s)
      .def_readwrite("check_substeps", &ExportSettings::check_substeps)
      .def_readwrite("joint_prefix", &ExportSettings::joint_prefix)
      .def_readwrite("program_name", &ExportSettings::program_name)
      .def_readwrite("ros_yaml_version", &ExportSettings::ros_yaml_version)
      .def_readwrite("topic", &ExportSettings::topic);
  py::class_<TorqueProgramSettings>(m, "TorqueProgramSettings")
      .def(py::init<>())
      .def_readwrite("torque_clamp", &TorqueProgramSettings::torque_clamp)
      .def_readwrite("error_bound_rad", &TorqueProgramSettings::error_bound_rad);
  py::class_<ExportResult>(m, "_ExportResult")
      .def_property_readonly("content", [](const ExportResult& r) { return py::bytes(r.content); })
      .def_property_readonly("format", [](const ExportResult& r) { return to_string(r.format); })
      .def_property_readonly(
          "summary", [](const ExportResult& r) { return python::json_to_python(r.summary); })
      .def("write", [](const ExportResult& r, const std::filesystem::path& out) {
        py::gil_scoped_release release;
        write_export(out, r);
      });
  m.def("_export", [](const std::filesystem::path& run, const std::string& format,
                      const std::string& trajectory, const ExportSettings& settings,
                      const TorqueProgramSettings& torque) {
    settings.validate();
    const ExportFormat f = parse_export_format(format);
    const TrajectoryChoice choice = parse_trajectory_choice(trajectory);
    py::gil_scoped_release release;
    if (f == ExportFormat::UrScriptTorque) {
      if (choice != TrajectoryChoice::Desired)
        throw_bad_setting("trajectory",
                          "trajectory: urscript-torque exports the run's controller, which tracks "
                          "the desired trajectory; leave trajectory out");
      return export_torque_program(run, settings, torque);
    }
    return export_trajectory(load_run(run, choice, settings), f, settings);
  });

  // ---- kinematics, report ----
  m.def("fk", &py_fk, py::arg("q"), py::arg("robot") = "ur5", py::arg("frame") = "base",
        "Flange positions [m] and rotation matrices for joint angles q [rad]: (6,) or (N, 6)");
  m.def("ik", &py_ik, py::arg("pose"), py::arg("robot") = "ur5", py::arg("seed") = py::none(),
        py::arg("rpy") = false, py::arg("frame") = "base",
        "Joint angles placing the flange at pose = x, y, z [m], rx, ry, rz (a rotation vector, or "
        "roll-pitch-yaw with rpy=True) [rad], (6,) or (N, 6): {q: the solution nearest the seed "
        "(NaN where unreachable), status, reason, solutions: every branch's}");
  m.def("report", [](const std::filesystem::path& dir) {
    report::ReportInfo info;
    {
      py::gil_scoped_release release;
      info = report::write_report(dir);
    }
    py::dict d;
    d["path"] = info.path;
    d["kind"] = to_string(info.kind);
    d["bytes"] = info.bytes;
    d["figures"] = info.figures;
    d["tables"] = info.tables;
    return d;
  });
}
