#include "fuzz/fuzz_parsers.h"

#include <cstdlib>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/label_files.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/stray_capture.h"
#include "scenelabel/io/sunrgbd_files.h"
#include "scenelabel/util/error.h"

namespace scenelabel::fuzz {
namespace fs = std::filesystem;

const std::vector<FuzzParser>& FuzzParsers() {
  static const std::vector<FuzzParser> parsers = {
      {"annotations", "annotations.json", [](const fs::path& p) { ReadAnnotations(p); }},
      {"metadata", "metadata.json", [](const fs::path& p) { ReadMetadata(p); }},
      {"frames_csv", "frames.csv", [](const fs::path& p) { ReadFramesCsv(p); }},
      {"odometry_csv", "odometry.csv", [](const fs::path& p) { ReadStrayOdometry(p, 60.0); }},
      {"tum", "groundtruth.txt", [](const fs::path& p) { ReadTumTrajectory(p); }},
      {"trajectory_log", "trajectory.log", [](const fs::path& p) { ReadTrajectoryLog(p); }},
      {"intrinsics", "camera_intrinsics.json", [](const fs::path& p) { ReadCameraIntrinsics(p); }},
      {"camera_matrix", "camera_matrix.csv", [](const fs::path& p) { ReadCameraMatrixCsv(p); }},
      {"npy", "000000.npy", [](const fs::path& p) { ReadNpyDepth(p); }},
      {"sunrgbd_calib", "000001.txt", [](const fs::path& p) { ReadSunRgbdCalib(p); }},
      {"sunrgbd_label", "000001.txt", [](const fs::path& p) { ReadSunRgbdLabels(p); }},
      {"label_csv", "000000.csv",
       [](const fs::path& p) {
         // The three per-frame CSVs of labels/ share the reader; try each header.
         try {
           ReadBbox2dCsv(p);
         } catch (const InputError&) {
         }
         try {
           ReadBbox3dCsv(p);
         } catch (const InputError&) {
         }
         ReadKeypointsCsv(p);
       }},
  };
  return parsers;
}

const FuzzParser& FindFuzzParser(const std::string& name) {
  for (const FuzzParser& p : FuzzParsers())
    if (p.name == name) return p;
  std::abort();
}

void ParseOrReject(const FuzzParser& parser, const fs::path& path) {
  try {
    parser.parse(path);
  } catch (const InputError&) {
  }
}

}  // namespace scenelabel::fuzz
