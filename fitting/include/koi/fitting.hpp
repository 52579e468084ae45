// koi::fit — from digitized midlines to the paper's Eq. (1) parameters with uncertainties,
// whole-body kinematics and burst/coast segmentation (docs/fitting.md).
//
// Units: X in L from the snout, time in s unless a name says _T (units of the period T),
// positions in L unless a name says _m. d > 0 is the fish's right, heading is counter-clockwise
// from the world x axis, so a turn to the right has a negative turning angle (the paper's
// clockwise rotation).
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "koi/formats.hpp"
#include "koi/kinematics.hpp"

namespace koi::fit {

struct FitError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ---------------------------------------------------------------------------------------------
// Input: every supported midline file becomes a Recording.

struct ReadOptions {
  double fps = 0.0;                 // frames per second when the file has no time column
  std::string time_column;          // force this column as time in s (long CSV)
  double metres_per_unit = 0.0;     // override the file's unit (e.g. 1/px_per_m for pixels)
  double min_likelihood = 0.5;      // DeepLabCut / SLEAP points below this are missing
  // Pose-tracker files (DeepLabCut, SLEAP): the body parts that make the midline, snout to tail,
  // as the file spells them ("a+b" = their midpoint); empty = a koi.parts/1 file next to the data,
  // else the chain the names make clear (docs/fitting.md, "Body parts").
  std::vector<std::string> parts;
  std::string track;                // multi-animal files: the track / individual, by name or index
};

struct Recording {
  std::string source;               // path
  std::string format;               // koi-midlines, koi-csv, deeplabcut(-h5), sleap(-h5, -slp), long-csv
  std::string unit = "m";           // unit of points: m, mm, px
  double metres_per_unit = 0.0;     // 0 when unknown (pixels without a scale)
  std::vector<int> frame;
  std::vector<double> time_s;
  std::vector<std::vector<Vec2>> points;  // [frame][point], snout first, NaN when missing
  std::vector<double> half_width_units;   // per point when the file carries widths (else empty)
  std::vector<std::string> warnings;
  // Pose-tracker files: every part in the file, the ones chosen per point, and how.
  std::vector<std::string> all_parts, part_names;
  std::string parts_source;         // --parts, a koi.parts/1 path, names, file order
  std::vector<std::string> tracks;  // every animal in the file
  std::string track;                // the one read
  int num_points() const { return points.empty() ? 0 : static_cast<int>(points.front().size()); }
};

// Detects the format from the extension and header; throws FitError naming the file.
Recording read_recording(const std::string& path, const ReadOptions& options = {});
// Half-width table "s,w" in L (e.g. bluegill_width.csv); see docs/fitting.md for the columns.
BodyShape read_width_profile(const std::string& path);

// ---------------------------------------------------------------------------------------------
// Geometry shared by the stages below: midlines in units of L at fixed arc-length stations.

struct Midlines {
  double length_units = 0.0;        // L in the recording's unit (median midline length)
  double length_m = 0.0;            // L in metres (0 when unknown)
  std::vector<double> X_L;          // arc-length station of each point (median over frames)
  std::vector<double> time_s;
  std::vector<std::vector<Vec2>> points_L;  // world positions / L, NaN when missing
  std::vector<bool> complete;       // every point present
};
Midlines normalize(const Recording& rec, double length_m_override = 0.0);

// The rigid-head frame (paper Fig. 1): lateral offset d(X, t) relative to the head X < X0_head.
struct HeadFrame {
  std::vector<std::vector<double>> d_L;  // [frame][point], NaN when missing
  std::vector<Vec2> snout_L;             // head-frame origin in world L
  std::vector<double> heading_rad;       // direction the head points (unwrapped)
};
HeadFrame head_frame(const Midlines& m, double head_end_L);

// ---------------------------------------------------------------------------------------------
// Whole-body kinematics ("tracked" values the simulation is compared against).

struct WholeBodyOptions {
  BodyShape shape = BodyShape::naca00(0.12);  // mass per length ∝ half-width
  int sg_window = 0;                // Savitzky–Golay window in frames (odd); 0 = auto (docs)
  int sg_order = 3;
  double head_end_L = 0.2;          // heading from the head segment 0 .. head_end_L
  // Use the recording's half-widths (when it has them) instead of `shape` for the mass. Off
  // when the c.m. must be that of a known body, e.g. the one a simulation will swim.
  bool recording_widths = true;
};

struct WholeBody {
  std::vector<double> time_s;
  std::vector<bool> valid;          // enough points for a c.m.
  std::vector<Vec2> cm_L;
  std::vector<double> heading_rad;  // unwrapped
  std::vector<Vec2> velocity_L_per_s, acceleration_L_per_s2;
  std::vector<double> speed_L_per_s;
  double turning_deg = 0.0;         // heading change, first to last complete frame, CCW > 0
  double distance_L = 0.0;          // path length of the c.m. (∫ speed dt)
  double net_displacement_L = 0.0;
  double mean_speed_L_per_s = 0.0;
  int sg_window = 0, sg_order = 0;
};
WholeBody whole_body(const Midlines& m, const WholeBodyOptions& options = {});

// Savitzky–Golay derivative (order `derivative`) of samples y(t) by local polynomial least
// squares over `window` neighbours (uniform spacing not required; NaN samples skipped).
std::vector<double> savitzky_golay(const std::vector<double>& t, const std::vector<double>& y,
                                   int window, int order, int derivative);

// ---------------------------------------------------------------------------------------------
// Bout segmentation from tail activity.

struct Burst {
  double start_s = 0.0, end_s = 0.0;
  int half_beats = 0;               // tail-tip extrema inside the burst
  int complete_strokes = 0;         // strokes seen from end to end (rest or reversal at both)
  std::string mode;                 // MT (>= 2 half beats: one full beat or more) or HT (1)
  double coast_s = 0.0;             // until the next burst or the end of the recording
  double speed_start_L_per_s = 0.0, speed_end_L_per_s = 0.0, speed_coast_end_L_per_s = 0.0;
};

struct Segmentation {
  std::vector<Burst> bursts;
  std::string mode;                 // cruise, MT, HT (of the first burst), or none
  double threshold_L = 0.0;         // activity threshold used
  std::vector<double> activity_L;   // smoothed |tail lateral velocity| × window, per frame
};
Segmentation segment(const Midlines& m, const HeadFrame& hf, const WholeBody& body);

// ---------------------------------------------------------------------------------------------
// The Ceres fit of Eq. (1).

// Period (s) of the strongest sinusoid in y(t) between min_T and max_T: a least-squares
// periodogram (irregular samples and NaN allowed), used for the initial T and for checks.
double tail_spectrum_period(const std::vector<double>& t, const std::vector<double>& y, double min_T, double max_T);
// The tail beat's period: tail_spectrum_period, unless the periodogram of dy/dt (Savitzky–Golay,
// 5 frames) finds one less than half as long, which means the offset's peak is a slow drift of
// posture or heading rather than the beat (docs/fitting.md).
double tail_beat_period(const std::vector<double>& t, const std::vector<double>& y, double min_T, double max_T);

enum class Loss { none, huber, cauchy };

struct FitOptions {
  std::optional<double> X0_L;       // fixed when set, fitted otherwise
  double X0_guess_L = 0.3;
  bool fit_a1_shape = true;         // the a1 shape coefficient (0 = rising from X0)
  bool fit_bend = true;             // d0 coefficients
  Loss loss = Loss::huber;
  double loss_scale_sigma = 3.0;    // robust-loss scale in units of the estimated noise
  std::string mode = "auto";        // auto, cruise, burst
  int bout = 0;                     // which burst of the recording (auto/burst modes)
  int starts = 8;                   // multi-start candidates tried on the reduced problem
  int max_iterations = 100;         // Ceres iterations of the joint fit
  bool station_weights = true;      // down-weight stations much noisier than the rest (docs)
  double length_m = 0.0;            // override L in metres
  // A flume's water velocity, m/s, in the recording's world axes (y up; koi fit's and koi run's
  // --flow-velocity take image axes and flip y). Every position is taken relative to the water
  // before anything else, so whole-body velocities, speeds and distances are through the water:
  // v_water = v_ground - flow. Needs L in metres (a scale or length_m). Checked by
  // check_flow_velocity.
  std::optional<Vec2> flow_velocity_m_s;
  WholeBodyOptions body;
};

// Refuses a flow velocity that is not finite or faster than any flume (10 m/s), with a one-line
// FitError that starts with `where`.
void check_flow_velocity(const Vec2& flow_m_s, const std::string& where);
// The one station-holding rule: a cruising fish whose c.m. travels less than a tenth of what its
// body wave travels (net displacement over the window < 0.1 (lambda / T) duration) holds station,
// which in a flow tank means it swims at the flow's speed through the water.
bool holds_station(double net_displacement_L, double duration_s, double wave_speed_L_per_s);

struct Parameter {
  std::string name;                 // A_max_L, lambda_L, T_s, phi0_rad, ...
  double value = 0.0, se = 0.0;     // se NaN when not estimable
  bool fitted = true;
};

struct FitResult {
  std::string source;
  bool converged = false;
  std::string message;              // why not, when not
  // ok, suspect or failed; each reason a short sentence (a parameter on its bound, a residual
  // far above the tracking noise, T against the tail's own period, ...). docs/fitting.md.
  std::string status = "failed";
  std::vector<std::string> status_reasons;
  double spectrum_T_s = 0.0;        // the tail offset's own period over the bout (NaN: < 1 beat)
  std::string format;               // the recording's (Recording::format)
  std::vector<std::string> parts;   // pose-tracker files: the parts made into the midline
  std::string parts_source, track;
  std::string mode;                 // MT, HT, cruise
  UndulationModel model;            // t = 0 at the burst onset (or the first frame when cruising)
  double time_origin_s = 0.0;       // recording time of t = 0
  double window_start_s = 0.0, window_end_s = 0.0;  // frames used
  double length_m = 0.0, length_units = 0.0;
  BodyShape shape;
  std::vector<Parameter> parameters;
  Eigen::MatrixXd correlation;      // between the fitted parameters, in `parameters` order
  double sigma_L = 0.0;             // noise estimate per coordinate
  double rms_residual_L = 0.0;      // over all points of the window
  std::vector<std::pair<double, double>> station_weights;  // (X_L, weight < 1) when reweighted
  std::vector<double> frame_time_s, frame_rms_L;
  int frames = 0, points = 0, iterations = 0, start_used = 0;
  double cost = 0.0;
  Segmentation segmentation;
  WholeBody body;                   // through the water when flow_velocity_m_s is set
  std::optional<Vec2> flow_velocity_m_s;  // FitOptions::flow_velocity_m_s (world axes, y up)
  bool holds_station = false;       // holds_station() on the cruise's window, in body's frame
  std::vector<std::string> warnings;
  const Parameter* find(const std::string& name) const;
};

FitResult fit_recording(const Recording& rec, const FitOptions& options = {});
// How many bouts fit_recording can fit (FitOptions::bout 0 .. n-1): 1 when cruising, else the
// bursts the segmentation finds (0 when none).
int count_bouts(const Recording& rec, const FitOptions& options = {});
FitResult fit_file(const std::string& path, const ReadOptions& read = {}, const FitOptions& fit = {});

// koi.fit/1: the case the solver reads, with the "fit" object in Case::extra.
Case to_case(const FitResult& r);
nlohmann::json fit_json(const FitResult& r);
void write_fit(const FitResult& r, const std::string& path);  // atomic

// ---------------------------------------------------------------------------------------------
// Batches.

struct BoutJob {
  std::string bout;                 // name used for outputs
  std::string input;
  // Per-bout settings a manifest may give (a lab's folder mixes cameras and trackers); 0 or
  // empty = the batch's own.
  double fps = 0.0, px_per_m = 0.0, length_m = 0.0;
  std::vector<std::string> parts;
  std::string track, mode;
  std::optional<Vec2> flow_velocity_m_s;  // world axes (y up); the manifest gives image axes
};
std::vector<BoutJob> read_manifest(const std::string& path);  // JSON list (docs/fitting.md)
std::vector<BoutJob> scan_folder(const std::string& dir);

struct BatchOptions {
  std::string out_dir;
  int threads = 0;                  // 0 = hardware concurrency
  bool force = false;
  ReadOptions read;
  FitOptions fit;
  const std::atomic<bool>* stop = nullptr;           // finish running fits, start no more
  std::function<void(int done, int total, const std::string& bout)> progress;
  // Every burst of a recording, not just the first: burst k >= 1 is the bout "<bout>~b<k>" (a
  // larva's train of bouts). Off: the first burst only (FitOptions::bout).
  bool every_bout = true;
};
struct BatchReport {
  int total = 0, fitted = 0, failed = 0, skipped = 0, not_started = 0;  // recordings (their first bout)
  int later_bouts = 0;              // bouts after the first of a recording, fitted or failed
};
BatchReport run_batch(const std::vector<BoutJob>& jobs, const BatchOptions& options);

inline constexpr const char* kSummaryHeader =
    "bout,status,mode,A_max_L,A_max_se,lambda_L,lambda_se,T_s,T_se,phi0_rad,phi0_se,X0_L,"
    "rms_residual_L,turning_deg,mean_speed_L_per_s,status_reason,input,format,spectrum_T_s,flow_speed_m_s";

}  // namespace koi::fit
