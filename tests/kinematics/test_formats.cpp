// Case and midline formats: round trips and one-line errors for bad input (docs/formats.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include <unistd.h>

#include "koi/formats.hpp"

using namespace koi;
namespace fs = std::filesystem;

static std::string case_path(const char* name) {
  return std::string(KOI_SOURCE_DIR) + "/data/cases/" + name + ".json";
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("koi_test_" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

TEST(CaseFormat, PaperValuesAndReynoldsNumber) {
  Case mt = read_case(case_path("mt")), ht = read_case(case_path("ht"));
  EXPECT_DOUBLE_EQ(mt.kinematics.T_s, 0.16);
  EXPECT_DOUBLE_EQ(ht.kinematics.A_max_L, 0.175);
  // Paper, Sec. II.C: Re = L²ρ/(μT) = 1.92e4 (MT) and 0.96e4 (HT).
  EXPECT_NEAR(mt.reynolds(), 1.92e4, 0.01e4);
  EXPECT_NEAR(ht.reynolds(), 0.96e4, 0.01e4);
}

TEST(CaseFormat, RoundTrip) {
  TempDir tmp;
  Case c = read_case(case_path("ht"));
  c.kinematics.bend.quadratic_L = 0.03;
  c.extra["fit"] = {{"rms_residual_L", 0.001}};
  c.simulation.periodic_tolerance = 0.01;
  c.simulation.far_field = "closed";
  write_case(c, tmp.file("c.json"));
  Case d = read_case(tmp.file("c.json"));
  EXPECT_EQ(case_to_json(c), case_to_json(d));
  EXPECT_DOUBLE_EQ(d.simulation.periodic_tolerance, 0.01);
  EXPECT_EQ(d.simulation.far_field, "closed");
  EXPECT_EQ(case_to_json(d)["format"], "koi.fit/1");
}

// Each bad field gives a FormatError naming the file and the field.
struct BadCase {
  const char* pointer;
  nlohmann::json value;
  const char* expect;
};

class BadCaseFiles : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadCaseFiles, OneLineErrorNamingFileAndField) {
  TempDir tmp;
  nlohmann::json j = nlohmann::json::parse(read_file(case_path("mt")));
  const BadCase& bad = GetParam();
  nlohmann::json::json_pointer ptr(bad.pointer);
  if (bad.value.is_null())  // null means: remove the field
    j[ptr.parent_pointer()].erase(ptr.back());
  else
    j[ptr] = bad.value;
  std::string path = tmp.file("bad.json");
  std::ofstream(path) << j.dump();
  try {
    read_case(path);
    FAIL() << "accepted " << bad.pointer;
  } catch (const FormatError& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(bad.expect), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fields, BadCaseFiles,
    ::testing::Values(BadCase{"/kinematics/lambda_L", 0.0, "kinematics.lambda_L must be > 0"},
                      BadCase{"/kinematics/lambda_L", -1.0, "kinematics.lambda_L must be > 0"},
                      BadCase{"/kinematics/T_s", 0.0, "kinematics.T_s must be > 0"},
                      BadCase{"/kinematics/X0_L", 1.0, "kinematics.X0_L must lie in [0, 1)"},
                      BadCase{"/kinematics/X0_L", -0.1, "kinematics.X0_L must be >= 0"},
                      BadCase{"/kinematics/A_max_L", -0.01, "kinematics.A_max_L must be >= 0"},
                      BadCase{"/kinematics/T_s", "fast", "kinematics.T_s must be a number"},
                      BadCase{"/body/length_m", -2.0, "body.length_m must be > 0"},
                      BadCase{"/body/profile", "NACA2412", "body.profile must be NACA00xx"},
                      BadCase{"/format", "koi.case/9", "format is \"koi.case/9\""},
                      BadCase{"/kinematics/burst_envelope/ramp_T", 1.0, "ramp_T must be at most half"},
                      BadCase{"/fluid/viscosity_Pa_s", 0.0, "fluid.viscosity_Pa_s must be > 0"},
                      BadCase{"/kinematics", nullptr, "kinematics is missing"},
                      BadCase{"/simulation/periodic_tolerance", 0.5, "simulation.periodic_tolerance must be a fraction below 0.5"},
                      BadCase{"/simulation/periodic_tolerance", -0.01, "simulation.periodic_tolerance must be >= 0"},
                      BadCase{"/simulation/far_field", "shut", "simulation.far_field must be \"open\" or \"closed\""},
                      BadCase{"/simulation/far_field", 1, "simulation.far_field must be a string"},
                      // Values koi simulate's flags refuse are refused in the case too, before any
                      // conversion to int (1e300 cells would be undefined behaviour).
                      BadCase{"/simulation/cells_per_length", 1e300, "simulation.cells_per_length must lie in 16..4096"},
                      BadCase{"/simulation/cells_per_length", 8, "simulation.cells_per_length must lie in 16..4096"},
                      BadCase{"/simulation/cells_per_length", 64.5, "simulation.cells_per_length must be a whole number"},
                      BadCase{"/simulation/cycles", 1e12, "simulation.cycles must lie in 1..10000"},
                      BadCase{"/simulation/domain_L", 1.5, "simulation.domain_L must lie in 2..100"},
                      BadCase{"/simulation/domain_height_L", 1e300, "simulation.domain_height_L must lie in 1..100"},
                      BadCase{"/kinematics/burst_envelope/cycles", 1e300, "burst_envelope.cycles must lie in 0..1e+06"},
                      BadCase{"/body/length_m", 5e299, "body.length_m must lie in 1e-4..100 m"}));

// JSON has no NaN or infinity: a number too large for a double (1e999) is refused as the file is
// parsed, and a case built in memory (koi run builds some) is held to finite numbers too.
TEST(CaseFormat, InfiniteNumbersAreRefused) {
  TempDir tmp;
  std::string text = read_file(case_path("mt"));
  const auto at = text.find("\"T_s\"");
  ASSERT_NE(at, std::string::npos);
  const auto value = text.find(':', at) + 1, end = text.find_first_of(",}\n", value);
  text.replace(value, end - value, " 1e999");
  const std::string path = tmp.file("inf.json");
  std::ofstream(path) << text;
  try {
    read_case(path);
    ADD_FAILURE() << "accepted T_s = 1e999";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": malformed JSON: a number is out of the range of a double");
  }
  const nlohmann::json mt = nlohmann::json::parse(read_file(case_path("mt")));
  for (const char* field : {"/kinematics/T_s", "/kinematics/phi0_rad", "/kinematics/bend/linear_L", "/fluid/density_kg_m3"})
    for (double bad : {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
      nlohmann::json j = mt;
      j[nlohmann::json::json_pointer(field)] = bad;
      try {
        case_from_json(j, "mem");
        ADD_FAILURE() << "accepted " << field << " = " << bad;
      } catch (const FormatError& e) {
        EXPECT_NE(std::string(e.what()).find("must be a finite number"), std::string::npos) << e.what();
      }
    }
}

TEST(FileNames, NamesFromInputsStayOneComponent) {
  for (const char* ok : {"bout01", "fish A (2024)", "larva.trial-3", "..x", "\u00e9t\u00e9"})
    EXPECT_EQ(checked_file_name(ok, "m.json", "bout name"), ok);
  const std::pair<std::string, const char*> bad[] = {
      {"", "it is empty"},
      {".", "it names a folder"},
      {"..", "it names a folder"},
      {"../../x", "path separator"},
      {"/tmp/x", "path separator"},
      {"a/b", "path separator"},
      {"a\\b", "path separator"},
      {"a\nb", "control character"},
      {std::string("a\0b", 3), "control character"},
      {std::string(201, 'x'), "longer than 200 bytes"}};
  for (const auto& [name, why] : bad) {
    try {
      checked_file_name(name, "m.json", "bout name");
      ADD_FAILURE() << "accepted \"" << name << "\"";
    } catch (const FormatError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind("m.json: bout name \"", 0), 0u) << msg;
      EXPECT_NE(msg.find(why), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line, control characters escaped: " << msg;
    }
  }
}

TEST(CaseFormat, MalformedJsonAndMissingFile) {
  TempDir tmp;
  std::string path = tmp.file("broken.json");
  std::ofstream(path) << "{\"format\": \"koi.case/1\", \"body\": ";
  EXPECT_THROW(
      {
        try {
          read_case(path);
        } catch (const FormatError& e) {
          EXPECT_NE(std::string(e.what()).find(path + ": malformed JSON"), std::string::npos);
          throw;
        }
      },
      FormatError);
  EXPECT_THROW(read_case(tmp.file("nope.json")), FormatError);
}

TEST(MidlineFormat, JsonAndCsvRoundTripKeepFlaggedFrames) {
  TempDir tmp;
  MidlineSet m;
  m.source = "unit";
  m.fps = 100;
  m.fps_source = "flag";
  m.pixels_per_metre = 5000;
  for (int f = 0; f < 3; ++f) {
    MidlineFrame fr;
    fr.frame = f;
    fr.time_s = f / 100.0;
    if (f == 1) {
      fr.flag = "no fish found";
      fr.quality = 0;
    } else {
      for (int p = 0; p < 21; ++p) {
        fr.points_px.emplace_back(10.0 + p, 20.0 - 0.5 * p);
        fr.points_m.emplace_back((10.0 + p) / 5000, (20.0 - 0.5 * p) / 5000);
        fr.half_width_px.push_back(3.0 - p * 0.1);
      }
      fr.length_m = 20 * std::hypot(1.0, 0.5) / 5000;
    }
    m.frames.push_back(fr);
  }
  write_midlines(m, tmp.file("m.json"));
  MidlineSet j = read_midlines(tmp.file("m.json"));
  ASSERT_EQ(j.frames.size(), 3u);
  EXPECT_EQ(j.frames[1].flag, "no fish found");
  EXPECT_DOUBLE_EQ(j.frames[2].points_px[20].x(), 30.0);

  write_midlines_csv(m, tmp.file("m.csv"));
  std::ifstream in(tmp.file("m.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "frame,time_s,point,x_px,y_px,x_m,y_m,half_width_px,quality,flag");
  MidlineSet c = read_midlines(tmp.file("m.csv"));
  ASSERT_EQ(c.frames.size(), 3u);
  EXPECT_EQ(c.frames[1].flag, "no fish found");
  EXPECT_TRUE(std::isnan(c.frames[1].points_m[0].x()));
  EXPECT_NEAR(c.frames[2].points_m[20].y(), m.frames[2].points_m[20].y(), 1e-12);
  EXPECT_NEAR(c.frames[0].length_m, m.frames[0].length_m, 1e-9);
  EXPECT_NEAR(c.fps, 100.0, 1e-9);
}

// Found by the midline fuzz target (tests/kinematics/fuzz): what the CSV reader accepts, the JSON
// writer must write and the JSON reader read back.
TEST(MidlineFormat, CsvToJsonRoundTripOfOddRows) {
  TempDir tmp;
  const std::string header = std::string(kMidlineCsvHeader) + "\n";
  const std::string no_time = tmp.file("no_time.csv");
  std::ofstream(no_time) << header << "0,,0,1,2,0.001,-0.002,1,1,\n";
  try {
    read_midlines(no_time);
    ADD_FAILURE() << "accepted a row without time_s (written as null, refused on reading the JSON)";
  } catch (const FormatError& e) {
    EXPECT_EQ(std::string(e.what()), no_time + ": line 2: time_s and quality must be finite numbers");
  }
  const std::string odd_flag = tmp.file("odd_flag.csv");
  std::ofstream(odd_flag) << header << "0,0,0,1,2,0.001,-0.002,1,0.5,bad \xAF byte\n";
  write_midlines(read_midlines(odd_flag), tmp.file("odd_flag.json"));
  EXPECT_EQ(read_midlines(tmp.file("odd_flag.json")).frames.at(0).flag, "bad \xEF\xBF\xBD byte");  // U+FFFD
}

// Issue 18, class 5: the CSV reader places rows by their `point` column (before, it took them in
// row order, so rows listed tail first were read as a reversed body) and refuses what the column
// cannot resolve, naming the line.
TEST(MidlineFormat, CsvRowsArePlacedByTheirPointColumn) {
  TempDir tmp;
  const std::string header = std::string(kMidlineCsvHeader) + "\n";
  auto row = [](int frame, int point) {
    const double t = frame / 100.0, x = 10.0 + point, y = 20.0 - point;
    return std::to_string(frame) + "," + std::to_string(t) + "," + std::to_string(point) + "," + std::to_string(x) + "," +
           std::to_string(y) + "," + std::to_string(x / 1000) + "," + std::to_string(-y / 1000) + ",2,1,\n";
  };
  std::string forward = header, backward = header;
  for (int f = 0; f < 2; ++f)
    for (int p = 0; p < 5; ++p) forward += row(f, p), backward += row(f, 4 - p);
  std::ofstream(tmp.file("forward.csv")) << forward;
  std::ofstream(tmp.file("backward.csv")) << backward;
  const MidlineSet a = read_midlines(tmp.file("forward.csv")), b = read_midlines(tmp.file("backward.csv"));
  ASSERT_EQ(b.frames.size(), 2u);
  ASSERT_EQ(b.frames[1].points_px.size(), 5u);
  for (int p = 0; p < 5; ++p) {
    EXPECT_DOUBLE_EQ(b.frames[1].points_px[p].x(), 10.0 + p) << "point " << p;
    EXPECT_DOUBLE_EQ(b.frames[1].points_m[p].y(), a.frames[1].points_m[p].y());
  }
  EXPECT_DOUBLE_EQ(b.frames[0].length_m, a.frames[0].length_m);

  struct Bad {
    std::string name, rows, message;
  };
  const std::vector<Bad> bad = {
      {"twice", row(0, 0) + row(0, 1) + row(0, 1) + row(0, 2), "line 4: point 1 of frame 0 listed twice (first at line 3)"},
      {"gap", row(0, 0) + row(0, 1) + row(0, 2) + row(1, 0) + row(1, 2),
       "frame 1 (line 5) lacks point 1: every frame lists points 0 (snout) to 2"},
      {"split", row(0, 0) + row(0, 1) + row(1, 0) + row(1, 1) + row(0, 2), "line 6: frame 0 after frame 1: frames must increase"},
      {"time", row(0, 0) + "0,0.5,1,1,1,0.001,-0.001,2,1,\n", "line 3: time_s, quality or flag differs from frame 0's first row (line 2)"},
      {"index", row(0, 0) + "0,0,1.5,1,1,0.001,-0.001,2,1,\n", "line 3: point must be a whole number from 0 to 4095 (got \"1.5\")"},
  };
  for (const auto& c : bad) {
    const std::string path = tmp.file(c.name + ".csv");
    std::ofstream(path) << header << c.rows;
    try {
      read_midlines(path);
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const FormatError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(c.message), std::string::npos) << c.name << ": " << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

// A kill between an atomic write's temp file and its rename leaves <name>.tmp.<pid>; the next run
// removes those whose process is gone, keeps a live writer's, and with `below` looks in every
// subfolder (koi run's stage folders). 999999999 is above Linux's largest pid (2^22), so no
// process has it.
TEST(AtomicWrites, OrphanedTempFilesAreRemovedAndLiveOnesKept) {
  const fs::path dir = fs::temp_directory_path() / ("koi_orphans_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "bouts" / "b0");
  const std::string dead = ".tmp.999999999", live = ".tmp." + std::to_string(::getpid());
  for (const fs::path& p : {dir / ("fit.json" + dead), dir / ("fit.json" + live), dir / "bouts" / "b0" / ("sim.json" + dead),
                            dir / "notes.tmp.txt"})
    std::ofstream(p) << "x";
  EXPECT_EQ(remove_orphaned_temp_files(dir.string()), 1);
  EXPECT_FALSE(fs::exists(dir / ("fit.json" + dead)));
  EXPECT_TRUE(fs::exists(dir / ("fit.json" + live)));
  EXPECT_TRUE(fs::exists(dir / "notes.tmp.txt"));  // not a pid after .tmp.
  EXPECT_TRUE(fs::exists(dir / "bouts" / "b0" / ("sim.json" + dead)));  // not below without `below`
  EXPECT_EQ(remove_orphaned_temp_files(dir.string(), true), 1);
  EXPECT_FALSE(fs::exists(dir / "bouts" / "b0" / ("sim.json" + dead)));
  fs::remove_all(dir);
}
