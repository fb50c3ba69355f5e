// stalklab._core: the compiled half of the Python module (python/stalklab/__init__.py is the API).
//
// Nothing here declares an option. Each command's keywords are the options its CLI11 subcommand declares
// (apps/cli*.cpp, the same add_X_options that `stalklab` builds), the keyword arguments arrive as `--name=value`
// arguments, CLI11 parses them into the command's structs and to_X_options converts them, and the command function
// of the command line runs (apps/commands.h): keywords, defaults, units, checks and messages cannot drift from
// the command line's. The runs release the GIL and poll for Ctrl-C (apps/commands.h RunPoll).
#include <fcntl.h>
#include <omp.h>
#include <unistd.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/cli.h"
#include "apps/commands.h"
#include "apps/protocol_output.h"
#include "apps/sweep.h"
#include "dem/state.h"
#include "dem/stalk_builder.h"
#include "lab/stalk_params.h"
#include "render/plot.h"
#include "render/render_run.h"
#include "render/renderer.h"
#include "render/snapshot.h"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace stalklab;

namespace {

// ---- the commands' declarations ----

// One command's subcommand with its options declared, as `stalklab NAME` has it (apps/main.cpp).
struct Command {
  std::unique_ptr<CLI::App> app;
  app::BendCli bend;
  app::ShearCli shear;
  app::TensileCli tensile;
  app::PickCli pick;
  app::CompareOptions compare;
  app::SweepCli sweep;
  app::StalkCli stalk;                  // build_stalk / load_stalk: the stalk options of bend
  std::string feedback = "on";
  app::RenderCli render;
};

std::unique_ptr<Command> declare(const std::string& name) {
  auto c = std::make_unique<Command>();
  c->app = std::make_unique<CLI::App>("stalklab " + name, name);
  CLI::App* a = c->app.get();
  if (name == "bend") app::add_bend_options(a, c->bend);
  else if (name == "shear") app::add_shear_options(a, c->shear);
  else if (name == "tensile") app::add_tensile_options(a, c->tensile);
  else if (name == "pick") app::add_pick_options(a, c->pick);
  else if (name == "compare") app::add_compare_options(a, c->compare);
  else if (name == "sweep") app::add_sweep_options(a, c->sweep);
  else if (name == "stalk") {
    // The stalk of a bend or shear run: its stalk options and the torque-feedback setting that picks the bond set.
    app::add_stalk_options(a, c->stalk);
    a->add_option("--torque-feedback", c->feedback, "the bond set: on | off (the run's torque-feedback setting)")
        ->capture_default_str()->check(CLI::IsMember({"on", "off"}));
  } else if (name == "render") app::add_render_options(a, c->render);
  else throw std::invalid_argument("no command '" + name + "'");
  return c;
}

// Parses `args` as `stalklab NAME ARGS` would; CLI11's message (the command line's) as a ValueError.
void parse(Command& c, const std::vector<std::string>& args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    c.app->parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw py::value_error(e.what());
  }
}

// The options of a command as Python sees them: (keyword source name, kind, default, help, repeatable). The
// keyword is the first long name ("--particle-radius-mm": "particle-radius-mm"), or the positional's name.
py::list option_table(const std::string& name) {
  const std::unique_ptr<Command> c = declare(name);
  py::list out;
  for (const CLI::Option* o : c->app->get_options()) {
    if (o == c->app->get_help_ptr() || o == c->app->get_help_all_ptr()) continue;
    const bool positional = o->get_lnames().empty();
    if (positional && !o->get_positional()) continue;  // a short name only (none is declared)
    const std::string kind = positional ? "positional" : o->get_expected_min() == 0 ? "flag" : "option";
    out.append(py::make_tuple(positional ? o->get_name() : o->get_lnames().front(), kind, o->get_default_str(),
                              o->get_description(), o->get_items_expected_max() > 1, o->get_required()));
  }
  return out;
}

// ---- running ----

using Clock = std::chrono::steady_clock;

// The hook the runs call (every step of a protocol, every kPollInterval of a pool's wait): about every 0.2 s of
// wall time it takes the GIL and lets Python run its signal handlers; what they raise (KeyboardInterrupt for
// Ctrl-C) leaves the run as py::error_already_set, and Python sees it when the command returns.
app::RunPoll python_poll() {
  auto last = std::make_shared<Clock::time_point>(Clock::now());
  return [last] {
    const Clock::time_point now = Clock::now();
    if (now - *last < std::chrono::milliseconds(200)) return;
    *last = now;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  };
}

// stdout and stderr to /dev/null while alive (quiet=True): the commands print as the command line does.
class Silence {
 public:
  explicit Silence(bool on) {
    if (!on) return;
    std::fflush(stdout);
    std::fflush(stderr);
    out_ = dup(STDOUT_FILENO);
    err_ = dup(STDERR_FILENO);
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) {
      dup2(null, STDOUT_FILENO);
      dup2(null, STDERR_FILENO);
      close(null);
    }
  }
  ~Silence() {
    std::fflush(stdout);
    std::fflush(stderr);
    if (out_ >= 0) dup2(out_, STDOUT_FILENO), close(out_);
    if (err_ >= 0) dup2(err_, STDERR_FILENO), close(err_);
  }
  Silence(const Silence&) = delete;
  Silence& operator=(const Silence&) = delete;

 private:
  int out_ = -1, err_ = -1;
};

// The run's surroundings: the GIL released, the output silenced if asked, OpenMP's thread count put back after
// (--threads sets it for the process, which outlives one command here).
template <class Run>
auto run_released(bool quiet, Run&& run) {
  const int threads = omp_get_max_threads();
  struct Restore {
    int threads;
    ~Restore() { omp_set_num_threads(threads); }
  } restore{threads};
  py::gil_scoped_release release;
  Silence silence(quiet);
  return run();
}

// The run commands whose runs a sweep or compare checkpoints and continues (as main.cpp: those with
// --checkpoint-every-s and --resume).
std::set<std::string> resumable_commands() {
  const std::unique_ptr<Command> bend = declare("bend"), shear = declare("shear"), pick = declare("pick");
  return app::resumable_commands({bend->app.get(), shear->app.get(), pick->app.get()});
}

void refuse(const std::string& why) {
  if (!why.empty()) throw py::value_error(why);
}

// Runs `stalklab NAME ARGS` (bend, shear, tensile, pick, compare, sweep); returns the command's exit code (bend, shear,
// pick: 5 for an unstable run, as the command line, whose OUT/summary.json says why). A sweep returns its report.
py::object run(const std::string& name, const std::vector<std::string>& args, bool quiet,
               const std::string& executable) {
  std::unique_ptr<Command> c = declare(name);
  parse(*c, args);
  if (name == "bend") {
    app::BendOptions o = app::to_bend_options(c->bend);
    refuse(app::mass_scaling_check_refusal(o.check_mass_scaling, o.spec.stalk));
    o.poll = python_poll();
    return py::int_(run_released(quiet, [&] {
      return app::run_reporting_instability(o.out, "bend", [&] { return app::run_bend_command(o); });
    }));
  }
  if (name == "shear") {
    app::ShearOptions o = app::to_shear_options(c->shear);
    refuse(app::mass_scaling_check_refusal(o.check_mass_scaling, o.spec.stalk));
    o.poll = python_poll();
    return py::int_(run_released(quiet, [&] {
      return app::run_reporting_instability(o.out, "shear", [&] { return app::run_shear_command(o); });
    }));
  }
  if (name == "tensile") {
    app::TensileOptions o = app::to_tensile_options(c->tensile);
    o.poll = python_poll();
    return py::int_(run_released(quiet, [&] {
      return app::run_reporting_instability(o.out, "tensile", [&] { return app::run_tensile_command(o); });
    }));
  }
  if (name == "pick") {
    app::PickOptions o = app::to_pick_options(c->pick);
    o.poll = python_poll();
    return py::int_(run_released(quiet, [&] {
      return app::run_reporting_instability(o.out, "pick", [&] { return app::run_pick_command(o); });
    }));
  }
  if (name == "compare") {
    app::CompareOptions o = c->compare;
    o.run.executable = executable;
    o.run.poll = python_poll();
    o.run.resumable = resumable_commands();
    return py::int_(run_released(quiet, [&] { return app::run_compare_command(o); }));
  }
  if (name == "sweep") {
    // A sweep file may set any option of the protocol it runs: the valid names are those subcommands' (main.cpp).
    const std::unique_ptr<Command> bend = declare("bend"), shear = declare("shear"), pick = declare("pick");
    const auto valid = app::option_names({bend->app.get(), shear->app.get(), pick->app.get()});
    const app::SweepSpec spec = app::load_sweep_toml(c->sweep.file, valid);
    app::SweepOptions o = c->sweep.options;
    o.run.executable = executable;
    o.run.quiet = quiet;
    o.run.poll = python_poll();
    o.run.resumable = app::resumable_commands({bend->app.get(), shear->app.get(), pick->app.get()});
    const app::SweepReport r = run_released(quiet, [&] { return app::run_sweep(spec, o); });
    py::dict d;
    d["runs"] = r.runs;
    d["finished"] = r.finished;
    d["failed"] = r.failed;
    d["reused"] = r.reused;
    d["results_csv"] = r.results_csv.string();
    d["summary_md"] = r.summary_md.string();
    return d;
  }
  throw std::invalid_argument("no command '" + name + "' to run");
}

// ---- stalks ----

// A stalk's parameters as the command line's stalk options give them (option name without "--" -> value in the
// option's unit), read back through the same field declarations (apps/cli_fields.h FieldOptions::texts).
py::dict stalk_parameters(const dem::StalkSpec& spec) {
  const std::unique_ptr<Command> c = declare("stalk");
  py::dict d;
  for (const auto& [option, text] : c->stalk.fields.texts(spec)) {
    // typed as the option reads it: FLOAT, INT, UINT, else text
    const std::string type = c->app->get_option(option)->get_type_name();
    const py::str key(option.substr(2));
    if (type.rfind("FLOAT", 0) == 0) d[key] = py::float_(std::stod(text));
    else if (type.rfind("UINT", 0) == 0) d[key] = py::int_(std::stoull(text));
    else if (type.rfind("INT", 0) == 0) d[key] = py::int_(std::stoll(text));
    else d[key] = text;
  }
  return d;
}

py::dict stats_dict(const dem::StalkStats& s) {
  py::dict d;
  d["particles"] = s.particles;
  d["bonds"] = s.bonds;
  d["fine_particles"] = s.fine_particles;
  d["mean_coordination"] = s.mean_coordination;
  d["solid_fraction"] = s.solid_fraction;
  d["model_mass_kg"] = s.model_mass;
  d["scaled_mass_kg"] = s.scaled_mass;
  d["max_mass_factor"] = s.max_mass_factor;
  d["real_mass_kg"] = s.real_mass;
  d["strength_factor_mean"] = s.strength_factor_mean;
  d["strength_factor_cv"] = s.strength_factor_cv;
  d["description"] = s.describe();
  return d;
}

// A stalk parameter file as bend's --stalk reads it: source, provenance and the parameters of one bond set.
py::dict load_stalk(const std::string& file, bool torque_feedback) {
  const lab::StalkParameters p = file.empty() ? lab::default_stalk_parameters() : lab::load_stalk_toml(file);
  py::dict d;
  d["source"] = p.source;
  d["provenance"] = p.provenance;
  d["parameters"] = stalk_parameters(p.for_feedback(torque_feedback));
  return d;
}

// A built stalk (dem::build_stalk): its particles and bonds at formation, for arrays and frames.
struct Stalk {
  dem::StalkModel built;
  std::string source;
};

Stalk build_stalk(const std::vector<std::string>& args) {
  std::unique_ptr<Command> c = declare("stalk");
  parse(*c, args);
  Stalk s;
  const dem::StalkSpec spec = c->stalk.resolve(c->feedback == "on", s.source);
  py::gil_scoped_release release;
  s.built = dem::build_stalk(spec);
  return s;
}

render::Snapshot stalk_snapshot(const Stalk& s) {
  render::SnapshotOptions so;
  so.label = "built stalk";
  const dem::Model& m = *s.built.model;
  return render::make_snapshot(m, dem::State::initial(m), so);
}

// ---- frames ----

// RGB, (height, width, 3) uint8, top row first.
py::array_t<std::uint8_t> to_array(const render::Image& img) {
  py::array_t<std::uint8_t> a({img.height, img.width, 3});
  auto v = a.mutable_unchecked<3>();
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.at(x, y);
      for (int k = 0; k < 3; ++k) v(y, x, k) = p[k];
    }
  return a;
}

// The look of a frame from the render command's options (camera, color_by, cutaway, width, height).
render::RenderSettings frame_settings(const std::vector<std::string>& args) {
  std::unique_ptr<Command> c = declare("render");
  std::vector<std::string> with_dir = args;
  with_dir.push_back("--");
  with_dir.push_back("-");  // the run folder positional; the frame's source is given apart
  parse(*c, with_dir);
  render::RenderSettings s = app::to_render_options(c->render).settings;
  s.validate();
  return s;
}

py::array_t<std::uint8_t> render_snapshot(const render::Snapshot& snap, const render::RenderSettings& settings) {
  if (!render::rendering_available()) throw std::runtime_error(render::rendering_unavailable_reason());
  render::Image img;
  {
    py::gil_scoped_release release;
    img = render::render(snap, settings);
  }
  return to_array(img);
}

// The snapshot file of a run folder for a frame: by tool travel [mm] (nearest), by index (negative: from the end),
// or the last.
std::string pick_snapshot(const std::string& run_dir, py::object travel_mm, py::object index) {
  if (!travel_mm.is_none()) return render::snapshot_at_travel(run_dir, travel_mm.cast<double>() * 1e-3).string();
  const std::vector<fs::path> snaps = render::list_snapshots(run_dir);
  if (snaps.empty())
    throw std::runtime_error(run_dir + ": no snapshots (snapshots/snap_*.bin; a run writes them with frames= or "
                                       "frame_every_mm=)");
  const long n = static_cast<long>(snaps.size());
  long k = index.is_none() ? n - 1 : index.cast<long>();
  if (k < 0) k += n;
  if (k < 0 || k >= n)
    throw py::index_error(run_dir + ": snapshot " + std::to_string(index.cast<long>()) + " of " + std::to_string(n));
  return snaps[k].string();
}

// ---- plots (render/plot.h, through gnuplot) ----

py::tuple plot(const std::string& png, const std::string& title, const std::string& x_label,
               const std::string& y_label, const py::list& series, int width, int height, bool log_x, bool log_y,
               const std::string& key) {
  render::PlotSpec spec;
  spec.title = title;
  spec.x_label = x_label;
  spec.y_label = y_label;
  spec.width_px = width;
  spec.height_px = height;
  spec.log_x = log_x;
  spec.log_y = log_y;
  spec.key = key;
  for (const py::handle h : series) {
    const py::dict d = py::reinterpret_borrow<py::dict>(h);
    render::PlotSeries s;
    s.label = d.contains("label") ? d["label"].cast<std::string>() : std::string();
    s.x = d["x"].cast<std::vector<double>>();
    s.y = d["y"].cast<std::vector<double>>();
    s.points = d.contains("points") && d["points"].cast<bool>();
    spec.series.push_back(std::move(s));
  }
  render::PlotResult r;
  {
    py::gil_scoped_release release;
    r = render::write_plot_png(spec, png);
  }
  return py::make_tuple(r.written, r.message);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "StalkLab's compiled core; use the stalklab package (docs/python.md)";
  m.attr("version") = STALKLAB_VERSION;
  m.attr("built_executable") = STALKLAB_EXECUTABLE_PATH;

  // A bad stalk parameter file is a bad value (its message names FILE:table.key).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const lab::StalkParamsError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  m.def("option_table", &option_table, py::arg("command"),
        "(name, kind, default, help, repeatable, required) of each option of `stalklab COMMAND`");
  m.def("run", &run, py::arg("command"), py::arg("args"), py::arg("quiet"), py::arg("executable"));
  m.def("load_stalk", &load_stalk, py::arg("file"), py::arg("torque_feedback"));
  m.def("default_stalk_file", [] { return lab::default_stalk_file().string(); });

  py::class_<Stalk>(m, "Stalk")
      .def_property_readonly("source", [](const Stalk& s) { return s.source; })
      .def_property_readonly("parameters", [](const Stalk& s) { return stalk_parameters(s.built.spec); })
      .def_property_readonly("stats", [](const Stalk& s) { return stats_dict(s.built.stats); })
      .def_property_readonly("n_particles", [](const Stalk& s) { return s.built.model->n_particles(); })
      .def_property_readonly("n_bonds", [](const Stalk& s) { return s.built.model->n_bonds(); })
      .def_property_readonly("positions",
                             [](const Stalk& s) {
                               const dem::Model& model = *s.built.model;
                               py::array_t<double> a({model.n_particles(), 3});
                               auto v = a.mutable_unchecked<2>();
                               for (int i = 0; i < model.n_particles(); ++i) {
                                 v(i, 0) = model.initial_position[i].x;
                                 v(i, 1) = model.initial_position[i].y;
                                 v(i, 2) = model.initial_position[i].z;
                               }
                               return a;
                             })
      .def_property_readonly("radii",
                             [](const Stalk& s) {
                               const std::vector<double>& r = s.built.model->radius;
                               return py::array_t<double>(static_cast<py::ssize_t>(r.size()), r.data());
                             })
      .def_property_readonly("groups",
                             [](const Stalk& s) {
                               const std::vector<std::uint16_t>& g = s.built.model->group;
                               return py::array_t<std::uint16_t>(static_cast<py::ssize_t>(g.size()), g.data());
                             })
      .def_property_readonly("group_names",
                             [](const Stalk& s) {
                               std::vector<std::string> names;
                               for (const auto& g : s.built.model->groups) names.push_back(g.name);
                               return names;
                             })
      .def_property_readonly("bonds", [](const Stalk& s) {
        const dem::Model& model = *s.built.model;
        py::array_t<std::int32_t> a({model.n_bonds(), 2});
        auto v = a.mutable_unchecked<2>();
        for (int b = 0; b < model.n_bonds(); ++b) {
          v(b, 0) = static_cast<std::int32_t>(model.bond_i[b]);
          v(b, 1) = static_cast<std::int32_t>(model.bond_j[b]);
        }
        return a;
      });
  m.def("build_stalk", &build_stalk, py::arg("args"));

  m.def("rendering_available", [] { return render::rendering_available(); });
  m.def("rendering_unavailable_reason", [] { return render::rendering_unavailable_reason(); });
  m.def("render_stalk", [](const Stalk& s, const std::vector<std::string>& args) {
    return render_snapshot(stalk_snapshot(s), frame_settings(args));
  });
  m.def("pick_snapshot", &pick_snapshot, py::arg("run_dir"), py::arg("travel_mm"), py::arg("index"));
  m.def("render_snapshot_file", [](const std::string& file, const std::vector<std::string>& args) {
    const render::RenderSettings settings = frame_settings(args);
    return render_snapshot(render::load_snapshot(file), settings);
  });

  m.def("gnuplot_available", [] { return render::gnuplot_available(); });
  m.def("plot", &plot, py::arg("png"), py::arg("title"), py::arg("x_label"), py::arg("y_label"), py::arg("series"),
        py::arg("width"), py::arg("height"), py::arg("log_x"), py::arg("log_y"), py::arg("key"));
}
