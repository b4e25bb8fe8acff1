#pragma once
// What the identification reads: corner observations of known targets, seen by the head's
// cameras in frames taken at known joint values. Each target is static, carried by a link or
// moved by hand (model/head.h TargetMount; issue 13). Adapter-free: the dataset/detection front end
// (or a test) fills a CaptureData and calls IdentifyHead (calib/identify.h).
//
// Units: target points in mm (target frame), joints in internal units (rad, mm), pixels in
// OpenCV's convention (pixel centres at integer coordinates, x right, y down).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "calib/camera_model.h"
#include "model/head.h"

namespace avs {

struct CornerObservation {
  int frame = 0;                   // index into CaptureData::frame_joints
  int camera = 0;                  // head camera index
  int target = 0;                  // index into CaptureData::Targets()
  int tag_id = 0;                  // the target's feature id: AprilTag id, ChArUco corner id,
                                   // chessboard inner-corner index (row-major); for reports
  int corner = 0;                  // 0..3 the tag's corner (AprilTag), 0 otherwise (for reports)
  Eigen::Vector3d target_point = Eigen::Vector3d::Zero();  // mm, target frame
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();         // px, OpenCV convention
};

// The placement rule, in one place: the targets the head file declares (their placements), or,
// when it declares none, `count` static targets (named "target"; the arrangement before issue
// 13). calib/dataset.h's DatasetTargetPlacements names them after their files.
inline std::vector<TargetMount> DeclaredOrStaticTargets(const Head* head, int count) {
  if (head && !head->targets().empty()) return head->targets();
  return std::vector<TargetMount>(count);
}

struct CaptureData {
  const Head* head = nullptr;                  // the nominal head; not owned, must outlive
  std::vector<CameraIntrinsics> intrinsics;    // one per head camera (start values if estimated)
  std::vector<Eigen::VectorXd> frame_joints;   // per frame, head.num_joints() values
  std::vector<std::string> frame_ids;          // per frame, for reports (may be empty: "#i")
  std::vector<CornerObservation> observations;
  // The targets observations refer to. Empty: the head's declared targets (Head::targets()), or,
  // when it declares none, one static target named "target" (the arrangement before issue 13).
  std::vector<TargetMount> targets;

  std::vector<TargetMount> Targets() const { return targets.empty() ? DeclaredOrStaticTargets(head, 1) : targets; }

  int num_frames() const { return static_cast<int>(frame_joints.size()); }
  std::string FrameName(int frame) const {
    return frame < static_cast<int>(frame_ids.size()) ? frame_ids[frame] : "#" + std::to_string(frame);
  }
};

}  // namespace avs
