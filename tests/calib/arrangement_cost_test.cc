// The generalised corner residual (issue 13) against an independent exact model, on random heads
// (prismatic joints, skew axes, fixed links, trees): a camera on a link or on the base, a target
// on another link (with a shared prefix), on the camera's own link, on an ancestor of it, or in
// the base frame. Every block's analytic derivative (link errors of the union of both chains,
// mount, target pose, intrinsics, joint offsets) is checked against central finite differences
// of the exact perturbed kinematics (model/kinematics.h ForwardKinematics, not the residual's own
// code), and the first-order prediction against the exact change.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "calib/identify_cost.h"
#include "model/kinematics.h"
#include "random_head.h"

namespace avs {
namespace {

double U(std::mt19937_64* rng, double s) { return std::uniform_real_distribution<double>(-s, s)(*rng); }

Eigen::Isometry3d Pose(const double* b) {  // D(δ) = [R(ω) | t], written here independently
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w(b[3], b[4], b[5]);
  if (w.norm() > 0) d.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  d.translation() = Eigen::Vector3d(b[0], b[1], b[2]);
  return d;
}

Eigen::Isometry3d RandomPose(std::mt19937_64* rng, double t, double w) {
  double b[6];
  for (int i = 0; i < 3; ++i) b[i] = U(rng, t), b[3 + i] = U(rng, w);
  return Pose(b);
}

enum class Arrangement { kBaseTarget, kOtherLink, kOwnLink, kAncestorLink, kStaticCamera, kStaticBoth };
const char* Name(Arrangement a) {
  switch (a) {
    case Arrangement::kBaseTarget: return "camera on a link, base target";
    case Arrangement::kOtherLink: return "target on another branch (shared prefix)";
    case Arrangement::kOwnLink: return "target on the camera's own link";
    case Arrangement::kAncestorLink: return "target on an ancestor of the camera's link";
    case Arrangement::kStaticCamera: return "static camera, target on a link";
    case Arrangement::kStaticBoth: return "static camera, base target";
  }
  return "?";
}

// Everything the exact model needs: the full link-error vector (not only the union's).
struct Case {
  Head head;
  CornerResidualData data;
  Eigen::VectorXd errors, dq;
  std::vector<double> mount, target, intr;
};

Case RandomCase(std::mt19937_64* rng, Arrangement a) {
  testing::RandomHeadOptions o;
  o.shared_links = 2 + static_cast<int>((*rng)() % 2);
  o.branch_links = 2;
  Head h = testing::RandomHead(rng, o);
  std::vector<Camera> cams = h.cameras();
  const int camera = 0;
  if (a == Arrangement::kStaticCamera || a == Arrangement::kStaticBoth) {
    cams[camera].link = -1;
    cams[camera].link_from_camera = RandomPose(rng, 800, 3.0);
  }
  Head head(h.name(), h.joints(), h.links(), cams);
  int target_link = -1;
  const int cam_link = h.cameras()[camera].link;
  switch (a) {
    case Arrangement::kOtherLink: target_link = h.cameras()[1].link; break;
    case Arrangement::kOwnLink: target_link = cam_link; break;
    case Arrangement::kAncestorLink: target_link = head.links()[cam_link].parent; break;
    case Arrangement::kStaticCamera: target_link = h.cameras()[1 + (*rng)() % (h.num_cameras() - 1)].link; break;
    default: break;
  }
  Case c{head, {}, {}, {}, {}, {}, {}};
  c.errors = testing::RandomErrors(c.head, rng, 0.02, 0.5);
  c.dq = Eigen::VectorXd(c.head.num_joints());
  for (int j = 0; j < c.head.num_joints(); ++j)
    c.dq[j] = c.head.joints()[j].type == JointType::kRevolute ? U(rng, 0.01) : U(rng, 0.3);
  c.mount.resize(6), c.target.resize(6);
  for (int i = 0; i < 3; ++i) c.mount[i] = U(rng, 2), c.mount[3 + i] = U(rng, 0.05);
  for (int i = 0; i < 3; ++i) c.target[i] = U(rng, 50), c.target[3 + i] = U(rng, 0.3);
  c.intr = {800 + U(rng, 50), 790 + U(rng, 50), 320 + U(rng, 10), 240 + U(rng, 10), U(rng, 0.2),
            U(rng, 0.05), U(rng, 0.002), U(rng, 0.002), U(rng, 0.01)};
  c.data.head = &c.head;
  c.data.camera = camera;
  c.data.target_link = target_link;
  c.data.link_from_target = RandomPose(rng, 100, 3.0);
  c.data.joints = testing::RandomJoints(c.head, rng);
  c.data.pixel = Eigen::Vector2d(300 + U(rng, 5), 250 + U(rng, 5));
  // A point ahead of the camera at these parameters, expressed back as y.
  KinematicsData kin(c.head);
  ForwardKinematics(c.head, c.data.joints + c.dq, &c.errors, &kin);
  const Camera& cam = c.head.cameras()[camera];
  const Eigen::Isometry3d base_from_camera = BaseFromLink(kin, cam.link) * cam.link_from_camera * Pose(c.mount.data());
  const double depth = 300 + U(rng, 200);
  const Eigen::Vector3d pb = base_from_camera * Eigen::Vector3d(U(rng, 0.3) * depth, U(rng, 0.3) * depth, depth);
  const Eigen::Isometry3d g =
      target_link < 0 ? Eigen::Isometry3d::Identity() : kin.base_from_link[target_link] * c.data.link_from_target;
  c.data.start_base_point = Pose(c.target.data()).inverse() * (g.inverse() * pb);
  return c;
}

// The exact model: pixel of the corner for a full link-error vector and the other blocks.
Eigen::Vector2d ExactPixel(const Case& c, const Eigen::VectorXd& errors, const Eigen::VectorXd& dq,
                           const std::vector<double>& mount, const std::vector<double>& target,
                           const std::vector<double>& intr) {
  KinematicsData kin(c.head);
  ForwardKinematics(c.head, c.data.joints + dq, &errors, &kin);
  const Camera& cam = c.head.cameras()[c.data.camera];
  const Eigen::Isometry3d base_from_camera = BaseFromLink(kin, cam.link) * cam.link_from_camera * Pose(mount.data());
  const Eigen::Isometry3d g = c.data.target_link < 0 ? Eigen::Isometry3d::Identity()
                                                     : kin.base_from_link[c.data.target_link] * c.data.link_from_target;
  const Eigen::Vector3d p = base_from_camera.inverse() * (g * (Pose(target.data()) * c.data.start_base_point));
  return ProjectPoint<double>(intr.data(), p);
}

struct Analytic {
  std::vector<int> links;
  Eigen::Vector2d residual;
  std::vector<Eigen::MatrixXd> jac;  // per block
};

Analytic Evaluate(const Case& c) {
  Analytic a;
  a.links = ResidualLinks(c.head, c.head.cameras()[c.data.camera].link, c.data.target_link);
  std::vector<std::vector<double>> blocks;
  for (int l : a.links) blocks.push_back({c.errors[4 * l], c.errors[4 * l + 1], c.errors[4 * l + 2], c.errors[4 * l + 3]});
  blocks.push_back(c.mount);
  blocks.push_back(c.target);
  blocks.push_back(c.intr);
  blocks.push_back(std::vector<double>(c.dq.data(), c.dq.data() + c.dq.size()));
  std::vector<const double*> params;
  std::vector<std::vector<double>> storage;
  std::vector<double*> jp;
  for (const auto& b : blocks) params.push_back(b.data()), storage.emplace_back(2 * b.size());
  for (auto& s : storage) jp.push_back(s.data());
  EXPECT_TRUE(EvaluateCornerAnalytic(c.data, params.data(), a.residual.data(), jp.data()));
  for (size_t i = 0; i < blocks.size(); ++i) {
    Eigen::MatrixXd j(2, blocks[i].size());
    for (int r = 0; r < 2; ++r)
      for (size_t k = 0; k < blocks[i].size(); ++k) j(r, k) = storage[i][r * blocks[i].size() + k];
    a.jac.push_back(j);
  }
  return a;
}

constexpr Arrangement kArrangements[] = {Arrangement::kBaseTarget,   Arrangement::kOtherLink,
                                         Arrangement::kOwnLink,      Arrangement::kAncestorLink,
                                         Arrangement::kStaticCamera, Arrangement::kStaticBoth};

TEST(ArrangementCost, EveryBlockMatchesCentralDifferencesOfTheExactModel) {
  std::mt19937_64 rng(1301);
  for (Arrangement arr : kArrangements) {
    double worst = 0;
    for (int trial = 0; trial < 12; ++trial) {
      const Case c = RandomCase(&rng, arr);
      const Analytic a = Evaluate(c);
      const Eigen::Vector2d exact = ExactPixel(c, c.errors, c.dq, c.mount, c.target, c.intr);
      ASSERT_NEAR((a.residual - (exact - c.data.pixel)).norm(), 0, 1e-9) << Name(arr);
      // Union: the sensor chain first, each link once, every link that moves either chain.
      const std::vector<int> sensor = c.head.chain(c.data.camera);
      ASSERT_GE(a.links.size(), sensor.size());
      for (size_t k = 0; k < sensor.size(); ++k) EXPECT_EQ(a.links[k], sensor[k]);
      for (size_t k = 0; k < a.links.size(); ++k)
        for (size_t m = k + 1; m < a.links.size(); ++m) EXPECT_NE(a.links[k], a.links[m]);
      auto check = [&](const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& fd, const char* what) {
        // Relative, with a floor of 1 px per unit: where the exact model does not move (a target on
        // the camera's own link: shared errors cancel exactly) the differences are rounding only.
        const double scale = std::max(fd.norm(), 1.0);
        const double e = (analytic - fd).norm() / scale;
        worst = std::max(worst, e);
        EXPECT_LT(e, 2e-6) << Name(arr) << " trial " << trial << " " << what << "\nanalytic\n" << analytic << "\nfd\n" << fd;
      };
      // Link errors: every link of the head; off the union the exact model must not move.
      for (int l = 0; l < c.head.num_links(); ++l) {
        Eigen::MatrixXd fd(2, 4);
        for (int p = 0; p < 4; ++p) {
          const double h = DhIsAngular(p) ? 1e-6 : 1e-4;
          Eigen::VectorXd ep = c.errors, em = c.errors;
          ep[4 * l + p] += h, em[4 * l + p] -= h;
          fd.col(p) = (ExactPixel(c, ep, c.dq, c.mount, c.target, c.intr) - ExactPixel(c, em, c.dq, c.mount, c.target, c.intr)) / (2 * h);
        }
        const auto it = std::find(a.links.begin(), a.links.end(), l);
        if (it == a.links.end()) EXPECT_LT(fd.norm(), 1e-6) << Name(arr) << ": link " << l << " moves the corner, not in the union";
        else check(a.jac[it - a.links.begin()], fd, "link errors");
      }
      const size_t n = a.links.size();
      auto fd_block = [&](int which, const std::vector<double>& v, double h_small, double h_big, int split) {
        Eigen::MatrixXd fd(2, v.size());
        for (size_t k = 0; k < v.size(); ++k) {
          const double h = static_cast<int>(k) < split ? h_small : h_big;
          std::vector<double> p = v, m = v;
          p[k] += h, m[k] -= h;
          auto px = [&](const std::vector<double>& b) {
            return ExactPixel(c, c.errors, c.dq, which == 0 ? b : c.mount, which == 1 ? b : c.target, which == 2 ? b : c.intr);
          };
          fd.col(k) = (px(p) - px(m)) / (2 * h);
        }
        return fd;
      };
      check(a.jac[n], fd_block(0, c.mount, 1e-4, 1e-6, 3), "mount");
      check(a.jac[n + 1], fd_block(1, c.target, 1e-4, 1e-6, 3), "target");
      check(a.jac[n + 2], fd_block(2, c.intr, 1e-4, 1e-7, 4), "intrinsics");
      Eigen::MatrixXd fdq(2, c.head.num_joints());
      for (int j = 0; j < c.head.num_joints(); ++j) {
        const double h = c.head.joints()[j].type == JointType::kRevolute ? 1e-6 : 1e-4;
        Eigen::VectorXd p = c.dq, m = c.dq;
        p[j] += h, m[j] -= h;
        fdq.col(j) = (ExactPixel(c, c.errors, p, c.mount, c.target, c.intr) - ExactPixel(c, c.errors, m, c.mount, c.target, c.intr)) / (2 * h);
      }
      check(a.jac[n + 3], fdq, "joint offsets");
    }
    std::printf("%-45s worst relative block difference to central differences %.2e\n", Name(arr), worst);
  }
}

// The first-order model (the Jacobian at the current errors) against the exact perturbed
// kinematics: the remainder of r(e + δ) − r(e) − J·δ falls with |δ|² (×~100 for δ/10).
TEST(ArrangementCost, FirstOrderAgreesWithExactPerturbedKinematics) {
  std::mt19937_64 rng(1302);
  for (Arrangement arr : kArrangements) {
    if (arr == Arrangement::kStaticBoth) continue;  // no link in the residual
    for (int trial = 0; trial < 6; ++trial) {
      const Case c = RandomCase(&rng, arr);
      const Analytic a = Evaluate(c);
      Eigen::VectorXd delta = Eigen::VectorXd::Zero(c.head.num_errors());
      for (int l : a.links)
        for (int p = 0; p < 4; ++p) delta[4 * l + p] = DhIsAngular(p) ? U(&rng, 1e-3) : U(&rng, 0.05);
      const Eigen::Vector2d r0 = ExactPixel(c, c.errors, c.dq, c.mount, c.target, c.intr);
      double rem[2];
      bool rigid = false;
      for (int s = 0; s < 2; ++s) {
        const Eigen::VectorXd d = delta * (s == 0 ? 1.0 : 0.1);
        Eigen::Vector2d lin = Eigen::Vector2d::Zero();
        for (size_t k = 0; k < a.links.size(); ++k) lin += a.jac[k] * d.segment<4>(4 * a.links[k]);
        rem[s] = (ExactPixel(c, c.errors + d, c.dq, c.mount, c.target, c.intr) - r0 - lin).norm();
        if (s == 0) {
          EXPECT_LT(rem[s], 0.05 * lin.norm() + 1e-9) << Name(arr);
        }
        if (s == 0 && lin.norm() < 1e-9) {  // camera and target on one link: nothing moves them apart
          EXPECT_LT(rem[0], 1e-9) << Name(arr);
          rigid = true;
        }
      }
      if (!rigid) {
        EXPECT_GT(rem[0] / std::max(rem[1], 1e-15), 30) << Name(arr) << ": remainder not second order";
      }
    }
  }
}

}  // namespace
}  // namespace avs
