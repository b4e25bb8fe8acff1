#pragma once
// K-fold repeatability of an identification (`avs identify --folds K`, issue 9): the frames are
// split into K folds, the head is identified on each K−1 of them, and for every parameter the
// spread of the K estimates is compared with the σ the full identification reports.
//
// What ratio honest σ give (a delete-one-group jackknife over frames). Linearised, an estimate
// is the mean of per-frame contributions z_f, Var(x̂_N) = σ² with N frames, so Var(z_f) = Nσ².
// With m = N/K frames per fold, a fold estimate uses m(K−1) frames and two fold estimates share
// m(K−2):  Var(x_k) = Kσ²/(K−1),  Cov(x_i, x_j) = K(K−2)σ²/(K−1)².  The expected sample
// variance across the K estimates is Var − Cov = Kσ²/(K−1)², so
//     spread s ≈ σ·√K/(K−1)      (K = 5: 0.559σ; K = 10: 0.351σ)
// — much less than σ, because the folds overlap. The report therefore states the jackknife σ,
//     σ_jack = s·(K−1)/√K,   and the ratio  σ_jack/σ,  ≈ 1 for honest σ,
// > 1 when the reported σ are optimistic. One ratio from K estimates scatters by about
// 1/√(2(K−1)) (K = 5: ±35 %), so judge the RMS of the ratios over many parameters; frames are
// the unit of resampling, so corners that depend on each other within a frame (shared joint
// reading errors) are accounted for. Only parameters determined in the full fit and in every
// fold get a ratio; the gauge must be the same in all fits for the numbers to compare.
#include <functional>
#include <string>
#include <vector>

#include "calib/identify.h"
#include "calib/observation.h"
#include "model/progress.h"

namespace avs {

struct FoldLine {
  std::string label;              // IdentifyLayout label, e.g. "dtheta[2L]"
  bool angular = false;           // rad (else mm, px or unitless; see `unit`)
  std::string unit;               // of estimate, sigma, spread: "rad", "mm", "px", ""
  double estimate = 0, sigma = 0; // the full identification's
  std::vector<double> folds;      // per fold (NaN where the fold could not determine it)
  int measured_folds = 0;
  double spread = 0;              // sample standard deviation over folds
  double jackknife_sigma = 0;     // spread·(K−1)/√K
  double ratio = 0;               // jackknife_sigma / sigma (NaN when not every fold determined it)
  int farthest_fold = -1;         // the fold estimate farthest from the folds' mean (0-based)
};

struct FoldsReport {
  int k = 0;
  std::vector<std::vector<int>> fold_frames;  // frames left out by each fold
  std::vector<bool> fold_converged;
  std::vector<FoldLine> lines;                // every parameter determined by the full fit
  double rms_ratio = 0;                       // over lines with a ratio
  double max_ratio = 0;
  int ratios = 0;
  std::vector<std::string> warnings;

  std::string Format() const;
  std::string Json() const;
};

// Frame f goes to fold f mod K (captures are usually ordered along the joint range, so each fold
// spans it). Throws IdentifyError when K < 2 or a fold would leave fewer than 2 frames to fit.
std::vector<std::vector<int>> FoldFrames(int frames, int k);

// `full` is the identification on every frame with the same options.
FoldsReport RunFolds(const CaptureData& data, const IdentifyOptions& options, int k,
                     const IdentificationResult& full, const ProgressFn& progress = {});

}  // namespace avs
