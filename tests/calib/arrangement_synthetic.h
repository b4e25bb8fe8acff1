#pragma once
// Synthetic captures of the issue-13 arrangements at the corner level (exact projection of the
// true head plus Gaussian pixel and joint-reading noise): a board grid seen by cameras on links
// or on the base, carried by a link, fixed in the base or moved by hand. The truth is computed
// here with model/kinematics.h ForwardKinematics, independently of the identification.
#include <Eigen/Geometry>
#include <map>
#include <random>
#include <vector>

#include "calib/camera_model.h"
#include "calib/observation.h"
#include "model/kinematics.h"

namespace avs::testing {

inline std::vector<Eigen::Vector3d> BoardGrid(int rows, int cols, double pitch) {
  std::vector<Eigen::Vector3d> p;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) p.emplace_back(c * pitch, r * pitch, 0);
  return p;
}

// A rotation whose z axis is `forward` and whose y axis is as close to `down` as possible.
inline Eigen::Matrix3d LookRotation(const Eigen::Vector3d& forward, const Eigen::Vector3d& down) {
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d x = down.cross(z).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x, r.col(1) = z.cross(x), r.col(2) = z;
  return r;
}

inline Eigen::Isometry3d SmallPose(std::mt19937_64* rng, double t, double w) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d v(n(*rng), n(*rng), n(*rng));
  d.linear() = Eigen::AngleAxisd(w * v.norm(), v.normalized()).toRotationMatrix();
  d.translation() = t * Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
  return d;
}

struct SyntheticTruth {
  Eigen::VectorXd link_errors;
  std::vector<Eigen::Isometry3d> link_from_camera;          // per camera (true mounts)
  std::vector<Eigen::Isometry3d> target_pose;               // static: base_from_target; on link: link_from_target
  std::vector<std::map<int, Eigen::Isometry3d>> free_pose;  // free: per frame base_from_target
  std::vector<CameraIntrinsics> intrinsics;
  std::vector<Eigen::VectorXd> true_joints;
};

// Fills data.observations (and data.frame_joints = true joints + reading noise) by projecting
// every board point of every target into every camera; a point is kept when in front of the
// camera, inside the image, and on the side of the board facing the camera.
inline void ProjectCapture(const Head& truth_head, const SyntheticTruth& t, const std::vector<TargetMount>& targets,
                           const std::vector<Eigen::Vector3d>& board, double pixel_sigma,
                           const Eigen::VectorXd& joint_sigma, std::mt19937_64* rng, CaptureData* data) {
  std::normal_distribution<double> n(0, 1);
  data->frame_joints.clear();
  data->observations.clear();
  KinematicsData kin(truth_head);
  for (size_t f = 0; f < t.true_joints.size(); ++f) {
    ForwardKinematics(truth_head, t.true_joints[f], &t.link_errors, &kin);
    Eigen::VectorXd reading = t.true_joints[f];
    for (int j = 0; j < reading.size(); ++j) reading[j] += joint_sigma[j] * n(*rng);
    data->frame_joints.push_back(reading);
    for (int c = 0; c < truth_head.num_cameras(); ++c) {
      const Eigen::Isometry3d base_from_camera = BaseFromLink(kin, truth_head.cameras()[c].link) * t.link_from_camera[c];
      for (size_t ti = 0; ti < targets.size(); ++ti) {
        Eigen::Isometry3d base_from_target;
        switch (targets[ti].placement) {
          case TargetPlacement::kStatic: base_from_target = t.target_pose[ti]; break;
          case TargetPlacement::kOnLink: base_from_target = kin.base_from_link[targets[ti].link] * t.target_pose[ti]; break;
          case TargetPlacement::kFree: {
            auto it = t.free_pose[ti].find(static_cast<int>(f));
            if (it == t.free_pose[ti].end()) continue;
            base_from_target = it->second;
            break;
          }
        }
        const Eigen::Isometry3d camera_from_target = base_from_camera.inverse() * base_from_target;
        // The board's front (target z towards the camera: the camera looks along −z of the board).
        if (!(camera_from_target.linear().col(2).dot(camera_from_target.translation()) > 0)) continue;
        const CameraIntrinsics& k = t.intrinsics[c];
        for (size_t i = 0; i < board.size(); ++i) {
          const Eigen::Vector3d p = camera_from_target * board[i];
          if (!(p.z() > 10)) continue;
          const Eigen::Vector2d px = Project(k, p);
          if (px.x() < 0 || px.y() < 0 || px.x() > k.width - 1 || px.y() > k.height - 1) continue;
          CornerObservation o;
          o.frame = static_cast<int>(f);
          o.camera = c;
          o.target = static_cast<int>(ti);
          o.tag_id = static_cast<int>(i);
          o.target_point = board[i];
          o.pixel = px + pixel_sigma * Eigen::Vector2d(n(*rng), n(*rng));
          data->observations.push_back(o);
        }
      }
    }
  }
}

}  // namespace avs::testing
