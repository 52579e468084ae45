// DIR/Snakefile: the study as a Snakemake workflow whose rules are the same koi commands the local
// runner uses, so `snakemake --cores N` or a SLURM submission runs it with no change to koi.
#include <filesystem>

#include "koi/study.hpp"

namespace koi::study {

namespace fs = std::filesystem;

std::string python_string(const std::string& s) { return nlohmann::json(s).dump(); }

namespace {
const auto py = python_string;
}  // namespace

std::string write_snakefile(const Spec& spec, const std::string& dir, const RunSettings& settings) {
  const std::vector<Point> points = prepare_points(spec, dir, settings);
  const std::string abs_dir = fs::absolute(dir).lexically_normal().string();
  std::string s =
      "# Written by `koi study " + spec.path + " -o " + dir + " --snakefile` (docs/pipeline.md, \"Studies on Snakemake\n"
      "# and SLURM\"). One job per point (a plain koi simulate, the command in points/<name>/command.sh), then\n"
      "# koi study --collect for study.csv and study.html. Here: snakemake -s Snakefile --cores 2\n"
      "# SLURM without accounting: snakemake --cluster \"sbatch -p PARTITION -c {threads}\" --jobs 8\n"
      "# SLURM with accounting (Snakemake 7.21+): snakemake --slurm --default-resources slurm_partition=PARTITION --jobs 8\n";
  s += "KOI = " + py(settings.koi_executable) + "\n";
  s += "SPEC = " + py(fs::absolute(spec.path).lexically_normal().string()) + "\n";
  s += "STUDY_DIR = " + py(abs_dir) + "\n";
  s += "THREADS = " + std::to_string(std::max(1, settings.threads_per_point)) + "  # per point (koi simulate --threads)\n";
  s += "POINTS = [\n";
  for (const Point& p : points) s += "    " + py(p.name) + ",\n";
  s += "]\n\nworkdir: STUDY_DIR\nwildcard_constraints:\n    point=\"[^/]+\"\nlocalrules: all, collect\n\n";
  s += "rule all:\n    input: \"study.csv\"\n\n";
  s += "rule point:\n"
       "    input: \"points/{point}/case.json\"\n"
       "    output: \"points/{point}/result.json\"\n"
       "    threads: THREADS\n"
       "    params: koi=KOI\n"
       "    shell: \"{params.koi:q} simulate {input:q} -o points/{wildcards.point} --threads {threads} "
       ">> points/{wildcards.point}/koi.log 2>&1\"\n\n";
  s += std::string("rule collect:\n") +
       "    input: expand(\"points/{point}/result.json\", point=POINTS)\n"
       "    output: \"study.csv\", \"study.html\"\n"
       "    params: koi=KOI, spec=SPEC, dir=STUDY_DIR\n"
       "    shell: \"{params.koi:q} study {params.spec:q} -o {params.dir:q} --collect" +
       (settings.quick ? " --quick" : "") +
       (spec.cells_per_length_override ? " --cells-per-length " + std::to_string(spec.cells_per_length_override) : "") +
       "\"\n";
  const std::string path = (fs::path(dir) / "Snakefile").string();
  write_file_atomic(path, s);
  return path;
}

}  // namespace koi::study
