// The fit's warnings on the report page, and the request for --flow-velocity when the fit says
// the fish holds station without a flow given (report/src/fit_notes.cpp).
#include <filesystem>

#include <unistd.h>

#include <gtest/gtest.h>

#include "koi/formats.hpp"
#include "koi/report.hpp"
#include "synth_run.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// The synthetic run with bout b3 (a cruise) given what koi fit writes for a fish holding station:
// whole_body.holds_station, its warning, and the flow velocity (null: none given).
std::string report_with_station_holding(const std::string& name, const json& flow) {
  const fs::path dir = fs::temp_directory_path() / ("koi_report_fitnotes_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  synth::write_run(dir.string());
  const std::string fit_path = (dir / "bouts" / "b3" / "fit.json").string();
  json j = json::parse(koi::read_file(fit_path));
  j["fit"]["whole_body"] = {{"holds_station", true}, {"relative_to", flow.is_null() ? "ground" : "water"}};
  j["fit"]["flow_velocity_m_s"] = flow;
  j["fit"]["warnings"] = {"the fish holds station <here>", "a second warning"};
  koi::write_file_atomic(fit_path, j.dump(1));
  const std::string html = koi::read_file(koi::report::build_report(dir.string()).html_path);
  fs::remove_all(dir);
  return html;
}

TEST(ReportFitNotes, StationHoldingWithoutAFlowAsksForFlowVelocity) {
  const std::string html = report_with_station_holding("noflow", nullptr);
  EXPECT_EQ(count(html, "id=\"flow-request-b3\""), 1u);
  EXPECT_EQ(count(html, "--flow-velocity VX VY"), 2u);  // koi run's and koi fit's
  // Every warning of the fit, escaped, in b3's list; the other bouts have none.
  EXPECT_EQ(count(html, "id=\"fit-warnings-"), 1u);
  EXPECT_EQ(count(html, "<li>the fish holds station &lt;here&gt;</li><li>a second warning</li>"), 1u);
  // The request and the warnings stand in b3's section, after its heading.
  EXPECT_LT(html.find("id=\"bout-b3\""), html.find("id=\"flow-request-b3\""));
}

TEST(ReportFitNotes, AFlowGivenIsNotAskedForAgain) {
  const std::string html = report_with_station_holding("flow", json::array({-0.2, 0.0}));
  EXPECT_EQ(html.find("flow-request"), std::string::npos);
  EXPECT_EQ(count(html, "id=\"fit-warnings-b3\""), 1u);
}

TEST(ReportFitNotes, FitsWithoutWarningsAddNothing) {
  const fs::path dir = fs::temp_directory_path() / ("koi_report_fitnotes_plain_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  synth::write_run(dir.string());
  const std::string html = koi::read_file(koi::report::build_report(dir.string()).html_path);
  fs::remove_all(dir);
  EXPECT_EQ(html.find("flow-request"), std::string::npos);
  EXPECT_EQ(html.find("fit-warnings"), std::string::npos);
}

}  // namespace
