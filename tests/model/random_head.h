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

// A stereo head that looks forward at points a few hundred mm ahead: pan, tilt, two vergence
// branches with a baseline, with random small offsets so nothing is special.
Head RandomStereoHead(std::mt19937_64* rng);

}  // namespace avs::testing
