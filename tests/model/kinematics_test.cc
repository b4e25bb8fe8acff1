#include "model/kinematics.h"

#include <gtest/gtest.h>

#include "fd.h"
#include "model/units.h"
#include "random_head.h"

namespace avs {
namespace {

using testing::CentralTwist;
using testing::RandomErrors;
using testing::RandomHead;
using testing::RandomJoints;

Eigen::Isometry3d CameraPose(const Head& head, const Eigen::VectorXd& q, const Eigen::VectorXd& e,
                             int camera) {
  KinematicsData data(head);
  ForwardKinematics(head, q, &e, &data);
  return BaseFromCamera(head, data, camera);
}

// The camera error Jacobian (built on M1..M4) against central differences of exact perturbed
// kinematics, at nominal and at perturbed parameter values (the identification needs the latter).
TEST(Kinematics, CameraErrorJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(2024);
  double worst = 0;
  for (int trial = 0; trial < 40; ++trial) {
    testing::RandomHeadOptions o;
    o.shared_links = 1 + trial % 3;
    o.branch_links = 1 + trial % 2;
    o.cameras = 2 + trial % 2;
    const Head head = RandomHead(&rng, o);
    const Eigen::VectorXd q = RandomJoints(head, &rng);
    const Eigen::VectorXd e0 = trial % 2 ? RandomErrors(head, &rng, 0.05, 2.0)
                                         : Eigen::VectorXd::Zero(head.num_errors());
    KinematicsData data(head);
    ForwardKinematics(head, q, &e0, &data);
    for (int c = 0; c < head.num_cameras(); ++c) {
      Matrix6Xd jac(6, head.num_errors());
      CameraErrorJacobian(head, data, c, jac);
      const Eigen::Isometry3d t0 = BaseFromCamera(head, data, c);
      for (int k = 0; k < head.num_errors(); ++k) {
        const double h = 1e-6;
        Eigen::VectorXd ep = e0, em = e0;
        ep[k] += h;
        em[k] -= h;
        const Vector6d fd = CentralTwist(t0, CameraPose(head, q, ep, c), CameraPose(head, q, em, c), h);
        const double scale = std::max(1.0, fd.norm());
        const double err = (jac.col(k) - fd).norm() / scale;
        worst = std::max(worst, err);
        ASSERT_LT(err, 1e-7) << "trial " << trial << " camera " << c << " " << head.ErrorLabel(k);
      }
    }
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

// Eq. 18's M1..M4 in the end link's frame, as ChainErrorJacobian lays them out (the blocks the
// sweeps and the identification use), against finite differences of the end link's pose,
// parameter by parameter, with the corrected pairing: d = M1 dθ + M2 dd + M3 dr + M4 dα,
// δ = M2 dθ + M3 dα. So the same M2 must appear as dθ's rotation and dd's translation, the same
// M3 as dα's rotation and dr's translation, and dd, dr must not rotate the end link.
TEST(Kinematics, WuMatricesMatchFiniteDifferences) {
  std::mt19937_64 rng(99);
  for (int trial = 0; trial < 20; ++trial) {
    const Head head = RandomHead(&rng);
    const Eigen::VectorXd q = RandomJoints(head, &rng);
    KinematicsData data(head);
    ForwardKinematics(head, q, nullptr, &data);
    for (int c = 0; c < head.num_cameras(); ++c) {
      const int end = head.cameras()[c].link;
      const std::vector<int>& links = head.chain(c);
      Matrix6Xd jac(6, head.num_errors());
      ChainErrorJacobian(head, data, links, data.base_from_link[end], jac);
      auto end_pose = [&](int k, double delta) {
        Eigen::VectorXd e = Eigen::VectorXd::Zero(head.num_errors());
        e[k] = delta;
        KinematicsData d(head);
        ForwardKinematics(head, q, &e, &d);
        return d.base_from_link[end];
      };
      for (size_t j = 0; j < links.size(); ++j) {
        const int base = 4 * links[j];
        const Eigen::Vector3d m1 = jac.block<3, 1>(0, base + kTheta);
        const Eigen::Vector3d m2 = jac.block<3, 1>(3, base + kTheta);
        const Eigen::Vector3d m3 = jac.block<3, 1>(3, base + kAlpha);
        const Eigen::Vector3d m4 = jac.block<3, 1>(0, base + kAlpha);
        const double h = 1e-6;
        auto fd = [&](int p) {
          return CentralTwist(data.base_from_link[end], end_pose(base + p, h), end_pose(base + p, -h), h);
        };
        const Vector6d dth = fd(kTheta), dd = fd(kD), dr = fd(kR), dal = fd(kAlpha);
        auto check = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const char* what) {
          EXPECT_LT((a - b).norm(), 1e-7 * std::max(1.0, b.norm())) << what << " link " << j;
        };
        check(m1, dth.head<3>(), "M1 (dθ → d)");
        check(m2, dth.tail<3>(), "M2 (dθ → δ)");
        check(m2, dd.head<3>(), "M2 (dd → d)");
        check(jac.block<3, 1>(3, base + kD), dd.tail<3>(), "dd → δ");
        check(Eigen::Vector3d::Zero(), dd.tail<3>(), "dd → δ");
        check(m3, dr.head<3>(), "M3 (dr → d)");
        check(jac.block<3, 1>(3, base + kR), dr.tail<3>(), "dr → δ");
        check(Eigen::Vector3d::Zero(), dr.tail<3>(), "dr → δ");
        check(m4, dal.head<3>(), "M4 (dα → d)");
        check(m3, dal.tail<3>(), "M3 (dα → δ)");
        // The pairing inside the production blocks themselves.
        check(jac.block<3, 1>(0, base + kD), m2, "dd's translation is dθ's rotation (M2)");
        check(jac.block<3, 1>(0, base + kR), m3, "dr's translation is dα's rotation (M3)");
      }
    }
  }
}

// Eq. 19-20 against exact perturbed kinematics: the residual shrinks as O(|e|²).
TEST(Kinematics, FirstOrderPoseConvergesQuadratically) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Head head = RandomHead(&rng);
    const Eigen::VectorXd q = RandomJoints(head, &rng);
    const Eigen::VectorXd e = RandomErrors(head, &rng, 0.01, 0.5);
    KinematicsData nominal(head);
    ForwardKinematics(head, q, nullptr, &nominal);
    const int c = 0;
    const int end = head.cameras()[c].link;
    Matrix6Xd jac(6, head.num_errors());  // eq. 18 in the end link's frame
    ChainErrorJacobian(head, nominal, head.chain(c), nominal.base_from_link[end], jac);
    auto residual = [&](double scale) {
      const Eigen::VectorXd es = scale * e;
      KinematicsData exact(head);
      ForwardKinematics(head, q, &es, &exact);
      const Eigen::Matrix4d tr = FirstOrderPose(nominal.base_from_link[end], jac * es);
      // dT itself against the exact difference
      const Eigen::Matrix4d dt = DifferentialTransform(nominal.base_from_link[end], jac * es);
      const Eigen::Matrix4d exact_dt = exact.base_from_link[end].matrix() - nominal.base_from_link[end].matrix();
      EXPECT_LT((dt - exact_dt).norm(), 0.05 * exact_dt.norm() + 1e-12);
      return (tr - exact.base_from_link[end].matrix()).norm();
    };
    const double r1 = residual(1.0), r2 = residual(0.5), r4 = residual(0.25);
    EXPECT_NEAR(r1 / r2, 4.0, 0.4) << "trial " << trial;
    EXPECT_NEAR(r2 / r4, 4.0, 0.2) << "trial " << trial;
  }
}

TEST(Kinematics, SharedLinkAppearsInEveryCameraJacobian) {
  std::mt19937_64 rng(3);
  const Head head = RandomHead(&rng);  // 2 shared links, 2 branches of 2
  KinematicsData data(head);
  ForwardKinematics(head, RandomJoints(head, &rng), nullptr, &data);
  Matrix6Xd j0(6, head.num_errors()), j1(6, head.num_errors());
  CameraErrorJacobian(head, data, 0, j0);
  CameraErrorJacobian(head, data, 1, j1);
  EXPECT_GT(j0.middleCols<4>(0).norm(), 0);
  EXPECT_GT(j1.middleCols<4>(0).norm(), 0);
  // Camera 0's branch does not move camera 1.
  EXPECT_EQ(j1.middleCols<4>(4 * head.chain(0).back()).norm(), 0);
}

}  // namespace
}  // namespace avs

namespace avs {
namespace {

// The cosines ForwardKinematics takes from the head (nominal α, θ of fixed links; issue 15) give
// bit for bit the frames of composing eq. 1 from each link's own parameters, with no errors,
// with errors that leave some angles nominal, and with errors everywhere.
TEST(Kinematics, CachedNominalCosinesGiveTheSameFramesBitForBit) {
  std::mt19937_64 rng(1515);
  for (int trial = 0; trial < 30; ++trial) {
    // Random trees, and the families with a fixed offset link and a fixed bar.
    const Head head = trial % 3 == 0   ? RandomHead(&rng)
                      : trial % 3 == 1 ? testing::RandomCameraHead(testing::HeadFamily::kSkewVergence, &rng)
                                       : testing::RandomCameraHead(testing::HeadFamily::kParallelRig, &rng);
    const Eigen::VectorXd q = testing::RandomJoints(head, &rng);
    Eigen::VectorXd some = testing::RandomErrors(head, &rng, 0.01, 0.1);
    for (int l = 0; l < head.num_links(); l += 2) some[4 * l + kAlpha] = 0, some[4 * l + kTheta] = 0;
    const Eigen::VectorXd all = testing::RandomErrors(head, &rng, 0.01, 0.1);
    const std::vector<const Eigen::VectorXd*> cases = {nullptr, &some, &all};
    for (const Eigen::VectorXd* e : cases) {
      KinematicsData data(head);
      ForwardKinematics(head, q, e, &data);
      std::vector<Eigen::Matrix4d> frames(head.num_links());
      for (int i = 0; i < head.num_links(); ++i) {
        const Eigen::Matrix4d a = DhTransform(head.LinkParameters(i, q, e)).matrix();
        const int parent = head.links()[i].parent;
        frames[i] = parent < 0 ? a : Eigen::Matrix4d((Eigen::Isometry3d(frames[parent]) * Eigen::Isometry3d(a)).matrix());
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c) ASSERT_EQ(data.base_from_link[i](r, c), frames[i](r, c)) << "trial " << trial;
      }
    }
  }
}

}  // namespace
}  // namespace avs
