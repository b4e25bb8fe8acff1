#pragma once
// The report of `avs identify`, as text and as JSON: per parameter the value, σ, the designed
// tolerance and a verdict; reprojection RMS before and after, per camera and per frame; the
// identifiability findings before and after, and what was done about them; down-weighted corners.
#include <string>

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

}  // namespace avs
