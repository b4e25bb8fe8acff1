#pragma once
// The report of `avs identify`, as text and as JSON: per parameter the value, σ, the designed
// tolerance and a verdict; reprojection RMS before and after, per camera and per frame; the
// identifiability findings before and after, and what was done about them; down-weighted corners.
#include <string>

#include "calib/dataset.h"
#include "calib/identify.h"
#include "model/io/head_file.h"

namespace avs {

struct ReportContext {
  const Head* head = nullptr;
  io::FileUnits units;                 // for link errors and mount translations
  Eigen::VectorXd tolerance;           // per link error (rad, mm); empty: no plan given
  std::string plan_name;
  double confidence = 0.95;            // of the verdicts
};

std::string FormatIdentificationReport(const IdentificationResult& r, const CaptureData& data, const ReportContext& ctx);
std::string FormatIdentificationJson(const IdentificationResult& r, const CaptureData& data, const ReportContext& ctx);

// For a synthetic dataset: each measured link error and each estimable combination against the
// truth, as (x̂ − x)/σ.
struct TruthComparison {
  struct Line {
    int index = 0;           // link-error index
    double truth = 0, estimate = 0, sigma = 0, z = 0;  // rad or mm; z = (estimate − truth)/σ
  };
  std::vector<Line> lines;   // measured link errors only
  std::vector<Line> combinations;  // index into IdentificationResult::combinations
  double max_abs_z = 0, rms_z = 0;
  int within_3_sigma = 0;
};
TruthComparison CompareWithTruth(const IdentificationResult& r, const Eigen::VectorXd& true_link_errors);
std::string FormatTruthComparison(const IdentificationResult& r, const CaptureData& data,
                                  const calib::GroundTruth& truth, const ReportContext& ctx);

}  // namespace avs
