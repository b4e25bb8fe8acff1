#pragma once
// From an identification to an as-built block (model/io/head_file.h), the compensated model, and
// `avs check`'s verdicts, computed from the as-built block alone.
//
// Decision rule of a part (docs/identification.md), at confidence γ:
//   PASS  every toleranced error of the part is measured on its own and |x̂| + k·σ ≤ tol for each,
//         k the two-sided normal quantile of γ (a truly out-of-tolerance error passes with
//         probability ≤ (1 − γ)/2, so the part's false-PASS rate is ≤ 1 − γ);
//   FAIL  the data prove that no error set inside the part's tolerance box is consistent with
//         them: with F the estimable link-error functionals supported on the part's errors
//         (singles and combinations; every other error, mount and the target free), d² =
//         min over the box of (F·x − F·x̂)ᵀ Cov(F·x̂)⁻¹ (F·x − F·x̂) exceeds χ²_m(γ), m = rank of F.
//         Under an in-tolerance truth x*, d² ≤ (F·x* − F·x̂)ᵀCov⁻¹(…) ~ χ²_m, so the false-FAIL
//         rate is ≤ 1 − γ however many combinations are tested; and d > k_m iff some estimable
//         c (a separating hyperplane) has |cᵀx̂| − k_m·σ_c > Σ|c_i|·tol_i;
//   UNDETERMINED otherwise, naming the weak direction or the too-large σ that keeps it open.
// A tolerance of 0 is a tolerance (the design took the error as exactly 0): such a part can FAIL
// but never PASS. Only a tolerance that is not finite (possible in code, not in a plan file)
// leaves an error out of its part.
// The same test over the union of all parts' errors gives a FAIL of the head ("at least one of
// tilt, left_base is out of tolerance") that no single part shows. No PASS or FAIL at all when
// the noise model is not trusted.
#include <string>
#include <vector>

#include "calib/identify.h"
#include "model/io/head_file.h"
#include "model/statistics.h"
#include "model/tolerance_plan.h"

namespace avs {

// The as_built block of an identification: link errors (as presented in the result's gauge),
// σ of the measured ones, the estimable combinations and their joint covariance, what each
// unmeasured error trades with, the identified mounts.
io::AsBuiltBlock MakeAsBuiltBlock(const IdentificationResult& result, const std::string& source);

// What an unmeasured parameter trades with (the weak direction through it, coefficients in
// column-scaled units: how much each moves the data) and what measurement would close it, e.g.
// "trades with mount[left].ry (+1.00): a measured mount would close it".
std::string WeakDirectionNote(const IdentificationResult& result, int parameter);

// The compensated model: nominal + identified link errors, with the identified mounts.
// Unmeasured errors are at the value the gauge gave them, exact for gauge directions: the mounts
// and the target absorbed the rest. For uncertainty, propagate block.covariance.
Head CompensatedModel(const Head& nominal, const io::AsBuiltBlock& block);

enum class Verdict { kPass, kFail, kUndetermined };
const char* VerdictName(Verdict v);

// One measured error against its tolerance: PASS when |x| + kσ ≤ tol, FAIL when |x| − kσ > tol,
// else UNDETERMINED; a parameter not measured is UNDETERMINED. (The report's per-error column;
// a part's verdict is CheckAsBuilt's rule above.)
Verdict JudgeError(double value, double sigma, bool measured, double tolerance, double k);

// k with P(χ²_m ≤ k²) = confidence.
double ChiQuantile(int dimension, double confidence);

struct CheckLine {
  std::string part;
  int link = 0;
  int parameter = 0;  // dh index
  double value = 0, sigma = 0, tolerance = 0;  // rad or mm
  bool determined = false;                     // measured on its own
  Verdict verdict = Verdict::kUndetermined;    // JudgeError's
  std::string weak;                            // for an unmeasured error: block.weak
};

struct PartVerdict {
  std::string name;
  Verdict verdict = Verdict::kUndetermined;
  std::string reason;          // why, in one line
  int dimension = 0;           // m: estimable functionals supported on the part's errors
  double distance = 0;         // d of the box test (Mahalanobis units)
  double k_fail = 0;           // sqrt(χ²_m(γ))
};

struct CheckReport {
  double confidence = 0, k = 0;
  bool trusted = true;
  std::string noise;
  std::vector<CheckLine> lines;
  std::vector<PartVerdict> parts;
  PartVerdict head;            // the union of every part: FAIL when the data reject the whole box
  bool any_fail = false;       // a part FAILs or the head does
  std::string DecisionRule() const;
  std::string Format(const Head& head, const io::FileUnits& units) const;
  std::string Json(const Head& head) const;
};

// Every part of the plan by the decision rule above.
CheckReport CheckAsBuilt(const Head& head, const io::AsBuiltBlock& block, const TolerancePlan& plan,
                         double confidence);

// The box test alone, for the estimable link-error functionals of `block` supported on the errors
// `inside` (tolerance per link error, rad/mm): fills dimension, distance, k_fail and, when the
// test fails, the link errors entering the separating functional (`separating`).
void BoxTest(const io::AsBuiltBlock& block, const std::vector<int>& inside, const Eigen::VectorXd& tolerance,
             double confidence, PartVerdict* out, std::vector<int>* separating);

}  // namespace avs
