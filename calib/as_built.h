#pragma once
// From an identification to an as-built head, the compensated model, and `avs check`'s verdicts.
#include <string>
#include <vector>

#include "calib/identify.h"
#include "model/io/head_file.h"
#include "model/statistics.h"
#include "model/tolerance_plan.h"

namespace avs {

// The as_built block of an identification: link errors, their σ (NaN where undetermined), the
// link-error covariance (zero rows for undetermined errors) and the identified mounts.
io::AsBuiltBlock MakeAsBuiltBlock(const IdentificationResult& result, const std::string& source);

// The compensated model: nominal + identified link errors, with the identified mounts.
// Undetermined errors are at the value they were held at (0), which is exact for gauge
// directions: the mounts and the target absorbed them. For uncertainty, propagate
// block.covariance (link errors; mount uncertainty is not part of the file format).
Head CompensatedModel(const Head& nominal, const io::AsBuiltBlock& block);


enum class Verdict { kPass, kFail, kUndetermined };
const char* VerdictName(Verdict v);

// PASS when |x| + kσ ≤ tol, FAIL when |x| − kσ > tol, else UNDETERMINED; a parameter the data
// could not determine is UNDETERMINED.
Verdict JudgeError(double value, double sigma, bool determined, double tolerance, double k);

struct CheckLine {
  std::string part;
  int link = 0;
  int parameter = 0;  // dh index
  double value = 0, sigma = 0, tolerance = 0;  // rad or mm
  bool determined = false;
  Verdict verdict = Verdict::kUndetermined;
};

struct CheckReport {
  double confidence = 0, k = 0;
  std::vector<CheckLine> lines;
  std::vector<std::pair<std::string, Verdict>> parts;  // FAIL if any line fails, PASS if all pass
  bool any_fail = false;
  std::string Format(const Head& head, const io::FileUnits& units) const;
  std::string Json(const Head& head) const;
};

// Every link of every part of the plan, each of dθ, dd, dr, dα against the part's tolerance.
CheckReport CheckAsBuilt(const Head& head, const io::AsBuiltBlock& block, const TolerancePlan& plan,
                         double confidence);

}  // namespace avs
