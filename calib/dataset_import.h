#pragma once
// `avs dataset import`: a capture manifest (docs/dataset-format.md) from a folder of images and a
// joint log, as a real capture produces them (docs/formats.md, "A dataset from a real capture").
//
// Images: every image file under the folder (png, jpg, jpeg, bmp, tif, tiff, pgm, ppm). A file
// belongs to the camera whose name is one of the tokens of its path relative to the folder
// (folders, and the file name split at '-' and '_'): left/000123.png, f000-left.png,
// cam_right_17.jpg. The other tokens, joined by '-', are the frame key: "000123", "f000", "cam-17".
// Joint log (CSV, or YAML/JSON): one row per reading; its first column `id` pairs rows with image
// keys by name, `time` by timestamp (the key read as a number in the log's time unit, the nearest
// reading within max_time_offset). Every head joint must be in the log.
//   CSV:   id,pan[deg],tilt[deg],slide[mm]        (each joint column says its unit)
//          f000,-41.9,-7.9,12.5
//   YAML:  {units: {length: mm, angle: deg}, frames: [{id: f000, joints: {pan: -41.9, ...}}, ...]}
//          (`time: 1702631.25` instead of `id` for timestamps; JSON is the same in JSON syntax)
// Every image that matches no camera, several cameras, no reading or several readings, every
// reading without an image of each camera, and every image whose size differs from its camera's
// (or from the intrinsics file's) is listed in `problems`; the rest become frames.
#include <map>
#include <string>
#include <vector>

#include "model/head.h"

namespace avs::calib {

struct DatasetImportOptions {
  std::string images_dir;
  std::string joints_path;
  std::string head_path;    // the head file the manifest names
  std::string target_path;  // the target file the manifest names
  std::map<std::string, std::string> intrinsics_files;  // camera name -> camera file (optional)
  std::string manifest_path;  // where the manifest will be written (paths are made relative to it)
  double max_time_offset = 0;  // time pairing: the log's time unit; > 0 required then
};

struct DatasetImportResult {
  std::string manifest;                 // the manifest's text
  int frames = 0;
  std::vector<std::string> problems;    // one line per unmatched or ambiguous file or reading
};

// Throws io::InputError for a joint log that cannot be used (naming file, line, field: a missing
// joint, a unit, a number) and for options that do not make sense; IoError for unreadable files.
DatasetImportResult ImportDataset(const DatasetImportOptions& options);

}  // namespace avs::calib
