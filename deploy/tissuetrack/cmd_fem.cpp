// `tissuetrack fem solve DECK.inp` and `tissuetrack fem bench`.
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "command.hpp"
#include "tissuetrack/config/yaml_reader.hpp"
#include "tissuetrack/fem/benchmark.hpp"
#include "tissuetrack/fem/inp.hpp"
#include "tissuetrack/fem/static_solve.hpp"
#include "tissuetrack/json/json_file.hpp"
#if __has_include("tissuetrack/fem/vtu.hpp")
#include "tissuetrack/fem/vtu.hpp"
#define TT_HAVE_VTU 1
#endif

namespace tt::app {
namespace {

struct SolveArgs {
  std::string deck;
  std::string csv;
  std::string vtu;
  std::string report;
  double tolerance = 1e-5;
  double tolerance_m = 1e-6;
  std::string relaxation = "quasi_static";
  int threads = 2;
  std::int64_t max_steps = 4'000'000;
  double damping_per_s = 0.0;
};

void write_or_throw(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(path + ": cannot write");
}

int run_solve(const SolveArgs& a) {
  using namespace tt::fem;
  if (!(a.tolerance > 0.0) || !(a.tolerance_m > 0.0)) {
    std::fprintf(stderr, "tissuetrack fem solve: --tolerance and --tolerance-m must be > 0\n");
    return kExitUsage;
  }
  if (a.max_steps <= 0) {
    std::fprintf(stderr, "tissuetrack fem solve: --max-steps must be > 0, got %lld\n", static_cast<long long>(a.max_steps));
    return kExitUsage;
  }
  Deck deck;
  Model model;
  try {
    deck = read_inp(a.deck);
    model = build_deck_model(deck, BuildOptions{});
  } catch (const ModelError& e) {
    std::fprintf(stderr, "tissuetrack fem solve: %s\n", e.what());
    return kExitFailure;
  }
  if (!deck.nlgeom) {
    std::fprintf(stderr, "tissuetrack fem solve: note: the deck has no NLGEOM; solving it geometrically "
                         "nonlinear (%s) anyway\n", to_string(model.material.law));
  }
  StaticSolveOptions opt;
  opt.tolerance = a.tolerance;
  opt.tolerance_m = a.tolerance_m;
  opt.relaxation = a.relaxation == "dynamic" ? Relaxation::kDynamic : Relaxation::kQuasiStatic;
  opt.threads = a.threads;
  opt.max_steps = a.max_steps;
  opt.damping_per_s = a.damping_per_s;
  StaticSolveResult r;
  try {
    r = solve_deck(deck, model, opt);
  } catch (const ModelError& e) {
    std::fprintf(stderr, "tissuetrack fem solve: %s\n", e.what());  // names the deck already
    return kExitFailure;
  }

  using tt::json::Json;
  Json js;
  js["deck"] = a.deck;
  js["converged"] = r.converged;
  if (!r.converged) js["failure"] = r.failure;
  js["steps"] = r.steps;
  js["wall_time_s"] = r.wall_time_s;
  js["final_residual"] = r.residual;
  js["tolerance"] = a.tolerance;
  js["relaxation"] = to_string(r.relaxation);
  js["law"] = to_string(model.material.law);
  js["error_bound_m"] = r.error_bound_m;
  js["tolerance_m"] = a.tolerance_m;
  js["convergence_rate"] = r.convergence_rate;
  js["min_det_f"] = r.min_det_f;
  js["time_step_s"] = r.time_step_s;
  js["damping_per_s"] = r.damping_per_s;
  js["slowest_mode_rad_s"] = r.slowest_mode_rad_s;
  js["ramp_steps"] = r.ramp_steps;
  js["threads"] = a.threads;
  js["nodes"] = model.mesh.nodes_m.size();
  js["elements"] = model.mesh.tets.size();
  Json reactions = Json::array();
  for (const auto& f : r.reactions) {
    reactions.push_back({{"set", f.name}, {"prescribed", f.prescribes_motion},
                         {"force_n", {f.force_n.x(), f.force_n.y(), f.force_n.z()}}});
  }
  js["reactions"] = reactions;

  try {
    if (!a.report.empty()) tt::json::write_file(a.report, js);
    if (r.converged && !a.csv.empty()) {
      std::ostringstream csv;
      csv << "node,ux,uy,uz\n" << std::scientific << std::setprecision(9);
      for (std::size_t i = 0; i < r.displacements_m.size(); ++i) {
        const auto& u = r.displacements_m[i];
        csv << deck.node_ids[i] << ',' << u.x() << ',' << u.y() << ',' << u.z() << '\n';
      }
      write_or_throw(a.csv, csv.str());
    }
    if (r.converged && !a.vtu.empty()) {
#ifdef TT_HAVE_VTU
      VtuField disp{"displacement_m", 3, {}};
      for (const auto& u : r.displacements_m) disp.values.insert(disp.values.end(), {u.x(), u.y(), u.z()});
      VtuField vm{"von_mises_pa", 1, std::vector<double>(r.von_mises_pa.begin(), r.von_mises_pa.end())};
      write_vtu(a.vtu, model.mesh.nodes_m, model.mesh.tets, {disp}, {vm});
#else
      std::fprintf(stderr, "tissuetrack fem solve: --vtu is not available in this build\n");
      return kExitNotBuilt;
#endif
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tissuetrack fem solve: %s\n", e.what());
    return kExitFailure;
  }
  if (a.report.empty()) std::cout << tt::json::to_text(js);
  if (!r.converged) {
    std::fprintf(stderr, "tissuetrack fem solve: %s\n", r.failure.c_str());
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void register_fem(CLI::App& root, Action& action) {
  auto* cmd = root.add_subcommand("fem", "the FEM deck solver and benchmark");
  cmd->require_subcommand(1);

  auto args = std::make_shared<SolveArgs>();
  auto* solve = cmd->add_subcommand(
      "solve", "solve the static problem of an Abaqus/CalculiX deck (C3D4) with the explicit stepper");
  solve->add_option("deck", args->deck, "input deck (.inp)")->required();
  solve->add_option("--displacements", args->csv, "write node,ux,uy,uz (m) keyed by deck node id");
  solve->add_option("--vtu", args->vtu, "write the deformed result for ParaView (.vtu)");
  solve->add_option("--report", args->report, "write the JSON report here (default: stdout)");
  solve->add_option("--tolerance", args->tolerance,
                    "settle residual: largest free out-of-balance force / largest constraint force")
      ->capture_default_str();
  solve->add_option("--tolerance-m", args->tolerance_m,
                    "and the estimated distance to equilibrium (error bound from the convergence rate), m")
      ->capture_default_str();
  solve->add_option("--relaxation", args->relaxation,
                    "quasi_static (fictitious masses, fastest to equilibrium) or dynamic (physical masses)")
      ->check(CLI::IsMember({"quasi_static", "dynamic"}))
      ->capture_default_str();
  solve->add_option("--threads", args->threads, "stepper threads")->check(CLI::Range(1, 8))->capture_default_str();
  solve->add_option("--max-steps", args->max_steps, "give up after this many steps")->capture_default_str();
  solve->add_option("--damping", args->damping_per_s,
                    "dynamic relaxation: mass-proportional damping, 1/s (default: critical damping of the slowest mode)")
      ->check(CLI::NonNegativeNumber);
  solve->callback([&action, args] { action = [args] { return run_solve(*args); }; });

  auto bopt = std::make_shared<tt::fem::BenchmarkOptions>();
  auto* bench = cmd->add_subcommand("bench", "print FEM stepper figures (ns per element-step, settle time)");
  bench->add_option("--seconds", bopt->seconds_per_case, "measuring time per case")->capture_default_str();
  auto no_large = std::make_shared<bool>(false);
  bench->add_flag("--no-large", *no_large, "skip the ~100k-element mesh");
  bench->add_flag("--speed-only", bopt->speed_only, "only the ns per element-step tables (both laws)");
  auto config_dir = std::make_shared<std::string>();
  bench->add_option("--config-dir", *config_dir, "configuration directory with phantoms/kidney.off "
                                                 "(default: the shipped config)");
  bench->callback([&action, bopt, no_large, config_dir] {
    bopt->large = !*no_large;
    bopt->config_dir = config_dir->empty() ? tt::config::default_config_dir() : std::filesystem::path(*config_dir);
    action = [bopt] {
      tt::fem::run_benchmark(std::cout, *bopt);
      return kExitOk;
    };
  });
}

}  // namespace tt::app
