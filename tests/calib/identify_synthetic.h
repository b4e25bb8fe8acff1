#pragma once
// Synthetic corner observations for identification tests and benchmarks: a planar grid of tags
// seen by an as-built head (nominal + known link errors and mount errors) at random joint
// configurations, projected exactly and disturbed by Gaussian pixel noise and, optionally,
// joint-reading (encoder) noise. No images.
#include <Eigen/Geometry>
#include <random>

#include "calib/identify_cost.h"
#include "calib/observation.h"
#include "model/kinematics.h"
#include "model/units.h"

namespace avs::testing {

struct SyntheticOptions {
  int frames = 50;
  int held_out_frames = 0;       // extra frames, returned apart (not in `data`)
  int tag_rows = 6, tag_cols = 8;
  double tag_size = 55, tag_gap = 15;   // mm
  double target_distance = 900;         // mm ahead of the base
  double noise = 0.3;                   // px, per axis
  double angle_error = DegToRad(0.8);   // link errors uniform in ±these
  double length_error = 0.005 * 25.4;   // mm
  double mount_translation_error = 1.0, mount_rotation_error = DegToRad(0.5);
  double outlier_fraction = 0;          // corners moved by outlier_px (uniform), any direction
  double outlier_min_px = 5, outlier_max_px = 20;
  int min_tags_per_view = 6;
  double joint_fraction = 1.0;          // of the visible joint box below
  // σ of each joint READING (encoder noise; rad revolute, mm prismatic): frame_joints hold the
  // true joints plus this noise, so every corner of a frame shares it (errors in variables).
  double joint_noise = 0;
  uint64_t seed = 1;
};

struct SyntheticCapture {
  Eigen::VectorXd link_errors;                  // truth
  std::vector<Eigen::Isometry3d> link_from_camera;  // truth
  Eigen::Isometry3d base_from_target;           // truth
  CaptureData data;
  CaptureData held_out;                         // same head and intrinsics, other frames
  std::vector<bool> outlier;                    // per observation of data
};

inline CameraIntrinsics SyntheticIntrinsics() {
  CameraIntrinsics c;
  c.width = 640, c.height = 480;
  c.fx = 800, c.fy = 800, c.cx = 319.5, c.cy = 239.5;
  c.k1 = -0.12, c.k2 = 0.02, c.p1 = 0.0005, c.p2 = -0.0003, c.k3 = 0;
  return c;
}

// `head` must outlive the result (CaptureData points to it). Designed for TRICLOPS-like heads
// whose base x axis looks ahead at zero joints.
inline SyntheticCapture MakeSyntheticCapture(const Head& head, const SyntheticOptions& o) {
  std::mt19937_64 rng(o.seed);
  auto uni = [&](double s) { return std::uniform_real_distribution<double>(-s, s)(rng); };
  std::normal_distribution<double> gauss(0, o.noise);
  SyntheticCapture s;
  s.link_errors.resize(head.num_errors());
  for (int k = 0; k < head.num_errors(); ++k) s.link_errors[k] = uni(DhIsAngular(k % 4) ? o.angle_error : o.length_error);
  for (const Camera& c : head.cameras()) {
    double d[6];
    for (int i = 0; i < 3; ++i) d[i] = uni(o.mount_translation_error), d[3 + i] = uni(o.mount_rotation_error);
    s.link_from_camera.push_back(c.link_from_camera * PoseFromBlock(d));
  }
  // Target: facing the head, x right, y down, a little turned.
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  s.base_from_target = Eigen::Isometry3d::Identity();
  s.base_from_target.linear() = Eigen::AngleAxisd(0.15, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix() * r;
  const double pitch = o.tag_size + o.tag_gap;
  const Eigen::Vector3d centre(0.5 * (o.tag_cols * pitch - o.tag_gap), 0.5 * (o.tag_rows * pitch - o.tag_gap), 0);
  s.base_from_target.translation() = Eigen::Vector3d(o.target_distance, 0, -40) - s.base_from_target.linear() * centre;
  std::vector<std::array<Eigen::Vector3d, 4>> tags;
  for (int row = 0; row < o.tag_rows; ++row)
    for (int col = 0; col < o.tag_cols; ++col) {
      const Eigen::Vector3d p(col * pitch, row * pitch, 0);
      tags.push_back({p, p + Eigen::Vector3d(o.tag_size, 0, 0), p + Eigen::Vector3d(o.tag_size, o.tag_size, 0),
                      p + Eigen::Vector3d(0, o.tag_size, 0)});
    }
  const Head truth = head.WithErrors(s.link_errors, s.link_from_camera);
  const CameraIntrinsics intr = SyntheticIntrinsics();
  for (CaptureData* d : {&s.data, &s.held_out}) {
    d->head = &head;
    d->intrinsics.assign(head.num_cameras(), intr);
  }
  // Joint box in which a TRICLOPS-like head keeps the target in view, scaled by joint_fraction.
  const int total = o.frames + o.held_out_frames;
  KinematicsData kin(truth);
  int made = 0, attempts = 0;
  while (made < total) {
    if (++attempts > 100000) throw std::runtime_error("synthetic capture: cannot find views of the target");
    Eigen::VectorXd q(head.num_joints());
    for (int j = 0; j < head.num_joints(); ++j) {
      const Joint& jt = head.joints()[j];
      const double half = o.joint_fraction * (j == 0 ? DegToRad(18) : j == 1 ? DegToRad(14) : DegToRad(10));
      q[j] = std::clamp(uni(half), jt.lower, jt.upper);
    }
    // Vergence turned inward a little on average.
    if (head.num_joints() >= 4) q[2] += DegToRad(4), q[3] -= DegToRad(4);
    ForwardKinematics(truth, q, nullptr, &kin);
    std::vector<CornerObservation> obs;
    bool every_camera = true;
    for (int c = 0; c < head.num_cameras(); ++c) {
      const Eigen::Isometry3d camera_from_target = BaseFromCamera(truth, kin, c).inverse() * s.base_from_target;
      int seen = 0;
      for (size_t t = 0; t < tags.size(); ++t) {
        std::array<Eigen::Vector2d, 4> px;
        bool inside = true;
        for (int k = 0; k < 4; ++k) {
          const Eigen::Vector3d pc = camera_from_target * tags[t][k];
          px[k] = Project(intr, pc);
          inside = inside && pc.z() > 100 && px[k].x() > 5 && px[k].y() > 5 && px[k].x() < intr.width - 6 &&
                   px[k].y() < intr.height - 6;
        }
        if (!inside) continue;
        ++seen;
        for (int k = 0; k < 4; ++k) {
          CornerObservation ob;
          ob.camera = c, ob.tag_id = static_cast<int>(t), ob.corner = k;
          ob.target_point = tags[t][k];
          ob.pixel = px[k] + Eigen::Vector2d(gauss(rng), gauss(rng));
          obs.push_back(ob);
        }
      }
      every_camera = every_camera && seen >= o.min_tags_per_view;
    }
    if (!every_camera) continue;
    CaptureData& d = made < o.frames ? s.data : s.held_out;
    for (CornerObservation& ob : obs) {
      ob.frame = d.num_frames();
      d.observations.push_back(ob);
    }
    d.frame_ids.push_back("f" + std::to_string(made));
    Eigen::VectorXd reading = q;
    if (o.joint_noise > 0) {
      std::normal_distribution<double> enc(0, o.joint_noise);
      for (int j = 0; j < head.num_joints(); ++j) reading[j] += enc(rng);
    }
    d.frame_joints.push_back(reading);
    ++made;
  }
  s.outlier.assign(s.data.observations.size(), false);
  if (o.outlier_fraction > 0) {
    for (size_t i = 0; i < s.data.observations.size(); ++i) {
      if (std::uniform_real_distribution<double>(0, 1)(rng) >= o.outlier_fraction) continue;
      const double len = std::uniform_real_distribution<double>(o.outlier_min_px, o.outlier_max_px)(rng);
      const double ang = std::uniform_real_distribution<double>(0, 2 * kPi)(rng);
      s.data.observations[i].pixel += len * Eigen::Vector2d(std::cos(ang), std::sin(ang));
      s.outlier[i] = true;
    }
  }
  return s;
}

}  // namespace avs::testing
