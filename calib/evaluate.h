#pragma once
// Held-out validation (`avs evaluate`, issue 9): how well a head model predicts the corners of a
// capture it was not fitted to. For each model (nominal, as-built, and the truth of a synthetic
// dataset) only the target pose is fitted, 6 parameters by a small Ceres problem over the SAME
// residual as the identification (calib/identify_cost.h MakeCornerCost, analytic M1..M4
// Jacobian) with every link, mount and intrinsics block held constant, under the same robust
// loss; then the corners' reprojection RMS per camera and per frame, and the triangulation error
// of corners seen by two or more cameras (paper eq. 27-38, model/triangulation.h) in the target
// frame, against the target's known geometry.
//
// Why refit the target: the base frame of a head exists only through the target (a gauge of the
// identification, calib/identify.h), so a model is judged on what it can be held to, the
// relative geometry of its camera poses over the joint range. The identified head's held-out RMS
// should come close to the true head's (both at the pixel noise); the nominal's is far above.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "calib/camera_model.h"
#include "calib/dataset.h"
#include "calib/identify.h"
#include "calib/observation.h"
#include "model/head.h"
#include "model/io/head_file.h"

namespace avs {

struct EvaluateOptions {
  LossKind loss = LossKind::kHuber;  // as identify: residuals above loss_scale are down-weighted
  double loss_scale = 1.0;           // px
  int max_iterations = 50;
};

// A model to test: a head (errors and mounts already applied) and the intrinsics it is used with.
struct ModelToEvaluate {
  std::string name;    // "nominal", "as-built", "true"
  std::string note;    // where the head and intrinsics come from, one line
  Head head;
  std::vector<CameraIntrinsics> intrinsics;  // per head camera
};

struct RmsLine {
  std::string name;  // camera or frame
  int corners = 0;
  double rms = 0;    // px per image axis: sqrt(Σ|r|² / (2·corners))
};

struct TriangulationSummary {
  int corners = 0;         // target corners seen by two or more cameras in one frame
  double rms = 0, median = 0, max = 0;  // mm, |P̂ − X| in the target frame
};

struct ModelEvaluation {
  std::string name, note;
  bool converged = false;
  std::string message;                         // the solver's, one line
  Eigen::Isometry3d base_from_target = Eigen::Isometry3d::Identity();  // fitted
  int corners = 0;
  double rms = 0;                              // px per axis, every corner
  double max_residual = 0;                     // px, largest |r|
  int down_weighted = 0;                       // |r| > loss_scale
  std::vector<RmsLine> per_camera, per_frame;
  TriangulationSummary triangulation;
};

struct HeldOutEvaluation {
  int frames = 0, corners = 0;
  std::vector<ModelEvaluation> models;
  std::vector<std::string> notes;  // e.g. the head-file rule applied, intrinsics used

  std::string Format() const;      // the terminal report
  std::string Json() const;        // the same, as JSON (px, mm)
};

// Fits the target pose for `model` on `data` (whose head is ignored: model.head is used) and
// measures the residuals. Throws IdentifyError when no view has 4 corners.
ModelEvaluation EvaluateModel(const CaptureData& data, const ModelToEvaluate& model, const EvaluateOptions& options);

HeldOutEvaluation EvaluateModels(const CaptureData& data, const std::vector<ModelToEvaluate>& models,
                                 const EvaluateOptions& options);

// The models of `avs evaluate`: the nominal head of `head_file` with the dataset's intrinsics;
// if it has an as_built block, the as-built head (io::HeadFile::ModelForUse) with the file's
// intrinsics where they were estimated, else the dataset's; and with ground truth, the true head
// (dataset_head + truth errors and mounts) with the dataset's intrinsics. Throws
// std::runtime_error when head_file and the dataset's head differ in joints, links or cameras.
std::vector<ModelToEvaluate> ModelsForEvaluation(const io::HeadFile& head_file, const Head& dataset_head,
                                                 const std::vector<CameraIntrinsics>& dataset_intrinsics,
                                                 const std::optional<calib::GroundTruth>& truth);

}  // namespace avs
