// Camera calibration as the zero-joint case of the identification (issue 13): a head with no
// links and its cameras on the base, a target moved by hand (one unknown pose per frame, each
// eliminated per frame). On the same corners the identification must give cv::calibrateCamera's
// intrinsics and RMS, and cv::stereoCalibrate's camera-to-camera extrinsics: OpenCV solves the
// same least-squares problem (its 5-coefficient model is our 9 intrinsics), so the two optima
// agree far inside the statistical σ.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <memory>
#include <random>

#include "arrangement_synthetic.h"
#include "calib/identify.h"
#include "model/units.h"

namespace avs {
namespace {

using testing::BoardGrid;
using testing::LookRotation;

CameraIntrinsics TrueLens(int c) {
  CameraIntrinsics k;
  k.width = 640, k.height = 480;
  k.fx = 700 + 15 * c, k.fy = 702 + 10 * c, k.cx = 318 + 4 * c, k.cy = 243 - 3 * c;
  k.k1 = -0.21, k.k2 = 0.06, k.p1 = 0.0012, k.p2 = -0.0007, k.k3 = -0.01;
  return k;
}

CameraIntrinsics StartLens(const CameraIntrinsics& t) {
  CameraIntrinsics k = t;
  k.fx *= 1.03, k.fy *= 1.03, k.cx += 6, k.cy -= 5, k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0;
  return k;
}

// A rig of `cameras` static cameras (the second 120 mm to the right, toed in by 3°), and a board
// of 8 × 11 points at 25 mm held by hand at `frames` random poses 450-900 mm ahead.
struct Rig {
  explicit Rig(Head h) : head(std::move(h)) {}
  Head head;
  testing::SyntheticTruth truth;
  std::vector<TargetMount> targets;
  CaptureData data;
};

std::unique_ptr<Rig> MakeRig(int cameras, int frames, uint64_t seed, double pixel_sigma) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Camera> cams;
  for (int c = 0; c < cameras; ++c) {
    Camera cam;
    cam.name = c == 0 ? "left" : "right";
    cam.link = -1;
    cam.focal_length = 6;
    cam.link_from_camera = Eigen::Isometry3d::Identity();
    cam.link_from_camera.linear() = Eigen::AngleAxisd(DegToRad(-3.0 * c), Eigen::Vector3d::UnitY()).toRotationMatrix();
    cam.link_from_camera.translation() = Eigen::Vector3d(120.0 * c, 0, 0);
    cams.push_back(cam);
  }
  auto rig = std::make_unique<Rig>(Head("rig", {}, {}, cams));
  TargetMount board;
  board.name = "board";
  board.placement = TargetPlacement::kFree;
  rig->targets = {board};
  testing::SyntheticTruth& t = rig->truth;
  t.link_errors = Eigen::VectorXd(0);
  // The true rig: camera 0 is the world; camera 1 off its nominal mount by a little.
  t.link_from_camera = {cams[0].link_from_camera};
  if (cameras > 1) t.link_from_camera.push_back(cams[1].link_from_camera * testing::SmallPose(&rng, 2, DegToRad(0.5)));
  t.free_pose.resize(1);
  const std::vector<Eigen::Vector3d> grid = BoardGrid(8, 11, 25);
  const Eigen::Vector3d centre(125, 87.5, 0);
  for (int f = 0; f < frames; ++f) {
    const double z = 450 + 225 * (1 + u(rng));
    const Eigen::Vector3d at(60.0 * (cameras - 1) + 0.25 * z * u(rng), 0.18 * z * u(rng), z);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(DegToRad(35) * u(rng), Eigen::Vector3d::UnitX()).toRotationMatrix() *
                              Eigen::AngleAxisd(DegToRad(35) * u(rng), Eigen::Vector3d::UnitY()).toRotationMatrix() *
                              Eigen::AngleAxisd(DegToRad(20) * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = r;
    p.translation() = at - r * centre;
    t.free_pose[0][f] = p;
    t.true_joints.push_back(Eigen::VectorXd(0));
  }
  for (int c = 0; c < cameras; ++c) t.intrinsics.push_back(TrueLens(c));
  rig->data = CaptureData{};
  rig->data.head = &rig->head;
  rig->data.targets = rig->targets;
  for (int c = 0; c < cameras; ++c) rig->data.intrinsics.push_back(StartLens(TrueLens(c)));
  testing::ProjectCapture(rig->head, t, rig->targets, grid, pixel_sigma, Eigen::VectorXd(0), &rng, &rig->data);
  return rig;
}

IdentifyOptions CalibrationOptions() {
  IdentifyOptions o;
  o.estimate_intrinsics = true;
  o.loss = LossKind::kNone;  // OpenCV's least squares
  return o;
}

// Per camera, per frame: the corners (object, image) as OpenCV takes them.
void OpenCvViews(const CaptureData& d, int camera, std::vector<std::vector<cv::Point3f>>* obj,
                 std::vector<std::vector<cv::Point2f>>* img, std::vector<int>* frames) {
  for (int f = 0; f < d.num_frames(); ++f) {
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> i;
    for (const CornerObservation& c : d.observations)
      if (c.frame == f && c.camera == camera)
        o.emplace_back(c.target_point.x(), c.target_point.y(), c.target_point.z()), i.emplace_back(c.pixel.x(), c.pixel.y());
    if (o.size() < 6) continue;
    obj->push_back(o), img->push_back(i), frames->push_back(f);
  }
}

TEST(ArrangementCalibrate, OneCameraEqualsCvCalibrateCamera) {
  auto rigp = MakeRig(1, 20, 7, 0.25);
  Rig& rig = *rigp;
  // OpenCV on exactly the corners the identification sees (frames with 6+ corners).
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  std::vector<int> frames;
  OpenCvViews(rig.data, 0, &obj, &img, &frames);
  ASSERT_EQ(static_cast<int>(frames.size()), rig.data.num_frames());
  const CameraIntrinsics s = rig.data.intrinsics[0];
  cv::Mat k = (cv::Mat_<double>(3, 3) << s.fx, 0, s.cx, 0, s.fy, s.cy, 0, 0, 1), dist = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rv, tv;
  cv::Mat std_intr, std_extr, per_view;
  const double cv_rms = cv::calibrateCamera(obj, img, cv::Size(640, 480), k, dist, rv, tv, std_intr, std_extr, per_view,
                                            cv::CALIB_USE_INTRINSIC_GUESS,
                                            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 500, 1e-16));
  const IdentificationResult r = IdentifyHead(rig.data, CalibrationOptions());
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_FALSE(r.reference.empty());
  const double cv_values[9] = {k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2), k.at<double>(1, 2),
                               dist.at<double>(0), dist.at<double>(1), dist.at<double>(2), dist.at<double>(3),
                               dist.at<double>(4)};
  const CameraIntrinsics truth = TrueLens(0);
  const double truth_values[9] = {truth.fx, truth.fy, truth.cx, truth.cy, truth.k1, truth.k2, truth.p1, truth.p2, truth.k3};
  double worst_ratio = 0;
  const double points = static_cast<double>(rig.data.observations.size());
  const double unknowns = kIntrinsicsSize + 6.0 * rig.data.num_frames();
  for (int i = 0; i < kIntrinsicsSize; ++i) {
    const int p = r.layout.IntrinsicsOffset(0) + i;
    ASSERT_TRUE(r.measured[p]) << r.layout.labels[p];
    const double ratio = std::abs(r.estimate[p] - cv_values[i]) / r.sigma[p];
    worst_ratio = std::max(worst_ratio, ratio);
    EXPECT_LT(ratio, 0.01) << r.layout.labels[p] << " ours " << r.estimate[p] << " OpenCV " << cv_values[i] << " sigma "
                           << r.sigma[p];
    // Our σ and OpenCV's stdDeviationsIntrinsics: the same (JᵀJ)⁻¹, but OpenCV divides the sum of
    // squared residuals by (points − unknowns) where the residuals are 2 per point; ours by
    // (2·points − unknowns). Corrected for that, they must agree.
    const double cv_sigma = std_intr.at<double>(i) * std::sqrt((points - unknowns) / (2 * points - unknowns));
    EXPECT_NEAR(r.sigma[p] / cv_sigma, 1, 0.02) << r.layout.labels[p];
    EXPECT_LT(std::abs(r.estimate[p] - truth_values[i]), 4 * r.sigma[p]) << r.layout.labels[p];
  }
  // OpenCV's RMS is per point (both axes); ours per image axis.
  const double ours = r.rms_after * std::sqrt(2.0);
  std::printf("calibrateCamera: largest |ours - OpenCV| / sigma %.2e; RMS ours %.6f px, OpenCV %.6f px\n", worst_ratio,
              ours, cv_rms);
  EXPECT_NEAR(ours, cv_rms, 1e-3);
}

TEST(ArrangementCalibrate, StereoRigEqualsCvStereoCalibrate) {
  auto rigp = MakeRig(2, 24, 8, 0.25);
  Rig& rig = *rigp;
  // Frames where both cameras see the whole board (stereoCalibrate takes one object list per view).
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img[2];
  std::vector<bool> keep(rig.data.num_frames(), false);
  {
    std::vector<std::vector<cv::Point3f>> o[2];
    std::vector<int> f[2];
    OpenCvViews(rig.data, 0, &o[0], &img[0], &f[0]);
    OpenCvViews(rig.data, 1, &o[1], &img[1], &f[1]);
    std::vector<std::vector<cv::Point2f>> i0, i1;
    for (size_t a = 0; a < f[0].size(); ++a)
      for (size_t b = 0; b < f[1].size(); ++b)
        if (f[0][a] == f[1][b] && o[0][a].size() == 88 && o[1][b].size() == 88)
          obj.push_back(o[0][a]), i0.push_back(img[0][a]), i1.push_back(img[1][b]), keep[f[0][a]] = true;
    img[0] = i0, img[1] = i1;
  }
  ASSERT_GE(obj.size(), 12u);
  // The identification on exactly those frames.
  std::vector<CornerObservation> kept;
  for (const CornerObservation& o : rig.data.observations)
    if (keep[o.frame]) kept.push_back(o);
  rig.data.observations = kept;
  const IdentificationResult r = IdentifyHead(rig.data, CalibrationOptions());
  ASSERT_TRUE(r.converged) << r.message;
  cv::Mat k[2], d[2];
  for (int c = 0; c < 2; ++c) {
    const CameraIntrinsics& s = rig.data.intrinsics[c];
    k[c] = (cv::Mat_<double>(3, 3) << s.fx, 0, s.cx, 0, s.fy, s.cy, 0, 0, 1);
    d[c] = cv::Mat::zeros(5, 1, CV_64F);
  }
  cv::Mat rot, tr, e, f;
  const double cv_rms = cv::stereoCalibrate(obj, img[0], img[1], k[0], d[0], k[1], d[1], cv::Size(640, 480), rot, tr, e, f,
                                            cv::CALIB_USE_INTRINSIC_GUESS,
                                            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 500, 1e-16));
  // Ours: right_from_left = (base_from_right)⁻¹ · base_from_left, left being the reference.
  const Eigen::Isometry3d right_from_left = r.link_from_camera[1].inverse() * r.link_from_camera[0];
  Eigen::Matrix3d cv_r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cv_r(i, j) = rot.at<double>(i, j);
  const Eigen::Vector3d cv_t(tr.at<double>(0), tr.at<double>(1), tr.at<double>(2));
  const int m = r.layout.MountOffset(1);
  double worst = 0;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(r.measured[m + i] && r.measured[m + 3 + i]);
    // A mount correction δ of the right camera moves right_from_left by about −δ (its frame).
    const double rt = std::abs(right_from_left.translation()[i] - cv_t[i]) / r.sigma[m + i];
    const Eigen::AngleAxisd dr(right_from_left.linear() * cv_r.transpose());
    const double rr = std::abs((dr.angle() * dr.axis())[i]) / r.sigma[m + 3 + i];
    worst = std::max({worst, rt, rr});
    EXPECT_LT(rt, 0.01) << "T[" << i << "] ours " << right_from_left.translation()[i] << " OpenCV " << cv_t[i];
    EXPECT_LT(rr, 0.01) << "rotation axis " << i;
  }
  for (int c = 0; c < 2; ++c) {
    const double cv_values[4] = {k[c].at<double>(0, 0), k[c].at<double>(1, 1), k[c].at<double>(0, 2), k[c].at<double>(1, 2)};
    for (int i = 0; i < 4; ++i) {
      const int p = r.layout.IntrinsicsOffset(c) + i;
      worst = std::max(worst, std::abs(r.estimate[p] - cv_values[i]) / r.sigma[p]);
      EXPECT_LT(std::abs(r.estimate[p] - cv_values[i]) / r.sigma[p], 0.01) << r.layout.labels[p];
    }
  }
  const double ours = r.rms_after * std::sqrt(2.0);
  std::printf("stereoCalibrate: largest |ours - OpenCV| / sigma %.2e (extrinsics and K); RMS ours %.6f px, OpenCV %.6f px\n",
              worst, ours, cv_rms);
  EXPECT_NEAR(ours, cv_rms, 1e-3);
}

TEST(ArrangementCalibrate, AMovingTargetFrameSeenWithFewerThanFourCornersIsAListedSkip) {
  auto rigp = MakeRig(1, 12, 9, 0.25);
  Rig& rig = *rigp;
  // Frame 3 keeps only 3 corners: its pose cannot be found; those corners are left out, listed.
  std::vector<CornerObservation> obs;
  int kept3 = 0;
  for (const CornerObservation& o : rig.data.observations)
    if (o.frame != 3 || kept3++ < 3) obs.push_back(o);
  rig.data.observations = obs;
  rig.data.frame_ids.clear();
  for (int f = 0; f < rig.data.num_frames(); ++f) rig.data.frame_ids.push_back("f" + std::to_string(f));
  const IdentificationResult r = IdentifyHead(rig.data, CalibrationOptions());
  ASSERT_TRUE(r.converged);
  ASSERT_EQ(r.skipped.size(), 1u);
  EXPECT_NE(r.skipped[0].find("frame f3: target 'board' moves between frames and no camera sees 4 of its corners there: "
                              "its 3 corner(s) are left out"),
            std::string::npos)
      << r.skipped[0];
  EXPECT_EQ(r.num_corners, static_cast<int>(obs.size()) - 3);
}

}  // namespace
}  // namespace avs
