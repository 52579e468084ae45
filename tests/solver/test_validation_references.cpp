// The published values `koi validate` compares with (issue 19, "Validation references"). The
// numbers here are typed from the secondary sources the issue names, apart from
// solver/src/validation_references.cpp, so a slipped digit in either shows up (Braza's Re = 200
// C_L is ±0.75: one stored copy of the Lethe table prints ±0.075).
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "koi/validation.hpp"

using namespace koi::solver;

namespace {

const PublishedReference& by_author(const std::vector<PublishedReference>& refs, const std::string& author) {
  for (const auto& r : refs)
    if (r.source.find(author) != std::string::npos) return r;
  throw std::runtime_error("no reference by " + author);
}

bool has_author(const std::vector<PublishedReference>& refs, const std::string& author) {
  for (const auto& r : refs)
    if (r.source.find(author) != std::string::npos) return true;
  return false;
}

void expect_values(const PublishedReference& ref, const std::vector<std::pair<std::string, double>>& want) {
  ASSERT_EQ(ref.values.size(), want.size()) << ref.source;
  for (size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(ref.values[k].first, want[k].first) << ref.source;
    EXPECT_DOUBLE_EQ(ref.values[k].second, want[k].second) << ref.source << " " << want[k].first;
  }
}

nlohmann::json short_run_json(const std::string& name) {
  ValidationOptions o;
  o.resolution = 8;
  o.duration_scale = 0.01;  // a few steps: the test is about what the report carries, not the flow
  o.threads = 1;
  return nlohmann::json::parse(to_json(run_validation(name, o)));
}

}  // namespace

TEST(ValidationReferences, CylinderRe200IsBrazaAndLiuOnly) {
  const auto refs = published_references("cylinder-re200");
  ASSERT_EQ(refs.size(), 2u);
  const auto& braza = by_author(refs, "Braza");
  expect_values(braza, {{"Cd_mean", 1.40}, {"Cd_amplitude", 0.05}, {"Cl_amplitude", 0.75}, {"St", 0.20}});
  EXPECT_NE(braza.found_in.find("chaos-polymtl/lethe"), std::string::npos);
  const auto& liu = by_author(refs, "Liu");
  expect_values(liu, {{"Cd_mean", 1.31}, {"Cd_amplitude", 0.049}, {"Cl_amplitude", 0.69}, {"St", 0.192}});
  EXPECT_NE(liu.found_in.find("djeada/OpenFoam-Tutorials"), std::string::npos);
  // Found nowhere reachable at Re = 200 (issue 19): not carried.
  EXPECT_FALSE(has_author(refs, "Calhoun"));
  EXPECT_FALSE(has_author(refs, "Russell"));
}

TEST(ValidationReferences, CylinderRe100CalhounAndRussellWangFromMingZhang) {
  const auto refs = published_references("cylinder-re100");
  const auto& calhoun = by_author(refs, "Calhoun 2002");
  expect_values(calhoun, {{"Cd_mean", 1.35}, {"Cd_amplitude", 0.014}, {"Cl_amplitude", 0.300}, {"St", 0.175}});
  const auto& rw = by_author(refs, "Russell & Wang 2003");
  expect_values(rw, {{"Cd_mean", 1.38}, {"Cd_amplitude", 0.007}, {"Cl_amplitude", 0.322}, {"St", 0.169}});
  for (const auto* r : {&calhoun, &rw}) {
    EXPECT_NE(r->found_in.find("Ming & Zhang 2009"), std::string::npos) << r->source;
    EXPECT_NE(r->found_in.find("secondary"), std::string::npos) << r->source;
  }
}

TEST(ValidationReferences, OscillatingCylinderIsDutschsGridStudy) {
  const auto refs = published_references("oscillating-cylinder");
  ASSERT_EQ(refs.size(), 3u);
  // Finest first: it is the one the ±10 % band is centred on.
  EXPECT_NE(refs[0].source.find("finest"), std::string::npos);
  expect_values(refs[0], {{"Cd", 2.09}, {"Ci", 1.45}});
  expect_values(refs[1], {{"Cd", 2.10}, {"Ci", 1.45}});
  expect_values(refs[2], {{"Cd", 2.15}, {"Ci", 1.42}});
  for (const auto& r : refs) EXPECT_NE(r.found_in.find("davecats/cutCellIBM"), std::string::npos);
}

TEST(ValidationReferences, EveryCaseNamesItsSources) {
  for (const auto& name : validation_cases()) {
    const auto refs = published_references(name);
    ASSERT_FALSE(refs.empty()) << name;
    for (const auto& r : refs) EXPECT_FALSE(r.source.empty()) << name;
  }
  EXPECT_THROW(published_references("cylinder-re300"), std::invalid_argument);
}

// `koi validate --json` prints to_json: each reference with its source and where it was read, and
// the accepted ranges are the published spreads the issue lists.
TEST(ValidationReferences, JsonReportsEachReferenceWithItsSource) {
  const auto re200 = short_run_json("cylinder-re200");
  ASSERT_TRUE(re200["references"].is_array());
  ASSERT_EQ(re200["references"].size(), 2u);
  for (const auto& ref : re200["references"]) {
    EXPECT_FALSE(ref["source"].get<std::string>().empty());
    EXPECT_FALSE(ref["found_in"].get<std::string>().empty());
    EXPECT_TRUE(ref["values"].contains("Cl_amplitude"));
  }
  EXPECT_EQ(re200["accepted_range"]["Cd_mean"], nlohmann::json({1.31, 1.40}));
  EXPECT_EQ(re200["accepted_range"]["Cl_amplitude"], nlohmann::json({0.69, 0.75}));
  EXPECT_EQ(re200["accepted_range"]["St"], nlohmann::json({0.192, 0.20}));
  EXPECT_TRUE(re200["computed"].contains("Cd_amplitude"));

  const auto re100 = short_run_json("cylinder-re100");
  EXPECT_EQ(re100["references"].size(), 6u);
  EXPECT_EQ(re100["accepted_range"]["Cd_mean"], nlohmann::json({1.33, 1.38}));
  EXPECT_EQ(re100["accepted_range"]["Cl_amplitude"], nlohmann::json({0.25, 0.339}));
  EXPECT_EQ(re100["accepted_range"]["St"], nlohmann::json({0.160, 0.175}));
}
