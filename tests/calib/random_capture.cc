#include "random_capture.h"

#include <Eigen/SVD>
#include <limits>
#include <stdexcept>

#include "model/kinematics.h"

namespace avs::testing {

namespace {
Eigen::Isometry3d SmallMotion(std::mt19937_64* rng, double translation, double rotation) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w(rotation * u(*rng), rotation * u(*rng), rotation * u(*rng));
  if (w.norm() > 0) d.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  d.translation() = Eigen::Vector3d(translation * u(*rng), translation * u(*rng), translation * u(*rng));
  return d;
}
}  // namespace

Eigen::VectorXd EncoderSigma(const Head& head, const RandomCaptureOptions& o) {
  Eigen::VectorXd s(head.num_joints());
  for (int j = 0; j < head.num_joints(); ++j)
    s[j] = head.joints()[j].type == JointType::kPrismatic ? o.encoder_noise_length : o.encoder_noise_angle;
  return s;
}

CameraIntrinsics RandomCaptureIntrinsics() {
  CameraIntrinsics c;
  c.width = 640, c.height = 480;
  c.fx = 800, c.fy = 800, c.cx = 319.5, c.cy = 239.5;
  c.k1 = -0.1, c.k2 = 0.015, c.p1 = 0.0004, c.p2 = -0.0002, c.k3 = 0;
  return c;
}

bool ExactPixel(const Eigen::Isometry3d& base_from_link, const Eigen::Isometry3d& link_from_camera,
                const Eigen::Isometry3d& base_from_target, const CameraIntrinsics& intrinsics,
                const Eigen::Vector3d& target_point, Eigen::Vector2d* pixel) {
  const Eigen::Vector3d p = (base_from_link * link_from_camera).inverse() * (base_from_target * target_point);
  if (p.z() < 1) return false;
  *pixel = Project(intrinsics, p);
  return true;
}

RandomCapture MakeRandomCapture(const Head& head, const Eigen::VectorXd& link_errors,
                                const RandomCaptureOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> normal(0, 1);
  RandomCapture s;
  s.link_errors = link_errors;
  for (const Camera& c : head.cameras())
    s.link_from_camera.push_back(c.link_from_camera *
                                 SmallMotion(&rng, o.mount_translation_error, o.mount_rotation_error));
  s.intrinsics.assign(head.num_cameras(), RandomCaptureIntrinsics());

  // The board faces the cameras' mean optical axis at the middle joints, centred on the point
  // the nominal axes pass closest to (least squares over the camera rays; the true mounts' 0.5°
  // would move the meeting point of nearly parallel axes by metres), tilted up to 15°.
  KinematicsData kin(head);
  ForwardKinematics(head, head.MidJoints(), &link_errors, &kin);
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero(), mean_axis = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int c = 0; c < head.num_cameras(); ++c) {
    const Eigen::Isometry3d cam = BaseFromCamera(head, kin, c);
    const Eigen::Vector3d axis = cam.linear().col(2);
    const Eigen::Matrix3d m = Eigen::Matrix3d::Identity() - axis * axis.transpose();
    a += m, b += m * cam.translation(), mean_axis += axis, centre += cam.translation() / head.num_cameras();
  }
  mean_axis.normalize();
  // Parallel axes meet nowhere: a weak pull towards parallel_distance ahead keeps it solvable.
  a += 1e-3 * Eigen::Matrix3d::Identity(), b += 1e-3 * (centre + o.parallel_distance * mean_axis);
  const Eigen::Vector3d aim = a.ldlt().solve(b);
  const double distance = (aim - centre).norm();
  const double tag = o.tag_size_fraction * distance, gap = 0.25 * tag, pitch = tag + gap;
  for (int row = 0; row < o.tag_rows; ++row)
    for (int col = 0; col < o.tag_cols; ++col) {
      const Eigen::Vector3d p(col * pitch, row * pitch, 0);
      s.board.push_back({row * o.tag_cols + col,
                         {p, p + Eigen::Vector3d(tag, 0, 0), p + Eigen::Vector3d(tag, tag, 0), p + Eigen::Vector3d(0, tag, 0)}});
    }
  const Eigen::Vector3d board_centre(0.5 * (o.tag_cols * pitch - gap), 0.5 * (o.tag_rows * pitch - gap), 0);
  Eigen::Matrix3d facing;  // board x right, y down, z away from the cameras
  const Eigen::Vector3d right = mean_axis.cross(Eigen::Vector3d::UnitZ()).normalized();
  facing << right, mean_axis.cross(right), mean_axis;
  const Eigen::Vector3d tilt_axis(normal(rng), normal(rng), normal(rng));
  s.base_from_target.linear() =
      Eigen::AngleAxisd(0.26 * (2 * unit(rng) - 1), tilt_axis.normalized()).toRotationMatrix() * facing;
  s.base_from_target.translation() = aim - s.base_from_target.linear() * board_centre;

  const Eigen::VectorXd encoder = EncoderSigma(head, o);
  std::vector<CameraIntrinsics> start = s.intrinsics;
  for (CameraIntrinsics& c : start) {
    c.fx *= 1 + o.intrinsics_start_error * (2 * unit(rng) - 1);
    c.fy *= 1 + o.intrinsics_start_error * (2 * unit(rng) - 1);
    c.cx += 100 * o.intrinsics_start_error * (2 * unit(rng) - 1);
    c.cy += 100 * o.intrinsics_start_error * (2 * unit(rng) - 1);
  }
  for (CaptureData* d : {&s.data, &s.held_out}) d->head = &head, d->intrinsics = start;

  const int total = o.frames + o.held_out_frames;
  const double margin = 4;  // px from the image border
  int made = 0;
  std::vector<CornerObservation> obs;
  while (made < total) {
    if (++s.attempts > 200 * total + 20000)
      throw std::runtime_error("random capture: the cameras of " + head.name() + " rarely see the board");
    Eigen::VectorXd q(head.num_joints());
    for (int j = 0; j < head.num_joints(); ++j)
      q[j] = head.joints()[j].lower + unit(rng) * (head.joints()[j].upper - head.joints()[j].lower);
    ForwardKinematics(head, q, &link_errors, &kin);
    obs.clear();
    bool enough = true;
    for (int c = 0; c < head.num_cameras() && enough; ++c) {
      const CameraIntrinsics& in = s.intrinsics[c];
      int seen = 0;
      for (const BoardTag& t : s.board) {
        std::array<Eigen::Vector2d, 4> px;
        bool inside = true;
        for (int k = 0; k < 4 && inside; ++k)
          inside = ExactPixel(kin.base_from_link[head.cameras()[c].link], s.link_from_camera[c], s.base_from_target,
                              in, t.corners[k], &px[k]) &&
                   px[k].x() > margin && px[k].y() > margin && px[k].x() < in.width - 1 - margin &&
                   px[k].y() < in.height - 1 - margin;
        if (!inside) continue;
        ++seen;
        for (int k = 0; k < 4; ++k) {
          CornerObservation ob;
          ob.camera = c, ob.tag_id = t.id, ob.corner = k, ob.target_point = t.corners[k];
          ob.pixel = px[k] + o.pixel_noise * Eigen::Vector2d(normal(rng), normal(rng));
          obs.push_back(ob);
        }
      }
      enough = seen >= o.min_tags_per_view;
    }
    if (!enough) continue;
    const bool fitted = made < o.frames;
    CaptureData& d = fitted ? s.data : s.held_out;
    for (CornerObservation& ob : obs) {
      ob.frame = d.num_frames();
      d.observations.push_back(ob);
    }
    Eigen::VectorXd reading = q;
    for (int j = 0; j < q.size(); ++j) reading[j] += encoder[j] * normal(rng);
    d.frame_joints.push_back(reading);
    d.frame_ids.push_back("f" + std::to_string(made));
    (fitted ? s.true_joints : s.held_out_true_joints).push_back(q);
    ++made;
  }
  s.outlier.assign(s.data.observations.size(), false);
  for (size_t i = 0; i < s.data.observations.size() && o.outlier_fraction > 0; ++i) {
    if (unit(rng) >= o.outlier_fraction) continue;
    const double len = 5 + 15 * unit(rng), ang = 2 * M_PI * unit(rng);
    s.data.observations[i].pixel += len * Eigen::Vector2d(std::cos(ang), std::sin(ang));
    s.outlier[i] = true;
  }
  return s;
}

namespace {
Eigen::Isometry3d Motion(const Eigen::Ref<const Eigen::VectorXd>& tw) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = tw.tail<3>();
  if (w.norm() > 0) d.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  d.translation() = tw.head<3>();
  return d;
}

// Every corner of the capture (true joints) for parameters p of the oracle's layout, stacked.
Eigen::VectorXd OracleCorners(const Head& head, const RandomCapture& s, bool intrinsics, const Eigen::VectorXd& p) {
  const int nl = head.num_errors(), nc = head.num_cameras();
  const Eigen::VectorXd errors = s.link_errors + p.head(nl);
  std::vector<Eigen::Isometry3d> mounts(nc);
  std::vector<CameraIntrinsics> intr = s.intrinsics;
  for (int c = 0; c < nc; ++c) {
    mounts[c] = s.link_from_camera[c] * Motion(p.segment<6>(nl + 6 * c));
    if (!intrinsics) continue;
    auto a = intr[c].ToArray();
    for (int i = 0; i < kIntrinsicsSize; ++i) a[i] += p[nl + 6 * nc + 6 + kIntrinsicsSize * c + i];
    intr[c] = CameraIntrinsics::FromArray(a.data(), intr[c].width, intr[c].height);
  }
  const Eigen::Isometry3d target = Motion(p.segment<6>(nl + 6 * nc)) * s.base_from_target;
  Eigen::VectorXd out(2 * s.data.observations.size());
  KinematicsData kin(head);
  int frame = -1;
  for (size_t i = 0; i < s.data.observations.size(); ++i) {
    const CornerObservation& ob = s.data.observations[i];
    if (ob.frame != frame) ForwardKinematics(head, s.true_joints[ob.frame], &errors, &kin), frame = ob.frame;
    Eigen::Vector2d px;
    if (!ExactPixel(kin.base_from_link[head.cameras()[ob.camera].link], mounts[ob.camera], target, intr[ob.camera],
                    ob.target_point, &px))
      throw std::runtime_error("estimability oracle: a corner went behind its camera");
    out.segment<2>(2 * i) = px;
  }
  return out;
}
}  // namespace

EstimabilityOracle ComputeEstimabilityOracle(const Head& head, const RandomCapture& s, bool intrinsics,
                                             double rank_tolerance) {
  const int nl = head.num_errors(), nc = head.num_cameras();
  const int n = nl + 6 * nc + 6 + (intrinsics ? kIntrinsicsSize * nc : 0);
  // Steps: 1e-6 rad or unitless, 1e-4 mm, 1e-3 px (fx, fy, cx, cy): round-off and truncation
  // both far below the gap between null and weakest determined directions.
  Eigen::VectorXd step(n);
  for (int k = 0; k < nl; ++k) step[k] = DhIsAngular(k % 4) ? 1e-6 : 1e-4;
  for (int k = nl; k < nl + 6 * nc + 6; ++k) step[k] = (k - nl) % 6 < 3 ? 1e-4 : 1e-6;
  for (int k = nl + 6 * nc + 6; k < n; ++k) step[k] = (k - nl - 6 * nc - 6) % kIntrinsicsSize < 4 ? 1e-3 : 1e-6;
  Eigen::MatrixXd j(2 * s.data.observations.size(), n);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < n; ++k) {
    p[k] = step[k];
    const Eigen::VectorXd plus = OracleCorners(head, s, intrinsics, p);
    p[k] = -step[k];
    j.col(k) = (plus - OracleCorners(head, s, intrinsics, p)) / (2 * step[k]);
    p[k] = 0;
  }
  EstimabilityOracle o;
  o.num_link_errors = nl, o.num_parameters = n;
  o.column_norm = j.colwise().norm().transpose();
  for (int k = 0; k < n; ++k) j.col(k) /= o.column_norm[k] > 0 ? o.column_norm[k] : 1;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeThinV);
  o.singular_values = svd.singularValues();
  int rank = 0;
  while (rank < n && o.singular_values[rank] > rank_tolerance * o.singular_values[0]) ++rank;
  o.null_space = svd.matrixV().rightCols(n - rank);
  o.gap = rank < n ? o.singular_values[rank - 1] / std::max(o.singular_values[rank], 1e-300)
                   : std::numeric_limits<double>::infinity();
  for (int k = 0; k < nl; ++k) o.error_estimable.push_back(o.null_space.row(k).norm() < 1e-5);
  return o;
}

double EstimabilityOracle::NullFraction(const Eigen::VectorXd& c) const {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(num_parameters);
  // y-space coefficients: cᵀx = cᵀ(y ∘ 1/norm) = (c ∘ 1/norm)ᵀ y.
  for (int k = 0; k < c.size(); ++k) y[k] = c[k] / column_norm[k];
  if (y.norm() == 0) return 0;
  return (null_space.transpose() * y).norm() / y.norm();
}

double EstimabilityOracle::NullEffect(const Eigen::VectorXd& c, const Eigen::VectorXd& dx) const {
  Eigen::VectorXd cy = Eigen::VectorXd::Zero(num_parameters);
  for (int k = 0; k < c.size(); ++k) cy[k] = c[k] / column_norm[k];
  const Eigen::VectorXd dy = dx.head(num_parameters).cwiseProduct(column_norm);
  return (null_space.transpose() * cy).dot(null_space.transpose() * dy);
}

Eigen::MatrixXd EstimabilityOracle::EstimableLinkCombinations() const {
  // In scaled link coordinates the estimable combinations are the complement of the span of the
  // null vectors' link parts; back in x units a scaled coefficient u is c = u ∘ norm.
  const Eigen::MatrixXd b = null_space.topRows(num_link_errors);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(b, Eigen::ComputeFullU);
  int r = 0;
  while (r < svd.singularValues().size() && svd.singularValues()[r] > 1e-6) ++r;
  Eigen::MatrixXd u = svd.matrixU().rightCols(num_link_errors - r);
  for (int k = 0; k < num_link_errors; ++k) u.row(k) *= column_norm[k];
  return u.householderQr().householderQ() * Eigen::MatrixXd::Identity(num_link_errors, u.cols());
}

}  // namespace avs::testing
