// The files `koi simulate` writes from its records (docs/swimmer.md, "Outputs"): timeseries.csv,
// trajectory.csv and result.json's cycle averages. Internal to koi_swimmer.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "koi/swimmer.hpp"

namespace koi::swimmer::detail {

// The records as timeseries.csv: turning_deg and cycle_t_T are relative to the reported cycle,
// which starts at report_T (units of T); heading0_rad stands in before the first record.
std::string timeseries_csv(const std::vector<StepRecord>& records, double cycle_T, double report_T,
                           double heading0_rad);
// The c.m. path in SI units (t_s, x_m, y_m, heading_deg).
std::string trajectory_csv(const std::vector<StepRecord>& records, double length_m, double period_s);
// One cycle's averages as result.json writes them (NaN as null).
nlohmann::json averages_json(const CycleAverages& a);

}  // namespace koi::swimmer::detail
