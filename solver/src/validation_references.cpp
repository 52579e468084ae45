// The published values `koi validate` compares with, each with the place it was read. The primary
// papers could not be opened from this project's sessions (the search tools reach public code and
// documentation, not the journals), so most numbers come from tables that quote them: secondary
// sources, named in `found_in`. A value no reachable source gives is left out rather than carried
// from memory (docs/validation.md, "Reference values").
#include <stdexcept>

#include "koi/validation.hpp"

namespace koi::solver {
namespace {

constexpr const char* kMingZhang =
    "Table 1 of Ming & Zhang 2009, Chinese J. Aeronautics 22:480 (a secondary source), as transcribed in "
    "matteocirimelli/cyl_paper_postpro, VALIDATION.md (commit 748e3fb7)";

// C_D ± x in these tables is the drag's fluctuation about its mean (half peak-to-peak), not an
// uncertainty; it is kept as Cd_amplitude.
std::vector<PublishedReference> cylinder_re100() {
  return {
      {"Liu, Zheng & Sung 1998, J. Comput. Phys. 139:35",
       "a third-party solver's validation table (St 0.164, C_D 1.350, C_L 0.339) and the Wolf Dynamics "
       "cylinder tutorial as quoted by a third-party reference audit (C_L 0.339)",
       {{"Cd_mean", 1.350}, {"Cl_amplitude", 0.339}, {"St", 0.164}}},
      {"Russell & Wang 2003, J. Comput. Phys. 191:177", kMingZhang,
       {{"Cd_mean", 1.38}, {"Cd_amplitude", 0.007}, {"Cl_amplitude", 0.322}, {"St", 0.169}}},
      {"Calhoun 2002, J. Comput. Phys. 176:231", kMingZhang,
       {{"Cd_mean", 1.35}, {"Cd_amplitude", 0.014}, {"Cl_amplitude", 0.300}, {"St", 0.175}}},
      // Its C_D is left out: three secondary sources give 1.364, 1.36 and 1.386.
      {"Braza, Chassaing & Ha Minh 1986, J. Fluid Mech. 165:79",
       "St and C_L in two third-party validation tables; C_D left out (they give 1.364, 1.36 and 1.386)",
       {{"Cl_amplitude", 0.25}, {"St", 0.160}}},
      {"Kim, Kim & Choi 2001, J. Comput. Phys. 171:132", kMingZhang,
       {{"Cd_mean", 1.33}, {"Cl_amplitude", 0.320}, {"St", 0.165}}},
      {"Park, Kwon & Choi 1998",
       "Table 1 of Qu et al. 2013 as quoted by a third-party reference audit, and a third-party solver's "
       "validation table",
       {{"Cd_mean", 1.33}, {"Cl_amplitude", 0.33}, {"St", 0.165}}},
  };
}

// Calhoun's and Russell & Wang's Re = 200 values were found nowhere reachable and are left out.
std::vector<PublishedReference> cylinder_re200() {
  return {
      {"Braza, Chassaing & Ha Minh 1986, J. Fluid Mech. 165:79",
       "the Lethe CFD documentation (a secondary source: chaos-polymtl/lethe, doc/source/examples/"
       "incompressible-flow/2d-transient-flow-around-cylinder); one stored version prints C_L as +-0.075 "
       "beside Lethe's own +-0.072, a slipped decimal: the others print +-0.75 and +-0.72",
       {{"Cd_mean", 1.40}, {"Cd_amplitude", 0.05}, {"Cl_amplitude", 0.75}, {"St", 0.20}}},
      {"Liu, Zheng & Sung 1998, J. Comput. Phys. 139:35",
       "djeada/OpenFoam-Tutorials, projects/03_flow_around_cylinder/README.md (a secondary source, itself "
       "quoting the Re = 200 tables of two later papers)",
       {{"Cd_mean", 1.31}, {"Cd_amplitude", 0.049}, {"Cl_amplitude", 0.69}, {"St", 0.192}}},
  };
}

// Dütsch et al.'s own grid study (their Table 1, time step T/720): the finest grid is the
// reference, the coarser two show how far their values moved with the grid.
std::vector<PublishedReference> oscillating_cylinder() {
  const std::string found_in =
      "Table 1 as transcribed in davecats/cutCellIBM, validation/reference_oscillatingCylinder.py "
      "(commit 67ffc44e) and doc/validationSuite.md (a secondary source)";
  const std::string paper = "Dütsch, Durst, Becker & Lienhart 1998, J. Fluid Mech. 360:249";
  return {
      {paper + ", grid C (finest, 384 cells on the perimeter)", found_in, {{"Cd", 2.09}, {"Ci", 1.45}}},
      {paper + ", grid B1 (192 cells on the perimeter)", found_in, {{"Cd", 2.10}, {"Ci", 1.45}}},
      {paper + ", grid A (96 cells on the perimeter)", found_in, {{"Cd", 2.15}, {"Ci", 1.42}}},
  };
}

}  // namespace

std::vector<PublishedReference> published_references(const std::string& case_name) {
  if (case_name == "taylor-green")
    return {{"Taylor & Green 1937, Proc. R. Soc. A 158:499: the exact decaying vortex", "", {}}};
  if (case_name == "cylinder-re100") return cylinder_re100();
  if (case_name == "cylinder-re200") return cylinder_re200();
  if (case_name == "oscillating-cylinder") return oscillating_cylinder();
  if (case_name == "impulsive-cylinder-re550")
    return {{"Koumoutsakos & Leonard 1995, J. Fluid Mech. 296:1, C_D(T) at Re = 550",
             "their figure as digitized by cuIBM (barbagroup/cuIBM, validation-data/cylinderRe550-KL95.txt, "
             "commit 1c740f5e): 32 points, data/reference/koumoutsakos_leonard_1995_re550_cd.csv",
             {}}};
  std::string known;
  for (const auto& c : validation_cases()) known += (known.empty() ? "" : ", ") + c;
  throw std::invalid_argument("unknown validation case '" + case_name + "' (known: " + known + ")");
}

}  // namespace koi::solver
