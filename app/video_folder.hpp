// koi run FOLDER -o DIR: the pipeline on every video of a folder, each a `koi run VIDEO -o
// DIR/<name>` child process, then DIR/index.html and DIR/index.csv (docs/pipeline.md, "A folder
// of videos").
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace koi::cli {

// A folder holding video files (by extension: avi, mp4, mov, mkv, m4v, mpg, mpeg, wmv, webm) is a
// folder of videos; one holding images and no video is an image sequence (koi run tracks it as one
// recording). One holding both is refused (Error): a glob ('FOLDER/*.png') names a sequence.
bool is_video_folder(const std::string& folder);

struct VideoFolderOptions {
  std::string folder, out_dir;
  std::string manifest;  // per-video options; empty: FOLDER/koi.videos.json when it exists
  // The koi run flags given on the command line, passed on to every video's run (a manifest
  // entry's own value replaces the flag's for its video).
  std::vector<std::pair<std::string, std::vector<std::string>>> flags;
  int jobs = 1;
  bool force = false;  // run every video again (and --force is passed on)
  std::string command_line;
  // The same batch in the pieces a workflow engine runs (docs/pipeline.md, "A folder of videos on
  // Snakemake and SLURM"): one video only (its file name in FOLDER), the index only, or
  // DIR/Snakefile whose rules are those two commands.
  std::string only_video;
  bool index_only = false, snakefile = false;
};

// After DIR/index.html and index.csv are written: throws Error "DIR: N of M videos failed" when
// any failed (each with its reason in DIR/<name>/failed.txt and the index), Interrupted on Ctrl-C.
// --only: the video's status (done or failed) is its result, so a failure exits 0 once recorded;
// --index: exits 0 once the index is written, whatever the videos' statuses.
void run_video_folder(const VideoFolderOptions& options);

}  // namespace koi::cli
