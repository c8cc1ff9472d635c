// difflock._core: the C++ library behind `import difflock` (python/difflock/__init__.py holds
// the documented API and turns these plain results into numpy arrays, dicts and Result).
//
// Every entry point does what the CLI command of the same name does, through the same library
// calls (sim::simulate_document, study::plan_sweep/probe_sweep/run_sweep, study::WholeStudy,
// driveline::model_json), so results are the CLI's bit for bit. The GIL is released while C++ runs;
// a Python controller takes it back for its own step only. difflock::InputError becomes
// difflock.InputError (a ValueError) with the CLI's message and the attributes file, line, key and
// problem.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "difflock/common/error.hpp"
#include "difflock/common/output_dir.hpp"
#include "difflock/driveline/model_json.hpp"
#include "difflock/python/python_controller.hpp"
#include "difflock/sim/metrics.hpp"
#include "difflock/sim/simulate_request.hpp"
#include "difflock/sim/simulation.hpp"
#include "difflock/study/sim_run.hpp"
#include "difflock/study/study.hpp"
#include "difflock/study/sweep.hpp"
#include "difflock/study/sweep_plan.hpp"
#include "difflock/study/thread_pool.hpp"
#include "difflock/study/whole_study.hpp"

namespace py = pybind11;

namespace difflock::python {
namespace {

using control::EcuInput;
using control::EcuOutput;

// A run spec crosses into Python (and to Dask workers) as a plain tuple:
// (label, scenario, controller, [(key, value), ...], trace_dir).
using SpecTuple = std::tuple<std::string, std::string, std::string,
                             std::vector<std::pair<std::string, std::string>>, std::string>;

SpecTuple to_tuple(const study::RunSpec& s) {
  std::vector<std::pair<std::string, std::string>> ov;
  ov.reserve(s.overrides.size());
  for (const auto& o : s.overrides)
    ov.emplace_back(o.key, o.value);
  return {s.label, s.scenario, s.controller, std::move(ov), s.trace_dir.string()};
}

study::RunSpec from_tuple(const SpecTuple& t) {
  study::RunSpec s{std::get<0>(t), std::get<1>(t), std::get<2>(t), {}, std::get<4>(t)};
  for (const auto& [k, v] : std::get<3>(t))
    s.overrides.push_back({k, v});
  return s;
}

std::vector<study::RunSpec> from_tuples(const std::vector<SpecTuple>& tuples) {
  std::vector<study::RunSpec> specs;
  specs.reserve(tuples.size());
  for (const auto& t : tuples)
    specs.push_back(from_tuple(t));
  return specs;
}

/// One run's result as it travels back: metrics.json text (nlohmann's shortest round-trip
/// numbers) and, for a run with a trace directory, the files it would write there.
using RunTuple = std::pair<std::string, std::vector<std::pair<std::string, std::string>>>;

/// Runs `specs` in the C++ thread pool (jobs threads; 0 = all cores) with the GIL released.
/// in_memory: trace files are returned instead of written (a Dask worker's specs point into
/// the client's staging directory). Ctrl-C in the main thread stops starting new runs and
/// raises KeyboardInterrupt once the runs in flight have finished.
std::vector<RunTuple> run_specs(const std::vector<study::RunSpec>& specs, unsigned jobs,
                                bool in_memory) {
  std::vector<std::vector<std::pair<std::string, std::string>>> files(specs.size());
  const study::RunFunction run = [&](const study::RunSpec& spec) -> nlohmann::json {
    if (!in_memory) return study::simulator_run_function()(spec);
    study::RunOutput out = study::run_spec_in_memory(spec);
    // run_sweep passes specs[i] itself: its address gives the index.
    files[static_cast<std::size_t>(&spec - specs.data())] = std::move(out.files);
    return std::move(out.metrics);
  };
  std::atomic<bool> cancel{false};
  std::exception_ptr interrupted;
  study::SweepOptions opt;
  opt.jobs = study::resolve_jobs(jobs);
  opt.cancel = &cancel;
  opt.progress = [&](const study::SweepProgress&) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0 && !interrupted) {
      try {
        throw py::error_already_set();
      } catch (...) {
        interrupted = std::current_exception();
      }
      cancel = true;
    }
  };
  study::SweepResult r;
  {
    py::gil_scoped_release release;
    r = study::run_sweep(specs, run, opt);
  }
  if (interrupted) std::rethrow_exception(interrupted);
  std::vector<RunTuple> out;
  out.reserve(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i)
    out.emplace_back(r.metrics[i].dump(), std::move(files[i]));
  return out;
}

std::vector<nlohmann::json> parse_metrics(const std::vector<std::string>& texts) {
  std::vector<nlohmann::json> metrics;
  metrics.reserve(texts.size());
  for (const auto& t : texts)
    metrics.push_back(nlohmann::json::parse(t));
  return metrics;
}

const char* kind_name(sim::ColumnKind k) {
  switch (k) {
    case sim::ColumnKind::flag:
      return "flag";
    case sim::ColumnKind::phase:
      return "phase";
    case sim::ColumnKind::real:
      break;
  }
  return "real";
}

/// `difflock simulate` in memory: (column names, kinds, columns, metrics.json text,
/// config.toml text). controller_obj, when not None, is a Python controller.
py::tuple simulate(const std::string& scenario, const std::string& controller,
                   const std::string& engine_mode, const std::vector<std::string>& sets,
                   py::object controller_obj) {
  const bool in_python = !controller_obj.is_none();
  if (in_python && !engine_mode.empty()) {
    throw InputError({"simulate", 0, "engine_mode"},
                     "a Python controller sets the engine torque itself (engine_mode is for "
                     "lqr|mpc|smc)");
  }
  std::shared_ptr<PythonControllerFactory> factory;
  if (in_python) factory = std::make_shared<PythonControllerFactory>(controller_obj);
  sim::PreparedScenario prep;
  sim::RunResult r;
  {
    py::gil_scoped_release release;
    prep = sim::prepare(sim::simulate_document(
        {scenario, in_python ? std::string("none") : controller, engine_mode, sets}));
    if (factory) prep = sim::with_controller(prep, factory, "python");
    r = sim::run(prep);
  }
  if (factory) factory->rethrow_error();

  const sim::Trace& tr = r.trace;
  py::list names, kinds, columns;
  for (std::size_t c = 0; c < tr.cols(); ++c) {
    py::array_t<double> col(static_cast<py::ssize_t>(tr.rows()));
    auto v = col.mutable_unchecked<1>();
    const bool flag = tr.kind(c) == sim::ColumnKind::flag;
    for (std::size_t row = 0; row < tr.rows(); ++row) {
      const double x = tr.at(row, c);
      v(static_cast<py::ssize_t>(row)) = flag ? (x != 0.0 ? 1.0 : 0.0) : x;  // as trace.csv
    }
    names.append(tr.names()[c]);
    kinds.append(kind_name(tr.kind(c)));
    columns.append(std::move(col));
  }
  return py::make_tuple(names, kinds, columns, sim::simulate_metrics_json(r).dump(2) + "\n",
                        sim::simulate_config_toml(prep));
}

std::vector<SpecTuple> plan_sweep(const std::string& scenario, const std::string& controller,
                                  const std::string& grid, const std::vector<std::string>& sets) {
  py::gil_scoped_release release;
  const study::SweepPlan plan = study::plan_sweep(scenario, controller, grid, sets);
  study::probe_sweep(plan, study::simulator_run_function());
  std::vector<SpecTuple> out;
  out.reserve(plan.specs.size());
  for (const auto& s : plan.specs)
    out.push_back(to_tuple(s));
  return out;
}

std::string runs_csv(const std::vector<SpecTuple>& specs,
                     const std::vector<std::string>& metrics_json) {
  if (specs.size() != metrics_json.size()) {
    throw py::value_error("runs_csv: " + std::to_string(specs.size()) + " specs but " +
                          std::to_string(metrics_json.size()) + " results");
  }
  return study::format_runs_csv(from_tuples(specs), parse_metrics(metrics_json));
}

/// The whole `difflock study` (study/whole_study.hpp) in steps, so that only the running of
/// the specs needs to be distributed: the constructor stages the directory and plans stage 1,
/// specs() lists the current stage's runs, submit() takes their results (writing trace files
/// that travelled back with them) and plans the next stage, finish() writes the study's files
/// exactly as `difflock study` does and renames the directory into place.
class StudyJob {
 public:
  StudyJob(const std::string& out_dir, bool force)
      : out_(std::make_unique<StagedOutputDir>(out_dir,
                                               OutputRequest{"study", DIFFLOCK_VERSION, force})),
        whole_(std::make_unique<study::WholeStudy>(out_->staging())) {}

  std::vector<SpecTuple> specs() const {
    check_open("specs");
    std::vector<SpecTuple> out;
    const auto pending = whole_->pending();
    out.reserve(pending.size());
    for (const auto& s : pending)
      out.push_back(to_tuple(s));
    return out;
  }

  bool done() const { return !whole_ || whole_->done(); }
  std::size_t stage() const { return whole_ ? whole_->stage() : study::WholeStudy::kStages; }

  void submit(const std::vector<RunTuple>& results, double wall_s) {
    check_open("submit");
    if (whole_->done()) throw py::value_error("StudyJob.submit: every stage is already submitted");
    const auto pending = whole_->pending();
    if (results.size() != pending.size()) {
      throw py::value_error("StudyJob.submit: stage " + std::to_string(whole_->stage() + 1) +
                            " has " + std::to_string(pending.size()) + " runs but " +
                            std::to_string(results.size()) + " results were given");
    }
    std::vector<std::string> texts;
    texts.reserve(results.size());
    for (const auto& r : results)
      texts.push_back(r.first);
    py::gil_scoped_release release;
    std::vector<nlohmann::json> metrics = parse_metrics(texts);
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (results[i].second.empty()) continue;
      std::filesystem::create_directories(pending[i].trace_dir);
      for (const auto& [name, text] : results[i].second)
        write_file_atomically(pending[i].trace_dir / name, text);
    }
    whole_->submit(std::move(metrics), wall_s);
  }

  std::string finish(const std::string& manifest_json) {
    check_open("finish");
    if (!whole_->done()) {
      throw py::value_error("StudyJob.finish: stage " + std::to_string(whole_->stage() + 1) +
                            " has no results yet");
    }
    const nlohmann::json manifest = nlohmann::json::parse(manifest_json);
    py::gil_scoped_release release;
    whole_->write_outputs(manifest);
    out_->commit();
    const std::string target = out_->target().string();
    out_.reset();
    whole_.reset();
    return target;
  }

 private:
  void check_open(const char* what) const {
    if (!out_) throw py::value_error(std::string("StudyJob.") + what + ": already finished");
  }

  std::unique_ptr<StagedOutputDir> out_;
  std::unique_ptr<study::WholeStudy> whole_;
};

void translate_input_errors(py::module_& m) {
  static py::exception<InputError> exc(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object err = py::reinterpret_borrow<py::object>(exc.ptr())(e.what());
      err.attr("file") = e.where().file;
      err.attr("line") = e.where().line;
      err.attr("key") = e.where().key;
      err.attr("problem") = e.problem();
      PyErr_SetObject(exc.ptr(), err.ptr());
    }
  });
}

}  // namespace
}  // namespace difflock::python

PYBIND11_MODULE(_core, m) {
  using namespace difflock::python;
  namespace study = difflock::study;
  m.doc() = "difflock's C++ core; use the documented API of the difflock package.";
  m.attr("version") = DIFFLOCK_VERSION;
  translate_input_errors(m);

  py::class_<EcuInput>(m, "EcuInput",
                       "Measurements available to the ECU at one tick (control/ecu_io.hpp).")
      .def(py::init<>())
      .def_readonly("t_s", &EcuInput::t_s)
      .def_property_readonly(
          "wheel_speed_radps",
          [](const EcuInput& i) {
            return py::array_t<double>(static_cast<py::ssize_t>(i.wheel_speed_radps.size()),
                                       i.wheel_speed_radps.data());
          },
          "measured wheel speeds 1 FL, 2 FR, 3 RL, 4 RR (rad/s; NaN on a sensor fault)")
      .def_readonly("speed_mps", &EcuInput::speed_mps)
      .def_property_readonly(
          "lock_engaged",
          [](const EcuInput& i) {
            return py::array_t<bool>(static_cast<py::ssize_t>(i.lock_engaged.size()),
                                     i.lock_engaged.data());
          },
          "lock-engaged switches ia, iw_front, iw_rear")
      .def_readonly("grade_rad", &EcuInput::grade_rad)
      .def_readonly("driver_engine_request_Nm", &EcuInput::driver_engine_request_Nm)
      .def_readonly("engine_max_torque_Nm", &EcuInput::engine_max_torque_Nm)
      .def_readonly("engine_torque_Nm", &EcuInput::engine_torque_Nm)
      .def_readonly("engine_speed_rpm", &EcuInput::engine_speed_rpm);

  py::class_<EcuOutput>(m, "EcuOutput", "Commands for one tick (control/ecu_io.hpp).")
      .def(py::init<>())
      .def_readwrite("engine_override", &EcuOutput::engine_override)
      .def_readwrite("engine_request_Nm", &EcuOutput::engine_request_Nm)
      .def_property(
          "brake_request_Nm",
          [](const EcuOutput& o) {
            return py::array_t<double>(static_cast<py::ssize_t>(o.brake_request_Nm.size()),
                                       o.brake_request_Nm.data());
          },
          [](EcuOutput& o, py::handle v) {
            EcuOutput probe;
            ecu_output_from_python(py::dict(py::arg("brake_request_Nm") = v), probe);
            o.brake_request_Nm = probe.brake_request_Nm;
          })
      .def_property(
          "lock_request",
          [](const EcuOutput& o) {
            return py::array_t<bool>(static_cast<py::ssize_t>(o.lock_request.size()),
                                     o.lock_request.data());
          },
          [](EcuOutput& o, py::handle v) {
            EcuOutput probe;
            ecu_output_from_python(py::dict(py::arg("lock_request") = v), probe);
            o.lock_request = probe.lock_request;
          })
      .def_property(
          "phase", [](const EcuOutput& o) { return difflock::sim::phase_name(o.phase); },
          [](EcuOutput& o, py::handle v) { o.phase = phase_from_python(v); })
      .def_property(
          "abort_reason",
          [](const EcuOutput& o) { return difflock::sim::abort_reason_name(o.abort_reason); },
          [](EcuOutput& o, py::handle v) { o.abort_reason = abort_reason_from_python(v); });

  m.def("phase_names", &phase_names);
  m.def("abort_reason_names", &abort_reason_names);
  m.def("simulate", &simulate, py::arg("scenario"), py::arg("controller"), py::arg("engine_mode"),
        py::arg("sets"), py::arg("controller_obj"));
  m.def("plan_sweep", &plan_sweep, py::arg("scenario"), py::arg("controller"), py::arg("grid"),
        py::arg("sets"));
  m.def(
      "run_specs",
      [](const std::vector<SpecTuple>& specs, unsigned jobs, bool in_memory) {
        return run_specs(from_tuples(specs), jobs, in_memory);
      },
      py::arg("specs"), py::arg("jobs") = 0, py::arg("in_memory") = true);
  m.def("runs_csv", &runs_csv, py::arg("specs"), py::arg("metrics_json"));
  m.def(
      "analyze_model",
      [](const std::string& layout, const std::string& locks,
         const std::vector<std::string>& sets) {
        py::gil_scoped_release release;
        return difflock::driveline::model_json(layout, locks, sets).dump();
      },
      py::arg("layout"), py::arg("locks"), py::arg("sets"));
  py::class_<StudyJob>(m, "StudyJob")
      .def(py::init<const std::string&, bool>(), py::arg("out_dir"), py::arg("force") = false)
      .def("specs", &StudyJob::specs)
      .def("done", &StudyJob::done)
      .def("stage", &StudyJob::stage)
      .def("submit", &StudyJob::submit, py::arg("results"), py::arg("wall_s"))
      .def("finish", &StudyJob::finish, py::arg("manifest_json"));
  m.def("resolve_jobs", [](unsigned jobs) { return study::resolve_jobs(jobs); });
}
