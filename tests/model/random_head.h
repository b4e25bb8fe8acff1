#pragma once
// Random heads for tests: serial chains and trees with revolute and prismatic joints, α drawn
// from {0, ±90°, random}, random mounts, two or more cameras.
#include <random>

#include "model/head.h"

namespace avs::testing {

struct RandomHeadOptions {
  int shared_links = 2;      // links from the base shared by every camera branch
  int branch_links = 2;      // links per camera branch
  int cameras = 2;
  bool allow_prismatic = true;
};

Head RandomHead(std::mt19937_64* rng, const RandomHeadOptions& options = {});
Eigen::VectorXd RandomJoints(const Head& head, std::mt19937_64* rng);
Eigen::VectorXd RandomErrors(const Head& head, std::mt19937_64* rng, double angle, double length);

// Camera heads for identification tests (issue 9): structurally different from TRICLOPS, yet
// plausible, so simulated captures can see a board. Base frame: x ahead, z up. Every head has
// non-intersecting, skewed joint axes (α a little off ±90°, r of a few mm) and at least one α far
// from 0 and ±90°; the joint limits are the capture ranges (a few degrees, a few centimetres).
// Each camera's mount is chosen so that at the middle of the joint ranges the camera looks at a
// point `target_distance` mm ahead (x right, y down), with a random centre offset and roll.
//   kSkewVergence: pan, a fixed offset link (joint -1), tilt driving two links, two vergences;
//                  cameras on the two vergence links (TRICLOPS' tree with nothing special).
//   kSlide:        pan, tilt, a prismatic slide, a vergence on the slide; one camera on the
//                  tilt link, the other on the vergence link (cameras on different links).
//   kParallelRig:  pan, tilt, a fixed bar link; both cameras on the bar with parallel optical
//                  axes and a baseline, no vergence.
enum class HeadFamily { kSkewVergence, kSlide, kParallelRig };
inline constexpr HeadFamily kHeadFamilies[] = {HeadFamily::kSkewVergence, HeadFamily::kSlide,
                                               HeadFamily::kParallelRig};
const char* HeadFamilyName(HeadFamily family);
Head RandomCameraHead(HeadFamily family, std::mt19937_64* rng, double target_distance = 1000);

// A stereo head that looks forward at points a few hundred mm ahead: pan, tilt, two vergence
// branches with a baseline, with random small offsets so nothing is special.
Head RandomStereoHead(std::mt19937_64* rng);

}  // namespace avs::testing
