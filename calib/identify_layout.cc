// IdentifyLayout (calib/identify.h): where each quantity lives in an identification's parameter
// vector, and its label. Apart from calib/identify.cc because the light commands (`avs check`
// reads as-built files, whose notes name parameters) use it: identify.cc needs Ceres and OpenCV's
// calib3d, which the executable must not load at start-up (tests/apps/startup_test.cc).
#include "calib/identify.h"

namespace avs {

IdentifyLayout::IdentifyLayout(const Head& head, bool estimate_intrinsics)
    : IdentifyLayout(head, std::vector<TargetMount>{TargetMount{}}, estimate_intrinsics) {}

IdentifyLayout::IdentifyLayout(const Head& head, const std::vector<TargetMount>& targets, bool estimate_intrinsics)
    : num_links(head.num_links()), num_cameras(head.num_cameras()), intrinsics(estimate_intrinsics) {
  for (int k = 0; k < head.num_errors(); ++k) labels.push_back(head.ErrorLabel(k));
  static const char* kPose[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  for (const Camera& c : head.cameras())
    for (const char* p : kPose) labels.push_back("mount[" + c.name + "]." + p);
  // One default static target keeps the labels of the arrangement before issue 13: "target.tx".
  const bool plain = targets.size() == 1 && targets[0].name == "target";
  for (const TargetMount& t : targets) {
    if (t.placement == TargetPlacement::kFree) {
      target_block.push_back(-1);
      continue;
    }
    target_block.push_back(num_target_blocks++);
    const std::string prefix = plain ? std::string("target.") : "target[" + t.name + "].";
    for (const char* p : kPose) labels.push_back(prefix + p);
  }
  if (estimate_intrinsics) {
    static const char* kIntr[kIntrinsicsSize] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
    for (const Camera& c : head.cameras())
      for (const char* p : kIntr) labels.push_back("intrinsics[" + c.name + "]." + p);
  }
}

int IdentifyLayout::AddPoseBlock(Kind kind, const std::string& name, int link) {
  const int offset = PoseBlockOffset(static_cast<int>(pose_blocks.size()));
  pose_blocks.push_back({kind, name, link});
  static const char* kPose[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  for (const char* p : kPose) labels.push_back((kind == Kind::kDevice ? "device[" : "tool[") + name + "]." + p);
  return offset;
}

IdentifyLayout::Kind IdentifyLayout::KindOf(int i) const {
  if (i < 4 * num_links) return Kind::kLinkError;
  if (i < MountOffset(0) + 6 * num_cameras) return Kind::kMount;
  if (i < IntrinsicsOffset(0)) return Kind::kTarget;
  if (i < PoseBlockOffset(0)) return Kind::kIntrinsics;
  return pose_blocks[PoseBlockOf(i)].kind;
}

int IdentifyLayout::BlockSize(int i) const {
  switch (KindOf(i)) {
    case Kind::kLinkError: return 4;
    case Kind::kMount:
    case Kind::kTarget:
    case Kind::kDevice:
    case Kind::kTool: return 6;
    case Kind::kIntrinsics: return kIntrinsicsSize;
  }
  return 0;
}

int IdentifyLayout::BlockStart(int i) const {
  switch (KindOf(i)) {
    case Kind::kLinkError: return 4 * (i / 4);
    case Kind::kMount: return MountOffset((i - MountOffset(0)) / 6);
    case Kind::kTarget: {
      const int base = MountOffset(0) + 6 * num_cameras;
      return base + 6 * ((i - base) / 6);
    }
    case Kind::kIntrinsics: return IntrinsicsOffset((i - IntrinsicsOffset(0)) / kIntrinsicsSize);
    case Kind::kDevice:
    case Kind::kTool: return PoseBlockOffset(PoseBlockOf(i));
  }
  return 0;
}

int IdentifyLayout::TargetOf(int i) const {
  const int block = (i - (MountOffset(0) + 6 * num_cameras)) / 6;
  for (size_t t = 0; t < target_block.size(); ++t)
    if (target_block[t] == block) return static_cast<int>(t);
  return -1;
}

}  // namespace avs
