#pragma once
// Detection front end (`avs detect`): every target of a dataset (AprilTag boards through
// libapriltag, chessboards and ChArUco boards through OpenCV, calib/opencv_board_detect.h) in
// every image, in parallel, with a cache beside the manifest. Each detection names its target
// (index into Dataset::targets). Corners are in avs's pixel convention (OpenCV's: pixel centres
// at integer coordinates; the one conversion from libapriltag's is in calib/apriltag_adapter.cc)
// and in the corner order of TagCorners / FeaturePoint (calib/target.h).
#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "calib/apriltag_adapter.h"
#include "calib/dataset.h"
#include "model/progress.h"

namespace avs::calib {

inline constexpr const char* kDetectionsName = "detections.yaml";
// -2: keyed also on each image's decoded size and on the target's layout (ids on the board), so
// a cache is never reused for a manifest or target it was not computed from.
// -3: several targets of every kind: keyed on each target's kind and all its parameters (and the
// OpenCV detectors' flags); tags carry their target index; point features and boards not found.
// -4: tags and points as blocks of rows (io::YamlNode::ForEachNumberRow), and
// settings.refine_corners (calib/tag_corners.h).
// -5: a tag whose corner refinement fails is dropped ("corner refinement failed"), not kept with
// libapriltag's corners (a -4 cache may hold such tags: it is recomputed).
inline constexpr const char* kDetectionsFormat = "avs-detections-5";

struct TagDetection {
  int target = 0;                          // index into Dataset::targets
  int tag_id = -1;
  std::array<Eigen::Vector2d, 4> corners;  // px, OpenCV convention, TagCorners order
  double decision_margin = 0;              // libapriltag's decision margin (higher: more certain)
  int hamming = 0;                         // bits corrected
};

enum class ImageStatus { kOk, kMissing, kUnreadable, kWrongSize };
const char* ImageStatusName(ImageStatus s);  // "ok", "missing", "unreadable", "wrong size"

// A detection that was dropped, and why.
struct DroppedTag {
  int tag_id = -1;
  std::string reason;  // "not on the target", "seen twice in the image" or kRefinementFailed
};
// The reason of a tag dropped because its corners could not be refined (AprilTagSettings::
// refine_corners, calib/tag_corners.h: an edge too short, out of the image, with too few edge
// points, or a corner that would move too far). Such a tag is DROPPED, not kept with
// libapriltag's corners: those carry a bias that the refined ones do not (outwards, growing with
// the image radius through a lens: +0.08 px at the image's edge on the renders of
// docs/arrangements.md) and another accuracy, which one pixel σ for all corners cannot describe;
// they are ~0.5 % of the tags, at the image border or below ~20 px across, so dropping them costs
// almost nothing in precision and nothing biased enters the calibration.
inline constexpr const char* kRefinementFailed = "corner refinement failed";

// A chessboard or ChArUco inner corner (calib/target.h feature id).
struct PointDetection {
  int target = 0;                          // index into Dataset::targets
  int id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // px, OpenCV convention
};

// A target that was looked for and not found in an image (chessboards: all inner corners or none).
struct MissedTarget {
  int target = 0;
  std::string reason;
};

struct ImageDetections {
  int frame = 0, camera = 0;
  std::string path;          // relative to the dataset folder, as in the manifest
  ImageStatus status = ImageStatus::kOk;
  std::string message;       // for a status other than ok: "<manifest>: frame 'f003', camera 'left': ..."
  bool from_cache = false;
  uint64_t size = 0;         // bytes of the image file
  uint64_t fnv1a = 0;        // 64-bit FNV-1a of its bytes
  int width = 0, height = 0; // decoded size, px (0 when not decoded)
  std::vector<TagDetection> tags;  // kept AprilTag detections, sorted by (target, tag id)
  std::vector<PointDetection> points;  // kept chessboard / ChArUco corners, sorted by (target, id)
  std::vector<DroppedTag> dropped;
  std::vector<MissedTarget> missed;    // chessboards not found (listed skips, never partial)
};

struct DetectionSummary {
  int images = 0, images_ok = 0, images_skipped = 0, images_from_cache = 0;
  int tags = 0, dropped_unknown = 0, dropped_duplicate = 0;
  int dropped_unrefined = 0;          // dropped: corner refinement failed (kRefinementFailed)
  int points = 0, boards_missed = 0;  // chessboard / ChArUco corners kept; chessboards not found
  std::vector<std::string> problems;  // one line per skipped image, dropped tag or board not found
  double seconds = 0;                 // wall time of the detection itself
  std::string BriefReport() const;
};

struct DatasetDetections {
  std::vector<std::vector<ImageDetections>> images;  // [frame][camera]
  DetectionSummary summary;
  AprilTagSettings settings;
  std::string cache_path;  // the cache file read/written ("" when none)
};

struct DetectOptions {
  // avs's defaults: libapriltag's, except quad_decimate 1 (at 2, tags about 20 px across are
  // missed; see tests/calib/render_test.cc) and corners refined (libapriltag's straight edge fits
  // are biased through a distorted lens: docs/arrangements.md, "avs calibrate").
  AprilTagSettings detector = [] {
    AprilTagSettings s;
    s.quad_decimate = 1.0;
    s.refine_corners = true;
    return s;
  }();
  int threads = 0;          // 0: all cores; results do not depend on it
  bool read_cache = true;   // reuse cached results of unchanged images (same bytes, size in px, settings and target)
  bool write_cache = true;  // write detections.yaml beside the manifest (atomically)
  ProgressFn progress;
};

// Detects every image. A missing, unreadable or wrongly sized image is skipped (its status and
// message say why) and the rest are processed. Tags not on the target, and tags seen more than
// once in one image (every copy), are dropped and listed. Throws io::IoError only when the cache
// cannot be written.
DatasetDetections DetectDataset(const Dataset& dataset, const DetectOptions& options);

// Detects one decoded grey image against an AprilTag target: kept and dropped tags.
void DetectImage(const AprilTagDetector& detector, const Target& target, const cv::Mat& gray,
                 std::vector<TagDetection>* kept, std::vector<DroppedTag>* dropped);

// The detectors of a list of targets (one libapriltag detector per family, made when first
// needed). Not thread-safe: one per thread. Detect fills im->tags, points, dropped and missed:
// an AprilTag or ArUco marker id is assigned to the one target carrying it (LoadDataset refuses
// targets that share ids), ids on no target and ids seen twice are dropped; chessboards are
// looked for largest first, and one not found entirely is a MissedTarget, never a partial grid.
class TargetDetectors {
 public:
  TargetDetectors(const std::vector<Target>& targets, const AprilTagSettings& settings);
  ~TargetDetectors();
  void Detect(const cv::Mat& gray, ImageDetections* im);

 private:
  const std::vector<Target>& targets_;
  AprilTagSettings settings_;
  std::vector<std::unique_ptr<AprilTagDetector>> apriltag_;  // per target (shared per family)
};

// The cache file, read back (for tools). Throws io::InputError for a malformed file.
DatasetDetections LoadDetections(const std::string& path, const Dataset& dataset);

uint64_t Fnv1a64(const std::string& bytes);

}  // namespace avs::calib
