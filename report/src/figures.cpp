// Per-bout figures (the paper's Figs. 4–8 for a tracked fish) and the across-bout agreement plots.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "koi/plot.hpp"
#include "page.hpp"

namespace fs = std::filesystem;

namespace koi::report::detail {

using plot::Dash;
using plot::Figure;
using plot::Marker;
using plot::Series;
namespace pal = plot::palette;

namespace {

constexpr double kZ95 = 1.959964;  // two-sided 95 % normal quantile
const plot::Color kTracked = pal::blue, kPredicted = pal::vermillion;

std::vector<double> in_window(const Track& k, const std::vector<double>& v, double lo, double hi) {
  std::vector<double> out;
  for (size_t i = 0; i < v.size() && i < k.t_T.size(); ++i)
    if (k.t_T[i] >= lo && k.t_T[i] <= hi) out.push_back(v[i]);
  return out;
}

FigureOut save(const Figure& f, const std::string& dir, const std::string& stem, const std::string& caption) {
  f.save((fs::path(dir) / stem).string());
  return {stem, caption, f.svg()};
}

Series line(const std::string& label, std::vector<double> x, std::vector<double> y, plot::Color c, Dash d = Dash::solid,
            double width = 1.8) {
  Series s;
  s.label = label;
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = c;
  s.dash = d;
  s.line_width_px = width;
  return s;
}

Series points(const std::string& label, std::vector<double> x, std::vector<double> y, plot::Color c, Marker m,
              double size = 4.5) {
  Series s = line(label, std::move(x), std::move(y), c);
  s.line_width_px = 0;
  s.marker = m;
  s.marker_size_px = size;
  return s;
}

// Index of the frame nearest in time to t_s among the good ones; -1 when none is within max_dt_s.
int nearest_frame(const MidlineSet& m, double t_s, double offset_s, double max_dt_s) {
  int best = -1;
  double best_dt = max_dt_s;
  for (size_t i = 0; i < m.frames.size(); ++i) {
    const MidlineFrame& f = m.frames[i];
    if (!f.ok() || f.points_m.empty()) continue;
    const double dt = std::abs(f.time_s + offset_s - t_s);
    if (dt <= best_dt) best = static_cast<int>(i), best_dt = dt;
  }
  return best;
}

// Midlines at a few evenly spaced instants, as one NaN-separated series, in L from `origin`.
void add_midlines(Figure& fig, const MidlineSet* m, double offset_s, const std::vector<double>& times_s, double L,
                  double ox, double oy, plot::Color c, const std::string& label) {
  if (!m) return;
  Series s = line(label, {}, {}, c, Dash::solid, 1.3);
  s.opacity = 0.55;
  Series snout = points("", {}, {}, c, Marker::circle, 2.6);
  snout.opacity = 0.8;
  const double max_dt = m->fps > 0 ? 1.5 / m->fps : 0.05;
  for (double t : times_s) {
    const int i = nearest_frame(*m, t, offset_s, max_dt);
    if (i < 0) continue;
    for (const Vec2& p : m->frames[i].points_m) {
      s.x.push_back(p.x() / L - ox);
      s.y.push_back(p.y() / L - oy);
    }
    s.x.push_back(plot::kNaN), s.y.push_back(plot::kNaN);
    snout.x.push_back(m->frames[i].points_m.front().x() / L - ox);
    snout.y.push_back(m->frames[i].points_m.front().y() / L - oy);
  }
  if (snout.x.empty()) return;
  fig.series.push_back(s);
  fig.series.push_back(snout);
}

Figure time_figure(const std::string& title, const std::string& y_label) {
  Figure f;
  f.title = title;
  f.x_label = "time since bout start t/T (T = fitted period)";
  f.y_label = y_label;
  return f;
}

Marker mode_marker(const std::string& mode) {
  if (mode == "HT") return Marker::triangle;
  if (mode == "MT") return Marker::circle;
  return Marker::square;
}

}  // namespace

BoutRow compare_bout(const Bout& b) {
  BoutRow r;
  r.name = b.name;
  r.mode = b.mode;
  r.T_s = b.T_s;
  if (!b.comparable()) {
    r.problem = !b.has_fit ? "not fitted (no fit.json)" : !b.tracked ? "no tracked.csv" : "not simulated (no sim/timeseries.csv)";
    if (!b.failure.empty()) r.problem += "; failed.json says " + b.failure;
    return r;
  }
  const Track tr = tracked_track(b), pr = predicted_track(b);
  try {
    r.metrics = compare_tracks(tr, pr);
  } catch (const ReportError& e) {
    r.problem = e.what();
    return r;
  }
  r.compared = true;
  const double lo = r.metrics.window_start_T, hi = r.metrics.window_end_T;
  // Tracked error bars from the measurement noise (second differences): a turning angle is a
  // difference of two headings, a mean speed averages n noisy samples.
  const auto heading = unwrap_deg(tr.turning_deg.empty() ? tr.heading_deg : tr.turning_deg);
  r.turning_tracked_ci_deg = kZ95 * std::sqrt(2.0) * noise_sigma(in_window(tr, heading, lo, hi));
  if (!tr.speed_L_per_T.empty()) {
    const auto s = in_window(tr, tr.speed_L_per_T, lo, hi);
    r.speed_tracked_ci_L_per_T = kZ95 * noise_sigma(s) / std::sqrt(std::max<double>(1, s.size()));
  }
  if (b.result) {
    const auto& j = *b.result;
    if (j.contains("turning_deg_se") && j["turning_deg_se"].is_number())
      r.turning_predicted_ci_deg = kZ95 * j["turning_deg_se"].get<double>();
    if (j.contains("U_a_se_L_per_T") && j["U_a_se_L_per_T"].is_number())
      r.speed_predicted_ci_L_per_T = kZ95 * j["U_a_se_L_per_T"].get<double>();
  }
  add_uncertainty(b, tr, r);
  return r;
}

std::vector<FigureOut> bout_figures(const Run& run, const Bout& b, const BoutRow& row, const std::string& dir) {
  std::vector<FigureOut> out;
  const Track tr = tracked_track(b), pr = predicted_track(b);
  const std::string who = "Bout " + b.name + (b.mode.empty() ? "" : " (" + b.mode + ")");
  const std::string stem = "bout_" + b.name + "_";

  // Fig. 4: c.m. trajectories and midlines, relative to the tracked c.m. at the bout start.
  if (!tr.t_T.empty() || !pr.t_T.empty()) {
    Figure f;
    f.title = who + ": centre-of-mass trajectory and midlines";
    f.x_label = "x (L), from the tracked c.m. at the bout start";
    f.y_label = "y (L)";
    f.equal_aspect = true;
    f.height_px = 480;
    const double ox = tr.x_L.empty() ? pr.x_L.front() : tr.x_L.front();
    const double oy = tr.y_L.empty() ? pr.y_L.front() : tr.y_L.front();
    auto shifted = [](std::vector<double> v, double o) {
      for (double& x : v) x -= o;
      return v;
    };
    std::vector<double> times_s;
    const double t0 = b.t_start_s, t1 = std::isfinite(b.t_end_s) ? b.t_end_s
                                   : b.tracked && !b.tracked->col("t_s").empty() ? b.tracked->col("t_s").back() : kNaN;
    if (std::isfinite(t0) && std::isfinite(t1) && t1 > t0)
      for (int k = 0; k < 7; ++k) times_s.push_back(t0 + (t1 - t0) * k / 6.0);
    add_midlines(f, run.tracking ? &*run.tracking : nullptr, 0.0, times_s, b.length_m, ox, oy, kTracked,
                 "tracked midlines");
    add_midlines(f, b.sim_midlines ? &*b.sim_midlines : nullptr, sim_midline_offset_s(b), times_s, b.length_m, ox, oy,
                 kPredicted, "predicted midlines");
    if (!tr.t_T.empty()) f.series.push_back(line("tracked c.m.", shifted(tr.x_L, ox), shifted(tr.y_L, oy), kTracked));
    if (!pr.t_T.empty())
      f.series.push_back(line("predicted c.m.", shifted(pr.x_L, ox), shifted(pr.y_L, oy), kPredicted, Dash::dashed, 2.2));
    add_ensemble_band(f, b, ox, oy);
    for (const Track* k : {&tr, &pr}) {
      if (k->t_T.empty()) continue;
      const plot::Color c = k == &tr ? kTracked : kPredicted;
      f.series.push_back(points(k == &tr ? "start" : "", {k->x_L.front() - ox}, {k->y_L.front() - oy}, c, Marker::triangle, 6));
      f.series.push_back(points(k == &tr ? "end" : "", {k->x_L.back() - ox}, {k->y_L.back() - oy}, c, Marker::square, 5));
    }
    out.push_back(save(f, dir, stem + "trajectory",
                       "Whole-body motion (cf. the paper's Fig. 4): centre-of-mass paths and midlines at seven evenly "
                       "spaced instants; triangles mark the start, squares the end."));
  }
  if (!tr.t_T.empty() && !pr.t_T.empty()) {
    auto speed_tr = tr.speed_L_per_T, speed_pr = pr.speed_L_per_T;
    if (!speed_tr.empty() && !speed_pr.empty()) {
      Figure f = time_figure(who + ": propulsive speed", "c.m. speed |u_c| (L/T)");
      Series t = line("tracked (video)", tr.t_T, speed_tr, kTracked, Dash::solid, 1.2);
      t.marker = Marker::circle;
      t.marker_size_px = 2.2;
      f.series.push_back(t);
      f.series.push_back(line("predicted (simulation)", pr.t_T, speed_pr, kPredicted, Dash::solid, 2.2));
      add_member_lines(f, b, [](const Track& k) { return k.speed_L_per_T; });
      out.push_back(save(f, dir, stem + "speed",
                         std::string("Speed history, tracked versus predicted (cf. the paper's Fig. 5)") +
                             (b.ensemble ? "; faint: the ensemble's members." : ".")));
    }
    if (!tr.heading_deg.empty() && !pr.heading_deg.empty()) {
      Figure f = time_figure(who + ": heading", "heading (°, counter-clockwise from +x)");
      f.series.push_back(line("tracked", tr.t_T, unwrap_deg(tr.heading_deg), kTracked, Dash::solid, 1.4));
      f.series.push_back(line("predicted", pr.t_T, unwrap_deg(pr.heading_deg), kPredicted, Dash::dashed, 2.2));
      out.push_back(save(f, dir, stem + "heading", "Heading of the c.m. frame, tracked versus predicted."));
    }
    auto turning = [](const Track& k) {
      auto v = unwrap_deg(k.turning_deg.empty() ? k.heading_deg : k.turning_deg);
      const auto first = std::find_if(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
      if (k.turning_deg.empty() && first != v.end()) {
        const double h0 = *first;
        for (double& x : v) x -= h0;
      }
      return v;
    };
    if (!(tr.heading_deg.empty() && tr.turning_deg.empty()) && !(pr.heading_deg.empty() && pr.turning_deg.empty())) {
      Figure f = time_figure(who + ": turning angle", "turning angle (°, counter-clockwise > 0)");
      f.series.push_back(line("tracked", tr.t_T, turning(tr), kTracked, Dash::solid, 1.4));
      f.series.push_back(line("predicted", pr.t_T, turning(pr), kPredicted, Dash::dashed, 2.2));
      add_member_lines(f, b, turning);
      if (row.compared) {
        std::string pm = plus_minus(row.turning_fit_ci_deg, "fit") + plus_minus(row.turning_gci_deg, "GCI");
        f.notes.push_back("turning over the window: tracked " + fmt(row.metrics.turning_tracked_deg, 3) +
                          "°, predicted " + fmt(row.metrics.turning_predicted_deg, 3) + "°" +
                          (pm.empty() ? " (uncertainty not estimated)" : pm));
      }
      out.push_back(save(f, dir, stem + "turning",
                         std::string("Turning angle (heading change since the bout start)") +
                             (b.ensemble ? "; faint: the ensemble's members." : ".")));
    }
  }
  // Fig. 6: hydrodynamic force and moment coefficients.
  if (b.timeseries) {
    const Table& t = *b.timeseries;
    Figure f = time_figure(who + ": hydrodynamic forces", "coefficient (-)");
    const struct {
      const char* col;
      const char* label;
      plot::Color c;
      Dash d;
    } spec[] = {{"C_T", "C_T thrust", pal::blue, Dash::solid},        {"C_Tp", "C_Tp pressure", pal::sky, Dash::dashed},
                {"C_Tf", "C_Tf friction", pal::green, Dash::dotted},  {"C_L", "C_L lateral", pal::vermillion, Dash::solid},
                {"C_M", "C_M moment", pal::purple, Dash::solid}};
    for (const auto& s : spec)
      if (t.has(s.col)) f.series.push_back(line(s.label, t.col("t_T"), t.col(s.col), s.c, s.d, 1.6));
    if (!f.series.empty())
      out.push_back(save(f, dir, stem + "forces",
                         "Thrust (pressure and friction parts), lateral force and yaw moment coefficients (cf. the "
                         "paper's Fig. 6)."));
  }
  // Figs. 7–8: vorticity snapshots, at most eight spread over the bout.
  if (!b.snapshots.empty()) {
    plot::ImagePanel p;
    p.title = who + ": vorticity";
    const size_t n = b.snapshots.size(), keep = std::min<size_t>(n, 8);
    for (size_t k = 0; k < keep; ++k) {
      const Snapshot& s = b.snapshots[keep == 1 ? 0 : k * (n - 1) / (keep - 1)];
      cv::Mat im = cv::imread(s.path, cv::IMREAD_COLOR);
      if (im.empty()) throw ReportError(s.path + ": not a readable PNG image");
      p.images.emplace_back(s.label, im);
    }
    p.save((fs::path(dir) / (stem + "vorticity")).string());
    out.push_back({stem + "vorticity", "Vorticity at the burst's phases (cf. the paper's Figs. 7-8).", p.svg()});
  }
  return out;
}

std::vector<FigureOut> across_figures(const std::vector<BoutRow>& rows, const std::string& dir) {
  std::vector<FigureOut> out;
  std::vector<const BoutRow*> done;
  for (const BoutRow& r : rows)
    if (r.compared) done.push_back(&r);
  if (done.empty()) return out;
  const char* modes[] = {"MT", "HT", "cruise", ""};
  const plot::Color colours[] = {pal::blue, pal::vermillion, pal::green, pal::grey};
  // Which parts each bout's predicted bar holds, said in the plot (a bar that is absent or only
  // partly estimated looks like a small one otherwise).
  auto parts_note = [&](auto fit_of, auto gci_of) {
    int both = 0, fit = 0, gci = 0, none = 0;
    for (const BoutRow* r : done) {
      const bool f = std::isfinite(fit_of(*r)), g = std::isfinite(gci_of(*r));
      (f && g ? both : f ? fit : g ? gci : none) += 1;
    }
    std::string s = "predicted bars:";
    const std::string of = " of " + std::to_string(done.size()) + " bouts";
    if (both) s += " fit + GCI in " + std::to_string(both) + of + ";";
    if (fit) s += " fit only (no GCI) in " + std::to_string(fit) + of + ";";
    if (gci) s += " GCI only (no fit ensemble) in " + std::to_string(gci) + of + ";";
    if (none) s += " none (not estimated) in " + std::to_string(none) + of + ";";
    s.pop_back();
    return s;
  };
  auto figure = [&](const std::string& title, const std::string& unit, auto x_of, auto y_of, auto ex_of, auto ey_of) {
    Figure f;
    f.title = title;
    f.x_label = "tracked (" + unit + ")";
    f.y_label = "predicted (" + unit + ")";
    f.identity_line = true;
    f.width_px = 540;
    f.height_px = 440;
    std::vector<double> xs, ys;
    for (int m = 0; m < 4; ++m) {
      Series s = points("", {}, {}, colours[m], mode_marker(modes[m]), 6);
      for (const BoutRow* r : done) {
        const bool known = r->mode == "MT" || r->mode == "HT" || r->mode == "cruise";
        if (known ? r->mode != modes[m] : m != 3) continue;
        s.x.push_back(x_of(*r)), s.y.push_back(y_of(*r));
        s.x_err.push_back(ex_of(*r)), s.y_err.push_back(ey_of(*r));
        xs.push_back(s.x.back()), ys.push_back(s.y.back());
      }
      if (s.x.empty()) continue;
      s.label = std::string(m == 3 ? "unknown mode" : modes[m]) + " bouts";
      f.series.push_back(s);
    }
    const double r2 = r_squared_identity(xs, ys);
    f.notes.push_back("R² about y = x: " + (std::isfinite(r2) ? fmt(r2, 3) : std::string("n/a (needs 2+ distinct bouts)")));
    f.notes.push_back(std::to_string(xs.size()) + " bout" + (xs.size() == 1 ? "" : "s") + "; dashed: y = x");
    return f;
  };
  Figure turning = figure(
      "Turning angle per bout", "°", [](const BoutRow& r) { return r.metrics.turning_tracked_deg; },
      [](const BoutRow& r) { return r.metrics.turning_predicted_deg; },
      [](const BoutRow& r) { return r.turning_tracked_ci_deg; }, [](const BoutRow& r) { return r.turning_predicted_ci_deg; });
  turning.notes.push_back(parts_note([](const BoutRow& r) { return r.turning_fit_ci_deg; },
                                     [](const BoutRow& r) { return r.turning_gci_deg; }));
  out.push_back(save(turning, dir, "across_turning",
                     "Predicted versus tracked turning angle, one point per bout (circles MT, triangles HT, squares "
                     "cruise). Error bars: 95 % intervals (tracked: from its measurement noise; predicted: fit-propagated "
                     "(koi run --ensemble) and discretization (--verify) combined, where estimated)."));
  // Mean speeds in L/s so that bouts with different periods share one axis.
  Figure speed = figure(
      "Mean speed per bout", "L/s", [](const BoutRow& r) { return r.metrics.mean_speed_tracked_L_per_T / r.T_s; },
      [](const BoutRow& r) { return r.metrics.mean_speed_predicted_L_per_T / r.T_s; },
      [](const BoutRow& r) { return r.speed_tracked_ci_L_per_T / r.T_s; },
      [](const BoutRow& r) { return r.speed_predicted_ci_L_per_T / r.T_s; });
  speed.notes.push_back(parts_note([](const BoutRow& r) { return r.speed_fit_ci_L_per_T; },
                                   [](const BoutRow& r) { return r.speed_gci_L_per_T; }));
  out.push_back(save(speed, dir, "across_speed",
                     "Predicted versus tracked mean c.m. speed over each bout's common window, one point per bout; error bars "
                     "as in the turning-angle plot."));
  return out;
}

}  // namespace koi::report::detail
