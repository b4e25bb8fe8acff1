#include "calib/as_built_io.h"

#include <cmath>

namespace avs {

namespace {
// σ of parameter i, NaN unless the identification measured it (its σ is NaN then too).
double SigmaOf(const IdentificationResult& r, int i) {
  return i < r.sigma.size() && std::isfinite(r.sigma[i]) ? r.sigma[i] : std::nan("");
}
}  // namespace

CameraIntrinsics ToCameraIntrinsics(const io::AsBuiltIntrinsics& k) {
  return CameraIntrinsics::FromArray(k.values.data(), k.width, k.height);
}

io::AsBuiltIntrinsics FromCameraIntrinsics(const CameraIntrinsics& k, bool estimated) {
  io::AsBuiltIntrinsics out;
  out.estimated = estimated;
  out.width = k.width, out.height = k.height;
  out.values = k.ToArray();
  return out;
}

void AddTargetAndIntrinsics(const IdentificationResult& r, io::AsBuiltBlock* b) {
  const IdentifyLayout& layout = r.layout;
  // The first target's pose when it is static (the as-built file records one board's pose).
  if (!layout.target_block.empty() && r.targets.size() > 0 && r.targets[0].placement == TargetPlacement::kStatic) {
    io::AsBuiltTarget t;
    t.base_from_target = r.base_from_target;
    for (int i = 0; i < 6; ++i) {
      t.sigma[i] = SigmaOf(r, layout.TargetOffset() + i);
    }
    b->target = t;
  }
  // Every target with a pose of its own (static or carried; a moving one has one per frame).
  b->targets.clear();
  for (size_t t = 0; t < r.targets.size() && t < layout.target_block.size(); ++t) {
    if (layout.target_block[t] < 0) continue;
    io::AsBuiltTargetPose p;
    p.name = r.targets[t].name;
    p.link = r.targets[t].placement == TargetPlacement::kOnLink ? r.targets[t].link : -1;
    p.pose = r.target_poses[t];
    for (int i = 0; i < 6; ++i) p.sigma[i] = SigmaOf(r, layout.TargetOffset(static_cast<int>(t)) + i);
    b->targets.push_back(p);
  }
  // One static board is what `target` records (as in files written before the targets list).
  if (b->targets.size() == 1 && b->targets[0].link < 0 && b->target) b->targets.clear();
  b->intrinsics.clear();
  for (size_t c = 0; c < r.intrinsics.size(); ++c) {
    io::AsBuiltIntrinsics k = FromCameraIntrinsics(r.intrinsics[c], layout.intrinsics);
    if (layout.intrinsics) {
      for (int i = 0; i < kIntrinsicsSize; ++i) {
        k.sigma[i] = SigmaOf(r, layout.IntrinsicsOffset(static_cast<int>(c)) + i);
      }
    }
    b->intrinsics.push_back(k);
  }
}

std::vector<CameraIntrinsics> IntrinsicsForModel(const io::AsBuiltBlock& block,
                                                 const std::vector<CameraIntrinsics>& dataset,
                                                 std::vector<bool>* used_as_built) {
  std::vector<CameraIntrinsics> out = dataset;
  if (used_as_built) used_as_built->assign(dataset.size(), false);
  for (size_t c = 0; c < out.size() && c < block.intrinsics.size(); ++c) {
    if (!block.intrinsics[c].estimated) continue;
    out[c] = ToCameraIntrinsics(block.intrinsics[c]);
    if (used_as_built) (*used_as_built)[c] = true;
  }
  return out;
}

}  // namespace avs
