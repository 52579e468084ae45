// koi simulate: the self-propelled fish of a case in a 2D viscous fluid (issue 6; docs/swimmer.md).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "koi/formats.hpp"
#include "koi/swimmer.hpp"

namespace koi::cli {

namespace {

void run_verify(const Case& c, const std::string& case_path, const swimmer::SimulateOptions& o,
                swimmer::VerifyOptions v, const std::string& out) {
  ProgressLine progress("simulate --verify " + c.name);
  v.progress = [&](const swimmer::VerifyOptions::Progress& p) {
    char d[160];
    std::snprintf(d, sizeof d, "grids %d / %d / %d cells/L: %.0f / %.0f / %.0f %%", p.cells[0], p.cells[1], p.cells[2],
                  100 * p.fraction[0], 100 * p.fraction[1], 100 * p.fraction[2]);
    progress.update(p.overall, d);
  };
  const swimmer::VerifyResult r = swimmer::verify_simulation(c, case_path, o, v, out);
  progress.finish();
  if (!r.finished)
    throw Interrupted("interrupted; checkpoints in " + out + "/verify/ (run the same command again to resume)");
  const auto j = nlohmann::json::parse(read_file(r.verification_path));
  std::printf("%s: --verify on %d / %d / %d cells/L, %.0f s; fine-grid value +- band (kind):\n", c.name.c_str(), r.cells[0],
              r.cells[1], r.cells[2], r.wall_s);
  for (const auto& [name, q] : j.at("quantities").items()) {
    const auto num = [](const nlohmann::json& x) { return x.is_number() ? x.get<double>() : NAN; };
    char ext[32] = "not extrapolated", band[32] = "not estimated";
    if (q["phi_ext"].is_number()) std::snprintf(ext, sizeof ext, "extrapolated %.5g", num(q["phi_ext"]));
    if (q["band_abs"].is_number()) std::snprintf(band, sizeof band, "+- %.3g", num(q["band_abs"]));
    // Only a monotonic quantity's GCI bounds the error; the oscillatory spread and the
    // formal-order fallback do not (docs/swimmer.md, "Which bands are bounds").
    const std::string kind = q.value("kind", "?");
    const bool bound = kind == "monotonic" || kind == "grid_independent";
    std::printf("  %-18s %10.5g %-16s %-18s %s%s\n", name.c_str(), num(q["values"][0]), band, kind.c_str(), ext,
                q["band_abs"].is_number() && !bound ? ", not a bound" : "");
  }
  std::printf("wrote %s and %s/result.json\n", r.verification_path.c_str(), out.c_str());
}

struct SimulateArgs {
  std::string case_path, output;
  swimmer::SimulateOptions o;
  std::vector<double> phases;
  double reynolds = 0.0;
  bool check_only = false, verify = false;
  swimmer::VerifyOptions v;
  std::string far_field;  // empty: the case's
  int ensemble = 0, sensitivity = 0;  // members (0: a single run)
  swimmer::EnsembleOptions e;
};

// koi simulate --check: the run's own checks and estimate, for each --verify grid too.
void print_check(const SimulateArgs& a, const Case& c) {
  const swimmer::RunEstimate e = swimmer::check_run(c, a.case_path, a.o);
  std::printf("%s: parameters OK (Re = %.4g; %s)\n", a.case_path.c_str(), c.reynolds(), e.describe().c_str());
  if (a.verify)
    for (int n : swimmer::verification_grids(e.cells_per_length, a.v.refinement_ratio)) {
      swimmer::SimulateOptions g = a.o;
      g.cells_per_length = n;
      std::printf("  --verify grid: %s\n", swimmer::check_run(c, a.case_path, g).describe().c_str());
    }
}

// --ensemble / --sensitivity, then --verify's three grids if asked: their fine grid becomes DIR
// (the nominal run's grid) and ensemble.json stays.
void run_members(SimulateArgs& a, const Case& c, ProgressLine& progress) {
  a.e.kind = a.ensemble > 0 ? swimmer::EnsembleKind::fit : swimmer::EnsembleKind::sensitivity;
  a.e.members = std::max(a.ensemble, a.sensitivity);
  a.e.member_done = [](int done, int total, const std::string& what) {
    std::fprintf(stderr, "koi simulate: ensemble %d/%d, %s\n", done, total, what.c_str());
  };
  const swimmer::EnsembleResult er = swimmer::run_ensemble(c, a.case_path, a.o, a.e, a.output);
  progress.finish();
  if (!er.finished) throw Interrupted("interrupted; checkpoints in " + a.output + " (run the same command again to resume)");
  std::printf("%s: %d of %d members finished (%d draws redrawn), %.0f s; wrote %s\n", c.name.c_str(), er.members_ok,
              er.members, er.redrawn, er.wall_s, er.json_path.c_str());
  // Each reported number with its spread, as the report shows it (docs/swimmer.md, "Ensembles").
  const auto j = nlohmann::json::parse(read_file(er.json_path));
  std::printf("  last cycle, nominal and the members' 95 %% interval (%s):\n",
              a.ensemble > 0 ? "fit-propagated" : "sensitivity");
  for (const auto& [name, q] : j.at("quantities").items()) {
    const auto num = [&](const char* k) { return q.contains(k) && q[k].is_number() ? q[k].get<double>() : NAN; };
    std::printf("  %-18s %10.5g  %.5g ... %.5g\n", name.c_str(), num("nominal"), num("q025"), num("q975"));
  }
  if (a.verify) run_verify(c, a.case_path, a.o, a.v, a.output);
  else std::printf("  discretization error not estimated (--verify estimates it)\n");
}

// One run into DIR.
void run_single(SimulateArgs& a, const Case& c, ProgressLine& progress) {
  swimmer::SimulateResult r = swimmer::simulate(c, a.case_path, a.o, a.output);
  progress.finish();
  if (!r.finished) throw Interrupted("interrupted; checkpoint in " + a.output + " (run the same command again to resume)");
  const auto& l = r.last_cycle;
  std::printf("%s: Re %.4g, %d cells/L, %d cycles%s%s; last cycle: U_a %.4f L/T, turning %.2f deg, C_P %.4g, Fr %.3f; "
              "wrote %s/result.json\n",
              c.name.c_str(), r.reynolds, r.cells_per_length, r.cycles, r.periodic ? " (periodic state reached)" : "",
              r.resumed ? " (resumed)" : "", l.U_a_L_per_T, l.turning_deg, l.C_P, l.froude_efficiency, a.output.c_str());
  // A bare number is read as exact: say what it lacks and what the default grid is known to miss.
  std::printf("  uncertainty not estimated: --verify gives the discretization error (at 192 cells/L the HT case's U_a is "
              "13-17 %% below 768 cells/L, docs/validation.md), --ensemble N (on a koi.fit/1) the fit's propagated error\n");
}

void run_simulate(SimulateArgs& a) {
  const PathArg dir{"-o", a.output};
  check_distinct_paths({{"the case", a.case_path}},
                       outputs_in(dir, {"timeseries.csv", "result.json", "midlines.json", "trajectory.csv", "checkpoint.bin",
                                        "checkpoint.json", "verification.json", "verify", "ensemble.json"}));
  check_output_folder(dir);
  a.o.far_field = swimmer::far_field_from_name(a.far_field);  // empty: the case's
  Case c = read_case(a.case_path);
  if (a.reynolds > 0) c.simulation.reynolds = a.reynolds;
  if (!a.phases.empty()) a.o.snapshot_phases_T = a.phases;
  for (double p : a.o.snapshot_phases_T)
    if (!(p >= 0)) throw Error("--snapshot-phases: phases must be non-negative (units of T)");
  if (a.check_only) return print_check(a, c);
  a.o.stop = &interrupted;
  ProgressLine progress("simulate " + c.name);
  a.o.progress = [&](const swimmer::SimulateOptions::Progress& p) {
    char d[160];
    std::snprintf(d, sizeof d, "t/T %.3f of %.3g, %.1f steps/s, %.0f s left", p.t_T, p.end_T, p.steps_per_s, p.eta_s);
    progress.update(p.t_T / p.end_T, d);
  };
  if (a.ensemble > 0 || a.sensitivity > 0) return run_members(a, c, progress);
  if (a.verify) return run_verify(c, a.case_path, a.o, a.v, a.output);
  run_single(a, c, progress);
}

}  // namespace

// The option table is long because every flag carries its help text; what a run does is in
// run_simulate above.
void register_simulate(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand("simulate", "Simulate the self-propelled fish of a case (burst-and-coast or cruising)");
  cmd->add_option("case", args->case_path, "Case file (koi.case/1 or koi.fit/1 JSON)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args->output, "Output folder: timeseries.csv, result.json, midlines.json, trajectory.csv, snapshots/")->required();
  cmd->add_option("--cells-per-length", args->o.cells_per_length,
                  "Grid cells per body length L (default: the case's value, else " +
                      std::to_string(swimmer::kDefaultCellsPerLength) + ")")
      ->check(CLI::Range(16, 4096));
  cmd->add_option("--cycles", args->o.cycles, "Burst-and-coast cycles (or cruising periods) to simulate; the last one is reported (default: the case's value, else 3)")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--periodic-tolerance", args->o.periodic_tolerance,
                  "Stop at the periodic state: once the cycle-averaged speed changed by less than this fraction over each of the "
                  "last two cycles (--cycles is then the most that are run; 0: run exactly --cycles; default: the case's value)")
      ->check(CLI::Range(0.0, 0.49));
  cmd->add_option("--domain-L", args->o.domain_length_L, "Window length in body lengths L, along the initial swimming direction's nearer grid axis (default: the case's domain_L, else 4)")
      ->check(CLI::Range(2.0, 100.0));
  cmd->add_option("--domain-height-L", args->o.domain_height_L, "Window height across it, body lengths L (default: the case's aspect ratio, else half the length); a fish that turns over many cycles needs a square window")
      ->check(CLI::Range(1.0, 100.0));
  cmd->add_option("--reynolds", args->reynolds, "Override Re = L^2 rho / (mu T) (dimensionless; default: from the case)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--initial-speed-L-per-s", args->o.initial_speed_L_per_s, "Initial c.m. speed along the initial heading, body lengths per second")
      ->capture_default_str();
  cmd->add_option("--initial-heading-deg", args->o.initial_heading_deg, "Initial heading of the swimming direction, degrees counter-clockwise from world +x")
      ->capture_default_str();
  cmd->add_option("--edge-width-cells", args->o.edge_width_cells,
                  "Half-width of the body's smoothed edge in grid cells (the mask goes from 1 to 0 over +-this around the outline)")
      ->capture_default_str()
      ->check(CLI::Range(0.25, 4.0));
  cmd->add_option("--penalization-passes", args->o.penalization_passes,
                  "Penalize -> project repetitions per time-step stage; each shrinks the body's slip, a first-order time error (docs/swimmer.md, \"Passes\")")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  cmd->add_option("--far-field", args->far_field,
                  "The window's sides: open (outflow: vortices and momentum leave) or closed (fluid held at rest there: zero net momentum; docs/swimmer.md, \"The far field\"); default: the case's simulation.far_field, else open")
      ->check(CLI::IsMember({"open", "closed"}));
  cmd->add_option("--cfl", args->o.cfl, "CFL number of the adaptive time step (dimensionless)")->capture_default_str()->check(CLI::Range(0.01, 1.0));
  cmd->add_option("--snapshot-phases", args->phases, "Vorticity PNG+VTK snapshots at these times after the start of the reported cycle, units of T (default 0,0.3,0.75,1)")
      ->delimiter(',');
  cmd->add_option("--midline-every-T", args->o.midline_every_T, "Interval of the world midlines in midlines.json, units of T")
      ->capture_default_str()->check(CLI::Range(1e-4, 10.0));
  cmd->add_option("--checkpoint-every-T", args->o.checkpoint_every_T, "Checkpoint interval, units of T")
      ->capture_default_str()->check(CLI::Range(1e-3, 1000.0));
  cmd->add_flag("--restart", args->o.restart, "Start from t = 0 even if the output folder holds a checkpoint (default: resume)");
  cmd->add_option("--threads", args->o.threads, "OpenMP threads (0: all cores)")->capture_default_str()->check(CLI::Range(0, 1024));
  auto* ens = cmd->add_option("--ensemble", args->ensemble,
                  "Also run N members whose Eq. (1) parameters are drawn from the fit's covariance (a koi.fit/1) into DIR/ensemble/<k>/, "
                  "statistics in DIR/ensemble.json (docs/swimmer.md, \"Ensembles\"; 16 is a usual N)")
      ->check(CLI::Range(2, 1000));
  auto* sens = cmd->add_option("--sensitivity", args->sensitivity,
                  "Also run N members perturbed far below the fit's error (initial heading, initial speed, phi0 by --perturbation) at the "
                  "same grid, statistics in DIR/ensemble.json: the spread the flow makes by itself")
      ->check(CLI::Range(2, 1000));
  ens->excludes(sens);
  cmd->add_option("--perturbation", args->e.perturbation,
                  "--sensitivity: size of the perturbations (heading in rad, speed relative, phi0 in cycles)")
      ->capture_default_str()->check(CLI::Range(1e-12, 0.09));
  cmd->add_option("--ensemble-seed", args->e.seed, "Seed of the ensemble's draws (the same seed gives the same members)")->capture_default_str();
  cmd->add_option("--ensemble-parallel", args->e.parallel,
                  "Members run at once, each with max(1, threads / this) threads (docs/benchmarks.md, \"Ensembles\")")
      ->capture_default_str()->check(CLI::Range(1, 64));
  cmd->add_flag("--check", args->check_only,
                "Only make the checks the run makes before it starts (case, settings, cost estimate) and exit");
  cmd->add_flag("--verify", args->verify,
                "Discretization error: run the case on three grids (the finest --cells-per-length, each coarser one by "
                "--verify-ratio) into DIR/verify/<cells>/, write DIR/verification.json (observed order, extrapolated value, "
                "fine-grid GCI per reported quantity; Celik et al. 2008) and make DIR the fine grid's folder");
  cmd->add_option("--verify-ratio", args->v.refinement_ratio, "Grid refinement ratio h2/h1 = h3/h2 of --verify (at least 1.3)")
      ->capture_default_str()
      ->check(CLI::Range(1.3, 4.0));
  cmd->add_option("--verify-jobs", args->v.parallel_runs,
                  "Grids of --verify run at once, --threads shared between them (0: one at a time with all threads, faster on 2 cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 3));
  cmd->add_flag("--force", args->o.force,
                "Run even when the estimated time steps, wall time or memory are beyond sane limits (refused otherwise)");
  cmd->callback([args] { run_simulate(*args); });
}

}  // namespace koi::cli
