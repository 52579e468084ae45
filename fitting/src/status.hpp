// What a fit's numbers can be trusted for: ok, suspect (with the reasons) or failed. A fit that
// converged is not thereby right: a parameter held at its bound, a period the tail does not
// show, or a residual far above the tracking noise each mean the model did not find the motion.
#pragma once

#include <string>
#include <vector>

#include "koi/fitting.hpp"

namespace koi::fit::detail {

struct FitEvidence {
  std::vector<std::string> at_bound;   // fitted parameters that ended on a bound
  double noise_L = 0.0;                // tracking noise seen in the data alone (NaN: unknown)
  double fit_sigma_L = 0.0;            // the fit's residual scale, same units
  double spectrum_T_s = 0.0;           // the tail offset's own period over the bout (NaN: not measurable)
  int half_beats = 0;                  // of the bout (cruise: of the whole window)
  double active_s = 0.0;               // duration of the tail activity the spectrum was taken over
};

// Sets r.status and r.status_reasons from the evidence and r itself.
void assess_status(FitResult& r, const FitEvidence& e);

// Throws FitError when the recording is not an undulating swimmer: a body that does not bend
// (a fly, a rigid tag), or frames that are not a continuous recording (a tracker's labelled
// frames, picked across a whole video).
void refuse_non_swimmer(const std::string& source, const Midlines& m, const HeadFrame& hf);

}  // namespace koi::fit::detail
