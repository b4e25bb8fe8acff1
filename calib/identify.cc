#include "calib/identify.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iomanip>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <sstream>
#include <tuple>

#include "calib/plausibility.h"
#include "model/kinematics.h"
#include "model/parallel.h"
#include "model/units.h"

namespace avs {

const char* LossKindName(LossKind kind) {
  switch (kind) {
    case LossKind::kNone: return "none";
    case LossKind::kHuber: return "huber";
    case LossKind::kCauchy: return "cauchy";
  }
  return "?";
}

const char* GaugeModeName(GaugeMode mode) { return mode == GaugeMode::kFix ? "fix" : "prior"; }

bool IdentifyOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (loss != LossKind::kNone && !(loss_scale > 0)) return fail("loss_scale must be > 0 px");
  if (!(assumed_pixel_noise > 0)) return fail("assumed_pixel_noise must be > 0 px");
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return fail("rank_tolerance must be in (0, 1)");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (joint_noise.size() && !(joint_noise.array() > 0).all()) return fail("joint_noise: every value must be > 0");
  if (!(min_redundancy > 0)) return fail("min_redundancy must be > 0");
  if (gauge == GaugeMode::kPrior) {
    if (link_error_tolerance.size() == 0) return fail("gauge 'prior' needs the link-error tolerances of a plan");
    if (!(link_error_tolerance.array() > 0).all()) return fail("gauge 'prior' needs every tolerance > 0");
  }
  return true;
}

int IdentifyProblem::LocalSize(int frame) const {
  return data->head->num_joints() + 6 * static_cast<int>(frame_free[frame].size());
}

int IdentifyProblem::LocalTargetOffset(int frame, int target) const {
  const std::vector<int>& f = frame_free[frame];
  for (size_t k = 0; k < f.size(); ++k)
    if (f[k] == target) return data->head->num_joints() + 6 * static_cast<int>(k);
  return -1;
}

std::vector<Eigen::VectorXd> IdentifyProblem::ZeroLocal() const {
  std::vector<Eigen::VectorXd> v(data->num_frames());
  for (int f = 0; f < data->num_frames(); ++f) v[f] = Eigen::VectorXd::Zero(LocalSize(f));
  return v;
}

namespace {

void CheckData(const CaptureData& data, const IdentifyOptions& options) {
  if (!data.head) throw IdentifyError("no head given");
  const Head& head = *data.head;
  const std::vector<TargetMount> targets = data.Targets();
  bool any_free = false;
  for (size_t t = 0; t < targets.size(); ++t) {
    const TargetMount& tm = targets[t];
    any_free |= tm.placement == TargetPlacement::kFree;
    if (tm.placement == TargetPlacement::kOnLink && (tm.link < 0 || tm.link >= head.num_links()))
      throw IdentifyError("target '" + tm.name + "': carried by link " + std::to_string(tm.link) + ", the head has " +
                          std::to_string(head.num_links()) + " links");
    if (tm.placement != TargetPlacement::kOnLink && tm.link != -1)
      throw IdentifyError("target '" + tm.name + "': a " + TargetPlacementName(tm.placement) +
                          " target hangs from no link (link must be -1)");
  }
  if (head.num_joints() < 1 && !any_free)
    throw IdentifyError("the head has no joints and no target moves: nothing changes between frames (a camera or "
                        "rig is calibrated with a moving target: avs calibrate)");
  if (static_cast<int>(data.intrinsics.size()) != head.num_cameras())
    throw IdentifyError("intrinsics: " + std::to_string(data.intrinsics.size()) + " given, the head has " +
                        std::to_string(head.num_cameras()) + " cameras");
  if (options.joint_noise.size() && options.joint_noise.size() != head.num_joints())
    throw IdentifyError("joint_noise: " + std::to_string(options.joint_noise.size()) + " values, the head has " +
                        std::to_string(head.num_joints()) + " joints");
  if (options.gauge == GaugeMode::kPrior && options.link_error_tolerance.size() != head.num_errors())
    throw IdentifyError("link_error_tolerance: " + std::to_string(options.link_error_tolerance.size()) +
                        " values, the head has " + std::to_string(head.num_errors()) + " link errors");
  for (int f = 0; f < data.num_frames(); ++f)
    if (data.frame_joints[f].size() != head.num_joints())
      throw IdentifyError("frame " + data.FrameName(f) + ": " + std::to_string(data.frame_joints[f].size()) +
                          " joint values, the head has " + std::to_string(head.num_joints()) +
                          (data.frame_joints[f].size() == 0 ? " (a frame without joint readings)" : ""));
  for (size_t i = 0; i < data.observations.size(); ++i) {
    const CornerObservation& o = data.observations[i];
    if (o.frame < 0 || o.frame >= data.num_frames() || o.camera < 0 || o.camera >= head.num_cameras())
      throw IdentifyError("observation " + std::to_string(i) + ": frame or camera index out of range");
    if (o.target < 0 || o.target >= static_cast<int>(targets.size()))
      throw IdentifyError("observation " + std::to_string(i) + ": target " + std::to_string(o.target) + ", the capture has " +
                          std::to_string(targets.size()) + " target(s)");
    if (!o.pixel.allFinite() || !o.target_point.allFinite())
      throw IdentifyError("observation " + std::to_string(i) + ": not a finite number");
  }
}

// Pointers for a residual's blocks into x and the frame's local vector.
std::vector<double*> Pointers(const std::vector<BlockRef>& refs, double* x, double* local) {
  std::vector<double*> b;
  for (const BlockRef& r : refs) {
    switch (r.where) {
      case BlockRef::Where::kGlobal: b.push_back(x + r.offset); break;
      case BlockRef::Where::kLocal: b.push_back(local ? local + r.offset : nullptr); break;
      case BlockRef::Where::kConstant: b.push_back(const_cast<double*>(r.constant)); break;
    }
  }
  return b;
}

// The Ceres face of a residual: its global and constant blocks as they are, its frame-local
// blocks (joint offsets, free-target poses) as slices of the frame's one local block (so Schur
// group 0 is an independent set; a zero-size block, e.g. no joints, disappears).
class LocalSliceCost : public ceres::CostFunction {
 public:
  LocalSliceCost(std::unique_ptr<ceres::CostFunction> inner, std::vector<BlockRef> refs, int local_size)
      : inner_(std::move(inner)), refs_(std::move(refs)), local_size_(local_size) {
    set_num_residuals(inner_->num_residuals());
    for (const BlockRef& r : refs_)
      if (r.where != BlockRef::Where::kLocal) mutable_parameter_block_sizes()->push_back(r.size);
    if (local_size_ > 0) mutable_parameter_block_sizes()->push_back(local_size_);
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const int rows = num_residuals(), nb = static_cast<int>(refs_.size());
    const int local_index = static_cast<int>(parameter_block_sizes().size()) - 1;
    const double* local = local_size_ > 0 ? params[local_index] : nullptr;
    std::vector<const double*> inner(nb);
    std::vector<double*> jac(nb, nullptr);
    std::vector<std::vector<double>> storage(nb);
    static const double kNone = 0;
    for (int k = 0, o = 0; k < nb; ++k) {
      const BlockRef& r = refs_[k];
      if (r.where == BlockRef::Where::kLocal) {
        inner[k] = local ? local + r.offset : &kNone;
        if (jacobians && jacobians[local_index] && r.size > 0) {
          storage[k].assign(rows * r.size, 0.0);
          jac[k] = storage[k].data();
        }
      } else {
        inner[k] = params[o];
        if (jacobians) jac[k] = jacobians[o];
        ++o;
      }
    }
    if (!inner_->Evaluate(inner.data(), residuals, jacobians ? jac.data() : nullptr)) return false;
    if (jacobians && local_size_ > 0 && jacobians[local_index]) {
      double* out = jacobians[local_index];
      std::fill(out, out + rows * local_size_, 0.0);
      for (int k = 0; k < nb; ++k) {
        if (!jac[k] || refs_[k].where != BlockRef::Where::kLocal) continue;
        for (int r = 0; r < rows; ++r)
          for (int c = 0; c < refs_[k].size; ++c) out[r * local_size_ + refs_[k].offset + c] += jac[k][r * refs_[k].size + c];
      }
    }
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  std::vector<BlockRef> refs_;
  int local_size_;
};

// A ResidualTerm's evaluate function as a cost function.
class TermCost : public ceres::CostFunction {
 public:
  explicit TermCost(const IdentifyProblem::ResidualTerm& t) : term_(t) {
    set_num_residuals(t.rows);
    for (const BlockRef& r : t.blocks) mutable_parameter_block_sizes()->push_back(r.size);
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override { return term_.evaluate(p, r, j); }

 private:
  const IdentifyProblem::ResidualTerm& term_;
};

// The cost as Ceres sees it, and its parameter blocks (pointers into x and the frame block).
ceres::CostFunction* CeresCost(std::unique_ptr<ceres::CostFunction> inner, const std::vector<BlockRef>& refs,
                               int local_size, double* x, double* local, std::vector<double*>* blocks) {
  int locals = 0;
  bool whole = false;
  for (const BlockRef& r : refs)
    if (r.where == BlockRef::Where::kLocal) ++locals, whole = r.offset == 0 && r.size == local_size && r.size > 0;
  const std::vector<double*> all = Pointers(refs, x, local);
  if ((locals == 1 && whole) || (locals == 0 && local_size == 0)) {
    *blocks = all;
    return inner.release();
  }
  blocks->clear();
  for (size_t k = 0; k < refs.size(); ++k)
    if (refs[k].where != BlockRef::Where::kLocal) blocks->push_back(all[k]);
  if (local_size > 0) blocks->push_back(local);
  return new LocalSliceCost(std::move(inner), refs, local_size);
}

}  // namespace

std::vector<BlockRef> CornerBlockRefs(const IdentifyProblem& p, int i) {
  const CornerObservation& o = p.data->observations[i];
  const Head& head = *p.data->head;
  const CornerResidualData& d = p.corners[i];
  std::vector<BlockRef> b;
  for (int link : ResidualLinks(head, head.cameras()[o.camera].link, d.target_link))
    b.push_back({BlockRef::Where::kGlobal, p.layout.LinkOffset(link), 4, nullptr});
  b.push_back({BlockRef::Where::kGlobal, p.layout.MountOffset(o.camera), 6, nullptr});
  if (p.layout.target_block[o.target] >= 0)
    b.push_back({BlockRef::Where::kGlobal, p.layout.TargetOffset(o.target), 6, nullptr});
  else
    b.push_back({BlockRef::Where::kLocal, p.LocalTargetOffset(o.frame, o.target), 6, nullptr});
  if (p.layout.intrinsics)
    b.push_back({BlockRef::Where::kGlobal, p.layout.IntrinsicsOffset(o.camera), kIntrinsicsSize, nullptr});
  else
    b.push_back({BlockRef::Where::kConstant, 0, kIntrinsicsSize, p.fixed_intrinsics[o.camera].data()});
  b.push_back({BlockRef::Where::kLocal, 0, head.num_joints(), nullptr});
  return b;
}

namespace {

// r = w ⊙ δq for joints first and first + 1 (w = 1/σ_j, referenced): the joint-reading prior of one frame,
// whitened, on entries of the frame's local block (block_size ≥ the number of joints). Two rows,
// the second 0 (with a zero Jacobian row) past the last joint: the frames' residuals are then all
// 2-row blocks, so Ceres' Schur elimination runs its fixed-size <2, 4, *> kernel on TRICLOPS-like
// heads (4 joints, a static target) instead of the dynamic one.
class JointPrior : public ceres::CostFunction {
 public:
  JointPrior(const Eigen::VectorXd* w, int block_size, int first) : w_(*w), block_size_(block_size), first_(first) {
    set_num_residuals(2);
    mutable_parameter_block_sizes()->push_back(block_size);
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    const int n = static_cast<int>(w_.size());
    if (j && j[0]) std::fill(j[0], j[0] + 2 * block_size_, 0.0);
    for (int k = 0; k < 2; ++k) {
      const int joint = first_ + k;
      r[k] = joint < n ? w_[joint] * p[0][joint] : 0.0;
      if (j && j[0] && joint < n) j[0][k * block_size_ + joint] = w_[joint];
    }
    return true;
  }

 private:
  const Eigen::VectorXd& w_;  // 1/σ_j, updated between solves (CeresSolves::Run)
  int block_size_, first_;
};

// Per frame, the observations in the problem (p.use) and with include[i] (all when null).
std::vector<std::vector<int>> CornersByFrame(const IdentifyProblem& p, const std::vector<bool>* include) {
  std::vector<std::vector<int>> by(p.data->num_frames());
  for (size_t i = 0; i < p.data->observations.size(); ++i)
    if (p.use[i] && (!include || (*include)[i])) by[p.data->observations[i].frame].push_back(static_cast<int>(i));
  return by;
}

// Per frame, whether it has any residual (used corners or extra terms).
std::vector<bool> FramesInProblem(const IdentifyProblem& p, const std::vector<std::vector<int>>& by_frame) {
  std::vector<bool> in(p.data->num_frames(), false);
  for (int f = 0; f < p.data->num_frames(); ++f) in[f] = !by_frame[f].empty();
  for (const IdentifyProblem::ResidualTerm& t : p.extra_terms) in[t.frame] = true;
  return in;
}

// Per view (frame, camera, target), the observations in the problem (p.use) and with include[i]
// (all when null), views in order of their first corner; `frame` of each view.
struct Views {
  std::vector<std::vector<int>> corners;
  std::vector<int> frame;
};
Views ViewsOf(const IdentifyProblem& p, const std::vector<int>& idx) {
  Views v;
  std::map<std::tuple<int, int, int>, int> index;
  for (int i : idx) {
    const CornerObservation& o = p.data->observations[i];
    auto [it, added] = index.emplace(std::make_tuple(o.frame, o.camera, o.target), static_cast<int>(v.corners.size()));
    if (added) v.corners.emplace_back(), v.frame.push_back(o.frame);
    v.corners[it->second].push_back(i);
  }
  return v;
}

// The views of a Ceres solve, kept at Ceres' current point: before every evaluation Ceres writes
// the point into x and dq and calls PrepareForEvaluation, which computes each view once (in
// parallel over views, each written by index, in a split that does not depend on the thread
// count); the corners'
// costs (MakeViewCornerCost) then read their view.
class ViewCache : public ceres::EvaluationCallback {
 public:
  ViewCache(const IdentifyProblem& p, double* x, std::vector<Eigen::VectorXd>* dq, int threads) : threads_(threads) {
    std::vector<int> all;
    for (size_t i = 0; i < p.corners.size(); ++i)
      if (p.use[i]) all.push_back(static_cast<int>(i));
    const Views v = ViewsOf(p, all);
    views_.reserve(v.corners.size());
    view_of_.assign(p.corners.size(), -1);
    for (size_t k = 0; k < v.corners.size(); ++k) {
      const int i = v.corners[k].front();
      const int f = v.frame[k];
      views_.emplace_back(*p.data->head);
      const std::vector<double*> b = Pointers(CornerBlockRefs(p, i), x, (*dq)[f].size() ? (*dq)[f].data() : nullptr);
      blocks_.emplace_back(b.begin(), b.end());
      data_.push_back(&p.corners[i]);
      for (int c : v.corners[k]) view_of_[c] = static_cast<int>(k);
    }
  }
  const CornerView* ViewOf(int observation) const { return &views_[view_of_[observation]]; }

  void PrepareForEvaluation(bool jacobians, bool new_point) override {
    if (!new_point && (!jacobians || with_jacobians_)) return;
    with_jacobians_ = jacobians;
    ParallelFor(views_.size(), threads_, 8, [&](size_t begin, size_t end, int) {
      for (size_t k = begin; k < end; ++k) ComputeCornerView(*data_[k], blocks_[k].data(), jacobians, &views_[k]);
    });
  }

 private:
  int threads_;
  bool with_jacobians_ = false;
  std::vector<CornerView> views_;
  std::vector<std::vector<const double*>> blocks_;
  std::vector<const CornerResidualData*> data_;
  std::vector<int> view_of_;
};

// The re-weighted Ceres solves of x and the frames' local vectors dq (in place) with the gauge
// held by `resolved` (and the reference, p.reference). The problem is built once; each Run
// re-weights it for the current variance components (the pixel σ in the loss, the joint σ in the
// priors) and solves from where the previous solve ended.
class CeresSolves {
 public:
  CeresSolves(const IdentifyProblem& p, const IdentifyOptions& options, const std::vector<int>& resolved,
              Eigen::VectorXd* xp, std::vector<Eigen::VectorXd>* dq);
  SolverSummary Run(const NoiseModel& noise);

 private:
  std::vector<std::array<double, kIntrinsicsSize>> fixed_;  // held intrinsics (Ceres' copies)
  std::unique_ptr<ViewCache> views_;                        // analytic corners: per-view evaluation
  std::unique_ptr<ceres::LossFunction> robust_;             // the loss in px (Huber, Cauchy or none)
  ceres::LossFunctionWrapper* loss_ = nullptr;              // ρ/σ², owned by the problem once used
  bool loss_used_ = false;
  Eigen::VectorXd prior_weight_;                            // 1/σ_j, read by the JointPriors
  std::unique_ptr<ceres::Problem> problem_;
  ceres::Solver::Options so_;
};

CeresSolves::CeresSolves(const IdentifyProblem& p, const IdentifyOptions& options, const std::vector<int>& resolved,
                         Eigen::VectorXd* xp, std::vector<Eigen::VectorXd>* dq) {
  const Head& head = *p.data->head;
  const IdentifyLayout& layout = p.layout;
  Eigen::VectorXd& x = *xp;
  fixed_ = p.fixed_intrinsics;
  std::vector<std::array<double, kIntrinsicsSize>>& fixed = fixed_;
  // The analytic corners are evaluated in views computed once per evaluation (ViewCache).
  ceres::Problem::Options po;
  if (options.jacobian == JacobianKind::kAnalytic) {
    views_ = std::make_unique<ViewCache>(p, x.data(), dq, options.num_threads);
    po.evaluation_callback = views_.get();
  }
  problem_ = std::make_unique<ceres::Problem>(po);
  ceres::Problem& problem = *problem_;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (int l = 0; l < head.num_links(); ++l) problem.AddParameterBlock(x.data() + layout.LinkOffset(l), 4);
  for (int c = 0; c < head.num_cameras(); ++c) problem.AddParameterBlock(x.data() + layout.MountOffset(c), 6);
  for (size_t t = 0; t < layout.target_block.size(); ++t)
    if (layout.target_block[t] >= 0) problem.AddParameterBlock(x.data() + layout.TargetOffset(static_cast<int>(t)), 6);
  for (size_t k = 0; k < layout.pose_blocks.size(); ++k)
    problem.AddParameterBlock(x.data() + layout.PoseBlockOffset(static_cast<int>(k)), 6);
  std::vector<double*> intr(head.num_cameras());
  std::map<const double*, double*> constant_copy;
  for (int c = 0; c < head.num_cameras(); ++c) {
    intr[c] = layout.intrinsics ? x.data() + layout.IntrinsicsOffset(c) : fixed[c].data();
    constant_copy[p.fixed_intrinsics[c].data()] = fixed[c].data();
    problem.AddParameterBlock(intr[c], kIntrinsicsSize);
    if (!layout.intrinsics) problem.SetParameterBlockConstant(intr[c]);
  }
  if (options.loss == LossKind::kHuber) robust_ = std::make_unique<ceres::HuberLoss>(options.loss_scale);
  if (options.loss == LossKind::kCauchy) robust_ = std::make_unique<ceres::CauchyLoss>(options.loss_scale);
  // Whitening by the pixel σ: ρ(|r|²)/σ², the robust threshold staying in px (set by Run).
  loss_ = new ceres::LossFunctionWrapper(new ceres::ScaledLoss(robust_.get(), 1.0, ceres::DO_NOT_TAKE_OWNERSHIP),
                                         ceres::TAKE_OWNERSHIP);
  prior_weight_ = Eigen::VectorXd::Ones(head.num_joints());
  const std::vector<std::vector<int>> by_frame = CornersByFrame(p, nullptr);
  const std::vector<bool> in_problem = FramesInProblem(p, by_frame);
  std::vector<std::vector<const IdentifyProblem::ResidualTerm*>> extra(p.data->num_frames());
  for (const IdentifyProblem::ResidualTerm& t : p.extra_terms) extra[t.frame].push_back(&t);
  auto remap = [&](std::vector<double*>* blocks) {
    for (double*& b : *blocks) {
      auto it = constant_copy.find(b);
      if (it != constant_copy.end()) b = it->second;
    }
  };
  for (int f = 0; f < p.data->num_frames(); ++f) {
    if (!in_problem[f]) continue;
    const int local_size = p.LocalSize(f);
    double* q = local_size > 0 ? (*dq)[f].data() : nullptr;
    if (q) {
      problem.AddParameterBlock(q, local_size);
      ordering->AddElementToGroup(q, 0);
    }
    for (int j = 0; j < head.num_joints(); j += 2)
      problem.AddResidualBlock(new JointPrior(&prior_weight_, local_size, j), nullptr, q);
    std::vector<double*> blocks;
    for (int i : by_frame[f]) {
      ceres::CostFunction* cost =
          CeresCost(views_ ? MakeViewCornerCost(views_->ViewOf(i), &p.corners[i]) : MakeCornerCost(options.jacobian, p.corners[i]),
                    CornerBlockRefs(p, i), local_size, x.data(), q, &blocks);
      remap(&blocks);
      problem.AddResidualBlock(cost, loss_, blocks);
      loss_used_ = true;
    }
    for (const IdentifyProblem::ResidualTerm* t : extra[f]) {
      ceres::CostFunction* cost = CeresCost(std::make_unique<TermCost>(*t), t->blocks, local_size, x.data(), q, &blocks);
      remap(&blocks);
      problem.AddResidualBlock(cost, nullptr, blocks);
    }
  }
  if (!loss_used_) delete loss_, loss_ = nullptr;  // Ceres owns it only once a residual uses it
  for (int l = 0; l < head.num_links(); ++l) ordering->AddElementToGroup(x.data() + layout.LinkOffset(l), 1);
  for (int c = 0; c < head.num_cameras(); ++c) ordering->AddElementToGroup(x.data() + layout.MountOffset(c), 1);
  for (size_t t = 0; t < layout.target_block.size(); ++t)
    if (layout.target_block[t] >= 0) ordering->AddElementToGroup(x.data() + layout.TargetOffset(static_cast<int>(t)), 1);
  for (int c = 0; c < head.num_cameras(); ++c) ordering->AddElementToGroup(intr[c], 1);
  for (size_t k = 0; k < layout.pose_blocks.size(); ++k)
    ordering->AddElementToGroup(x.data() + layout.PoseBlockOffset(static_cast<int>(k)), 1);
  // The gauge: one parameter per null direction held at its current value; the reference too.
  std::map<double*, std::vector<int>> held;
  std::map<double*, int> size_of;
  std::vector<int> hold = resolved;
  hold.insert(hold.end(), p.reference.begin(), p.reference.end());
  std::sort(hold.begin(), hold.end());
  hold.erase(std::unique(hold.begin(), hold.end()), hold.end());
  for (int i : hold) {
    double* b = x.data() + layout.BlockStart(i);
    held[b].push_back(static_cast<int>(x.data() + i - b));
    size_of[b] = layout.BlockSize(i);
  }
  for (const auto& [b, idx] : held) {
    if (static_cast<int>(idx.size()) == size_of[b]) problem.SetParameterBlockConstant(b);
    else problem.SetManifold(b, new ceres::SubsetManifold(size_of[b], idx));
  }
  const bool schur = ordering->NumGroups() == 2;
  so_.linear_solver_type = schur ? ceres::DENSE_SCHUR : ceres::DENSE_QR;
  if (schur) so_.linear_solver_ordering = ordering;
  so_.max_num_iterations = options.max_iterations;
  // Ceres on one thread: on 9 888 two-row blocks its threaded evaluation and Schur elimination
  // cost more than they save (TRICLOPS, load 4.5: 359 ms on one thread, 498 ms on two). The views
  // (ViewCache) and the analysis's frames use options.num_threads.
  so_.num_threads = 1;
  so_.function_tolerance = 1e-12;
  so_.gradient_tolerance = 1e-12;
  so_.parameter_tolerance = 1e-12;
  so_.logging_type = ceres::SILENT;
}

SolverSummary CeresSolves::Run(const NoiseModel& noise) {
  if (loss_)
    loss_->Reset(new ceres::ScaledLoss(robust_.get(), 1.0 / (noise.pixel_sigma * noise.pixel_sigma),
                                       ceres::DO_NOT_TAKE_OWNERSHIP),
                 ceres::TAKE_OWNERSHIP);
  prior_weight_ = noise.joint_sigma.cwiseInverse();
  ceres::Solver::Summary summary;
  ceres::Solve(so_, problem_.get(), &summary);
  SolverSummary out;
  out.iterations = summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  out.termination = summary.message;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.usable = summary.IsSolutionUsable();
  out.solves = 1;
  return out;
}

// Joint-noise start value for variance-component estimation: 0.01° or 0.01 mm.
Eigen::VectorXd DefaultJointSigma(const Head& head) {
  Eigen::VectorXd s(head.num_joints());
  for (int j = 0; j < head.num_joints(); ++j)
    s[j] = head.joints()[j].type == JointType::kRevolute ? DegToRad(0.01) : 0.01;
  return s;
}

}  // namespace

Eigen::VectorXd GaugeBound(const IdentifyLayout& layout) {
  Eigen::VectorXd b(layout.size());
  for (int i = 0; i < layout.size(); ++i) {
    const int k = i - layout.BlockStart(i);
    switch (layout.KindOf(i)) {
      case IdentifyLayout::Kind::kLinkError: b[i] = DhIsAngular(i % 4) ? DegToRad(5) : 10; break;
      case IdentifyLayout::Kind::kMount: b[i] = k < 3 ? 20 : DegToRad(10); break;
      case IdentifyLayout::Kind::kTarget: b[i] = k < 3 ? 200 : DegToRad(20); break;
      case IdentifyLayout::Kind::kIntrinsics: b[i] = k < 4 ? 100 : 1; break;
      case IdentifyLayout::Kind::kDevice: b[i] = k < 3 ? 200 : DegToRad(20); break;
      case IdentifyLayout::Kind::kTool: b[i] = k < 3 ? 20 : DegToRad(10); break;
    }
  }
  return b;
}

namespace {

// The frame of a pose measurement: the data's frame with its id. Throws IdentifyError where none
// is, or where the frame's readings differ from the measurement's.
int PoseFrame(const CaptureData& data, const std::map<std::string, int>& by_id, const PoseMeasurement& m) {
  const Head& head = *data.head;
  const std::string where = m.file + ":" + std::to_string(m.line) + ": pose measurement '" + m.id + "'";
  auto it = by_id.find(m.id);
  if (it == by_id.end())
    throw IdentifyError(where + ": the capture has no frame with this id (AddPoseFrames appends the pose-only frames)");
  const Eigen::VectorXd& q = data.frame_joints[it->second];
  if (q.size() != m.joints.size())
    throw IdentifyError(where + ": " + std::to_string(m.joints.size()) + " joint readings, the frame has " +
                        std::to_string(q.size()));
  for (int j = 0; j < q.size(); ++j) {
    if (std::abs(q[j] - m.joints[j]) <= kPoseFrameJointTolerance) continue;
    const bool rev = head.joints()[j].type == JointType::kRevolute;
    char buf[200];
    std::snprintf(buf, sizeof buf, ": joint '%s' reads %.6f %s here and %.6f %s in the capture's frame of the same id",
                  head.joints()[j].name.c_str(), rev ? RadToDeg(m.joints[j]) : m.joints[j], rev ? "deg" : "mm",
                  rev ? RadToDeg(q[j]) : q[j], rev ? "deg" : "mm");
    throw IdentifyError(where + buf + " (a frame's pose and its images share one joint reading; a different reading is "
                                      "another frame and needs another id)");
  }
  return it->second;
}

std::map<std::string, int> FramesById(const CaptureData& data) {
  std::map<std::string, int> by_id;
  for (int f = 0; f < data.num_frames(); ++f) by_id.emplace(data.FrameName(f), f);
  return by_id;
}

IdentifyProblem BuildProblem(const CaptureData& data, const IdentifyOptions& options, const PoseMeasurementSet* poses) {
  std::string why;
  if (!options.IsValid(&why)) throw IdentifyError("identify options: " + why);
  CheckData(data, options);
  const Head& head = *data.head;
  const std::vector<TargetMount> targets = data.Targets();
  std::vector<std::string> warnings;
  const int m = static_cast<int>(data.observations.size());
  // Frames with a pose measurement, and the unknowns the pose blocks add.
  std::vector<bool> posed(data.num_frames(), false);
  int pose_rows = 0, pose_unknowns = 0;
  if (poses) {
    const std::map<std::string, int> by_id = FramesById(data);
    for (const PoseMeasurement& pm : poses->measurements) posed[PoseFrame(data, by_id, pm)] = true;
    pose_rows = kPoseResiduals * poses->num_measurements();
    for (const std::vector<PoseFrameMount>* v : {&poses->devices, &poses->tools})
      for (const PoseFrameMount& d : *v) pose_unknowns += d.known ? 0 : 6;
    if (poses->num_measurements() == 0) throw IdentifyError(poses->path + ": no pose measurements");
  }
  const bool pose_only = poses && m == 0;
  if (pose_only && options.estimate_intrinsics)
    throw IdentifyError("intrinsics cannot be estimated from pose measurements alone (the capture has no corners)");
  // Unknowns: without corners only the link errors and the pose blocks (the rest is held).
  const int n = (pose_only ? head.num_errors() : IdentifyLayout(head, targets, options.estimate_intrinsics).size()) +
                pose_unknowns;
  // Coverage: every camera must see a target somewhere; report views with no tag (not in
  // frames that have a pose measurement and no corner: those were taken for the poses).
  std::vector<std::vector<int>> per_view(data.num_frames(), std::vector<int>(head.num_cameras(), 0));
  std::vector<int> per_frame(data.num_frames(), 0);
  for (const CornerObservation& o : data.observations) ++per_view[o.frame][o.camera], ++per_frame[o.frame];
  std::vector<int> per_camera(head.num_cameras(), 0);
  for (int f = 0; f < data.num_frames(); ++f)
    for (int c = 0; c < head.num_cameras(); ++c) {
      per_camera[c] += per_view[f][c];
      if (per_view[f][c] == 0 && !(posed[f] && per_frame[f] == 0))
        warnings.push_back("frame " + data.FrameName(f) + ": camera '" + head.cameras()[c].name + "' sees no tag");
    }
  if (!pose_only)
    for (int c = 0; c < head.num_cameras(); ++c)
      if (per_camera[c] == 0)
        throw IdentifyError("camera '" + head.cameras()[c].name + "' sees no tag in any frame: mount[" +
                            head.cameras()[c].name + "] cannot be determined");
  if (2 * m + pose_rows < n)
    throw IdentifyError(std::to_string(m) + " corners" +
                        (poses ? " and " + std::to_string(pose_rows / kPoseResiduals) + " pose measurements" : "") +
                        " (" + std::to_string(2 * m + pose_rows) + " residuals) cannot determine " + std::to_string(n) +
                        " unknowns; add frames");
  // Start: nominal head, nominal mounts, the targets from solvePnP (nothing to start from, and
  // nothing that needs a start, without corners).
  TargetStarts starts;
  if (pose_only) {
    starts.pose.assign(targets.size(), Eigen::Isometry3d::Identity());
    starts.free.resize(targets.size());
  } else {
    starts = StartTargetPoses(data, targets);
  }
  IdentifyProblem p = BuildIdentifyProblemAt(data, options, starts);
  if (pose_only) {
    // The cameras and targets are not observed: held, their columns out of the information.
    p.reference.clear();
    for (int k = p.layout.MountOffset(0); k < p.layout.IntrinsicsOffset(0); ++k) p.reference.push_back(k);
    if (!p.reference.empty())
      p.reference_note = "pose measurements only (no corners): the camera mounts and target poses take no part and are "
                         "held at their nominal values (not identified)";
  }
  if (poses) AddPoseMeasurements(*poses, &p);
  warnings.insert(warnings.end(), p.skipped.begin(), p.skipped.end());
  p.warnings = std::move(warnings);
  return p;
}

}  // namespace

IdentifyProblem BuildIdentifyProblem(const CaptureData& data, const IdentifyOptions& options) {
  return BuildProblem(data, options, nullptr);
}

IdentifyProblem BuildIdentifyProblem(const CaptureData& data, const IdentifyOptions& options,
                                     const PoseMeasurementSet& poses) {
  return BuildProblem(data, options, &poses);
}

std::vector<int> AddPoseFrames(const PoseMeasurementSet& poses, CaptureData* data) {
  if (!data->head) throw IdentifyError("no head given");
  for (int f = static_cast<int>(data->frame_ids.size()); f < data->num_frames(); ++f)
    data->frame_ids.push_back(data->FrameName(f));
  std::map<std::string, int> by_id = FramesById(*data);
  std::vector<int> frame;
  for (const PoseMeasurement& m : poses.measurements) {
    if (!by_id.count(m.id)) {
      by_id[m.id] = data->num_frames();
      data->frame_joints.push_back(m.joints);
      data->frame_ids.push_back(m.id);
    }
    frame.push_back(PoseFrame(*data, by_id, m));
  }
  return frame;
}

void AddPoseMeasurements(const PoseMeasurementSet& set, IdentifyProblem* p) {
  const CaptureData& data = *p->data;
  const Head& head = *data.head;
  IdentifyProblem::PoseObservations& po = p->poses;
  if (!po.residuals.empty()) throw IdentifyError(set.path + ": the problem has pose measurements already");
  const std::map<std::string, int> by_id = FramesById(data);
  std::vector<int> frames;
  for (const PoseMeasurement& m : set.measurements) frames.push_back(PoseFrame(data, by_id, m));
  po.devices = set.devices;
  po.tools = set.tools;
  po.start = StartPoses(head, set);
  for (const PoseFrameMount& d : set.devices)
    po.device_block.push_back(d.known ? -1 : p->layout.AddPoseBlock(IdentifyLayout::Kind::kDevice, d.name, d.link));
  for (const PoseFrameMount& t : set.tools)
    po.tool_block.push_back(t.known ? -1 : p->layout.AddPoseBlock(IdentifyLayout::Kind::kTool, t.name, t.link));
  const int old = static_cast<int>(p->start.size());
  p->start.conservativeResize(p->layout.size());
  p->start.tail(p->layout.size() - old).setZero();
  const int nq = head.num_joints();
  for (int i = 0; i < set.num_measurements(); ++i) {
    const PoseMeasurement& m = set.measurements[i];
    const PoseResidualData d = PoseResidualFor(head, set, po.start, i);
    IdentifyProblem::ResidualTerm t;
    t.frame = frames[i];
    t.rows = kPoseResiduals;
    t.name = m.file + ":" + std::to_string(m.line) + ": pose measurement '" + m.id + "'";
    const std::vector<int> links = PoseCostLinks(head, d.device_link, d.tool_link);
    for (int l : links) t.blocks.push_back({BlockRef::Where::kGlobal, p->layout.LinkOffset(l), 4, nullptr});
    const int device = po.device_block[m.device], tool = po.tool_block[m.tool];
    if (device >= 0) t.blocks.push_back({BlockRef::Where::kGlobal, device, 6, nullptr});
    if (tool >= 0) t.blocks.push_back({BlockRef::Where::kGlobal, tool, 6, nullptr});
    t.blocks.push_back({BlockRef::Where::kLocal, 0, nq, nullptr});
    // A known device or tool has no block: its correction is held at 0 inside the term.
    const int nl = static_cast<int>(links.size());
    const bool has_device = device >= 0, has_tool = tool >= 0;
    t.evaluate = [d, nl, has_device, has_tool](double const* const* params, double* r, double** jac) {
      static const double kZero[6] = {0, 0, 0, 0, 0, 0};
      std::vector<const double*> full;
      std::vector<double*> fj;
      int k = 0;
      auto take = [&](bool present) {
        full.push_back(present ? params[k] : kZero);
        fj.push_back(present && jac ? jac[k] : nullptr);
        k += present;
      };
      for (int l = 0; l < nl; ++l) take(true);
      take(has_device);
      take(has_tool);
      take(true);
      EvaluatePoseAnalytic(d, full.data(), r, jac ? fj.data() : nullptr);
      for (int row = 0; row < kPoseResiduals; ++row)
        if (!std::isfinite(r[row])) return false;
      return true;
    };
    po.term.push_back(static_cast<int>(p->extra_terms.size()));
    p->extra_terms.push_back(std::move(t));
    po.residuals.push_back(d);
    po.device.push_back(m.device);
    po.frame.push_back(frames[i]);
  }
}

std::vector<Vector6d> EvaluatePoses(const IdentifyProblem& p, const Eigen::VectorXd& x0,
                                    const std::vector<Eigen::VectorXd>& dq0) {
  Eigen::VectorXd x = x0;
  std::vector<Eigen::VectorXd> dq = dq0;
  const IdentifyProblem::PoseObservations& po = p.poses;
  std::vector<Vector6d> out;
  for (size_t i = 0; i < po.residuals.size(); ++i) {
    const IdentifyProblem::ResidualTerm& t = p.extra_terms[po.term[i]];
    const std::vector<double*> blocks = Pointers(t.blocks, x.data(), dq[t.frame].data());
    std::vector<const double*> cb(blocks.begin(), blocks.end());
    Vector6d r;
    if (!t.evaluate(cb.data(), r.data(), nullptr)) r.setConstant(NAN);
    r.head<3>() *= po.residuals[i].sigma_position;
    r.tail<3>() *= po.residuals[i].sigma_angle;
    out.push_back(r);
  }
  return out;
}

IdentifyProblem BuildIdentifyProblemAt(const CaptureData& data, const IdentifyOptions& options,
                                       const Eigen::Isometry3d& start_base_from_target) {
  const std::vector<TargetMount> targets = data.Targets();
  if (targets.size() != 1 || targets[0].placement != TargetPlacement::kStatic)
    throw IdentifyError("a start pose for one static target was given, the capture has " +
                        std::to_string(targets.size()) + " target(s) (first: " +
                        TargetPlacementName(targets[0].placement) + ")");
  TargetStarts starts;
  starts.pose = {start_base_from_target};
  starts.free.resize(1);
  return BuildIdentifyProblemAt(data, options, starts);
}

IdentifyProblem BuildIdentifyProblemAt(const CaptureData& data, const IdentifyOptions& options,
                                       const TargetStarts& starts) {
  const Head& head = *data.head;
  IdentifyProblem p;
  p.data = &data;
  p.targets = data.Targets();
  const int nt = static_cast<int>(p.targets.size());
  if (static_cast<int>(starts.pose.size()) != nt || static_cast<int>(starts.free.size()) != nt)
    throw IdentifyError("target starts: " + std::to_string(starts.pose.size()) + " given for " + std::to_string(nt) +
                        " target(s)");
  p.layout = IdentifyLayout(head, p.targets, options.estimate_intrinsics);
  p.target_starts = starts;
  const int n = p.layout.size();
  const int m = static_cast<int>(data.observations.size());
  if (p.targets[0].placement == TargetPlacement::kStatic) p.start_base_from_target = starts.pose[0];
  p.start = Eigen::VectorXd::Zero(n);
  p.fixed_intrinsics.resize(head.num_cameras());
  for (int c = 0; c < head.num_cameras(); ++c) {
    p.fixed_intrinsics[c] = data.intrinsics[c].ToArray();
    if (p.layout.intrinsics)
      for (int k = 0; k < kIntrinsicsSize; ++k) p.start[p.layout.IntrinsicsOffset(c) + k] = p.fixed_intrinsics[c][k];
  }
  p.corners.resize(m);
  p.use.assign(m, true);
  p.frame_free.assign(data.num_frames(), {});
  std::map<std::pair<int, int>, int> dropped;  // (frame, free target) → corners left out
  for (int i = 0; i < m; ++i) {
    const CornerObservation& o = data.observations[i];
    const TargetMount& t = p.targets[o.target];
    CornerResidualData& c = p.corners[i];
    c.head = &head;
    c.camera = o.camera;
    c.joints = data.frame_joints[o.frame];
    c.pixel = o.pixel;
    switch (t.placement) {
      case TargetPlacement::kStatic: c.start_base_point = starts.pose[o.target] * o.target_point; break;
      case TargetPlacement::kOnLink:
        c.target_link = t.link;
        c.link_from_target = starts.pose[o.target];
        c.start_base_point = o.target_point;
        break;
      case TargetPlacement::kFree: {
        auto it = starts.free[o.target].find(o.frame);
        if (it == starts.free[o.target].end()) {
          p.use[i] = false;
          ++dropped[{o.frame, o.target}];
        } else {
          c.start_base_point = it->second * o.target_point;
          std::vector<int>& ff = p.frame_free[o.frame];
          if (std::find(ff.begin(), ff.end(), o.target) == ff.end()) ff.push_back(o.target);
        }
        break;
      }
    }
  }
  for (std::vector<int>& ff : p.frame_free) std::sort(ff.begin(), ff.end());
  for (const auto& [key, count] : dropped)
    p.skipped.push_back("frame " + data.FrameName(key.first) + ": target '" + p.targets[key.second].name +
                        "' moves between frames and no camera sees 4 of its corners there: its " + std::to_string(count) +
                        " corner(s) are left out");
  // Nothing but the cameras defines the world when every camera is on the base and every target
  // moves: the first camera's pose is the reference.
  bool all_static = true, all_free = true;
  for (const Camera& c : head.cameras()) all_static &= c.link < 0;
  for (const TargetMount& t : p.targets) all_free &= t.placement == TargetPlacement::kFree;
  if (all_static && all_free) {
    for (int k = 0; k < 6; ++k) p.reference.push_back(p.layout.MountOffset(0) + k);
    p.reference_note = "mount[" + head.cameras()[0].name + "] is the reference: every camera is static and every target "
                       "moves, so camera '" + head.cameras()[0].name + "' defines the world frame (held at its nominal pose)";
  }
  return p;
}

namespace {

// Which parameters are the reference (their columns are left out of the information).
std::vector<bool> ReferenceMask(const IdentifyProblem& p) {
  std::vector<bool> is_reference(p.layout.size(), false);
  for (int i : p.reference) is_reference[i] = true;
  return is_reference;
}

// Buffers of AddTermRows, reused from one residual to the next.
struct TermScratch {
  std::vector<std::vector<double>> jac;
  std::vector<double*> jp;
  std::vector<const double*> cb;
  Eigen::VectorXd res;
};

// One residual's rows and Jacobian, divided by sigma (whitening), scattered into the frame's [local | global] matrix
// (columns of reference parameters, is_reference, left at 0). False when it cannot be evaluated.
bool AddTermRows(const std::vector<bool>& is_reference, const std::vector<BlockRef>& refs, int rows, double sigma,
                 const std::function<bool(double const* const*, double*, double**)>& evaluate, double* x, double* local,
                 int local_size, Eigen::MatrixXd* mtx, int row, double* square, Eigen::VectorXd* residual = nullptr,
                 TermScratch* scratch = nullptr) {
  TermScratch own;
  TermScratch& t = scratch ? *scratch : own;
  const int nb = static_cast<int>(refs.size());
  t.jac.resize(nb);
  t.jp.assign(nb, nullptr);
  for (int b = 0; b < nb; ++b)
    if (refs[b].where != BlockRef::Where::kConstant && refs[b].size > 0)
      t.jac[b].resize(rows * refs[b].size), t.jp[b] = t.jac[b].data();
  t.cb.clear();
  for (const BlockRef& r : refs) {
    switch (r.where) {
      case BlockRef::Where::kGlobal: t.cb.push_back(x + r.offset); break;
      case BlockRef::Where::kLocal: t.cb.push_back(local ? local + r.offset : nullptr); break;
      case BlockRef::Where::kConstant: t.cb.push_back(r.constant); break;
    }
  }
  t.res.resize(rows);
  if (!evaluate(t.cb.data(), t.res.data(), t.jp.data())) return false;
  *square += t.res.squaredNorm();
  if (residual) *residual = t.res;
  for (int rr = 0; rr < rows; ++rr)
    for (int b = 0; b < nb; ++b) {
      if (!t.jp[b]) continue;
      const BlockRef& r = refs[b];
      for (int k = 0; k < r.size; ++k) {
        if (r.where == BlockRef::Where::kGlobal && is_reference[r.offset + k]) continue;
        const int col = r.where == BlockRef::Where::kLocal ? r.offset + k : local_size + r.offset + k;
        (*mtx)(row + rr, col) += t.jac[b][rr * r.size + k] / sigma;
      }
    }
  return true;
}

// The views of corners idx (all of frame f) at x and the frame's local vector: one CornerView
// per (camera, target), and per corner of idx its view's index.
struct FrameViews {
  std::vector<CornerView> views;
  std::vector<std::vector<BlockRef>> refs;  // per view: its corners' blocks (CornerBlockRefs)
  std::vector<int> view_of;                 // per entry of idx
};
void ComputeFrameViews(const IdentifyProblem& p, const std::vector<int>& idx, double* x, double* local, bool jacobians,
                       FrameViews* out) {
  const Views v = ViewsOf(p, idx);
  out->views.clear();
  out->views.reserve(v.corners.size());
  out->refs.clear();
  std::map<int, int> of;  // observation → view
  for (size_t k = 0; k < v.corners.size(); ++k) {
    const int i = v.corners[k].front();
    out->refs.push_back(CornerBlockRefs(p, i));
    const std::vector<double*> b = Pointers(out->refs.back(), x, local);
    const std::vector<const double*> cb(b.begin(), b.end());
    out->views.emplace_back(*p.data->head);
    ComputeCornerView(p.corners[i], cb.data(), jacobians, &out->views.back());
    for (int c : v.corners[k]) of[c] = static_cast<int>(k);
  }
  out->view_of.clear();
  for (int i : idx) out->view_of.push_back(of.at(i));
}

}  // namespace

CornerResiduals EvaluateCorners(const IdentifyProblem& p, const Eigen::VectorXd& x0, const std::vector<Eigen::VectorXd>& dq0) {
  Eigen::VectorXd x = x0;
  std::vector<Eigen::VectorXd> dq = dq0;
  CornerResiduals e;
  const int m = static_cast<int>(p.corners.size());
  e.residuals.assign(m, Eigen::Vector2d::Zero());
  e.ok.assign(m, false);
  // Frame by frame, each view computed once (no Jacobian blocks).
  const std::vector<std::vector<int>> by_frame = CornersByFrame(p, nullptr);
  FrameViews views;
  for (int f = 0; f < p.data->num_frames(); ++f) {
    const std::vector<int>& idx = by_frame[f];
    if (idx.empty()) continue;
    double* local = dq[f].size() ? dq[f].data() : nullptr;
    ComputeFrameViews(p, idx, x.data(), local, false, &views);
    for (size_t k = 0; k < idx.size(); ++k) {
      const int i = idx[k];
      const std::vector<BlockRef>& refs = views.refs[views.view_of[k]];
      const BlockRef& intr = refs[refs.size() - 2];
      const double* intrinsics = intr.where == BlockRef::Where::kConstant ? intr.constant : x.data() + intr.offset;
      e.ok[i] = EvaluateCornerInView(views.views[views.view_of[k]], p.corners[i], intrinsics, e.residuals[i].data(), nullptr);
    }
  }
  return e;
}

FrameInformation ComputeFrameInformation(const IdentifyProblem& p, int f, const std::vector<int>& idx,
                                         const Eigen::VectorXd& x0, const Eigen::VectorXd& dq0, double pixel_sigma,
                                         const Eigen::VectorXd& joint_sigma) {
  const Head& head = *p.data->head;
  const int n = p.layout.size(), nq = head.num_joints(), nl = p.LocalSize(f);
  if (dq0.size() != nl)
    throw IdentifyError("frame " + p.data->FrameName(f) + ": a local vector of " + std::to_string(dq0.size()) +
                        " values, the frame has " + std::to_string(nl) + " (joint offsets, free-target poses)");
  Eigen::VectorXd x = x0, dq = dq0;
  FrameInformation out;
  // [J_l | J_g] of the frame's corners (whitened) and extra terms over the prior rows [I/σ | 0],
  // QR'd with the local columns ([δq; free poses]) first; the rows below the first nl of R are
  // the frame's contribution to the reduced (Schur-complement) system in square-root form, R_ll
  // and R_lg what VCE needs.
  std::vector<const IdentifyProblem::ResidualTerm*> extra;
  for (const IdentifyProblem::ResidualTerm& t : p.extra_terms)
    if (t.frame == f) extra.push_back(&t), out.extra_rows += t.rows;
  const int rows = 2 * static_cast<int>(idx.size()) + out.extra_rows + nq;
  Eigen::MatrixXd mtx = Eigen::MatrixXd::Zero(rows, nl + n);
  int r = 0;
  const std::vector<bool> is_reference = ReferenceMask(p);
  FrameViews views;
  ComputeFrameViews(p, idx, x.data(), dq.data(), true, &views);
  TermScratch scratch;
  for (size_t k = 0; k < idx.size(); ++k) {
    const int i = idx[k];
    const CornerResidualData& cd = p.corners[i];
    const CornerView& view = views.views[views.view_of[k]];
    const std::vector<BlockRef>& refs = views.refs[views.view_of[k]];
    const int intrinsics = static_cast<int>(refs.size()) - 2;
    auto evaluate = [&cd, &view, intrinsics](double const* const* params, double* res, double** jac) {
      return EvaluateCornerInView(view, cd, params[intrinsics], res, jac);
    };
    if (!AddTermRows(is_reference, refs, 2, pixel_sigma, evaluate, x.data(), dq.data(), nl, &mtx, r,
                     &out.pixel_square, nullptr, &scratch))
      throw IdentifyError("observation " + std::to_string(i) + " (frame " + p.data->FrameName(f) +
                          "): the corner is behind the camera");
    r += 2;
  }
  for (const IdentifyProblem::ResidualTerm* t : extra) {
    if (!AddTermRows(is_reference, t->blocks, t->rows, 1.0, t->evaluate, x.data(), dq.data(), nl, &mtx, r, &out.extra_square))
      throw IdentifyError(t->name + " (frame " + p.data->FrameName(f) + "): cannot be evaluated");
    r += t->rows;
  }
  for (int j = 0; j < nq; ++j) mtx(r + j, j) = 1.0 / joint_sigma[j];
  out.pixel_rows = 2 * static_cast<int>(idx.size());
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(mtx);
  const int top = std::min(rows, nl + n);
  Eigen::MatrixXd rf = Eigen::MatrixXd::Zero(nl + n, nl + n);
  rf.topRows(top) = qr.matrixQR().topRows(top).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd rll = rf.topLeftCorner(nl, nl);
  out.a = rll.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nl, nl));
  out.x = out.a * rf.topRightCorner(nl, n);
  out.r = rf.bottomRightCorner(n, n);
  return out;
}

WhitenedInformation ComputeWhitenedInformation(const IdentifyProblem& p, const Eigen::VectorXd& x,
                                               const std::vector<Eigen::VectorXd>& dq, double pixel_sigma,
                                               const Eigen::VectorXd& joint_sigma, const std::vector<bool>* include,
                                               int threads) {
  const Head& head = *p.data->head;
  const int n = p.layout.size(), nq = head.num_joints();
  WhitenedInformation info;
  info.joint_square = Eigen::VectorXd::Zero(nq);
  JacobianAccumulator acc(n);
  const std::vector<std::vector<int>> by_frame = CornersByFrame(p, include);
  const std::vector<bool> in_problem = FramesInProblem(p, by_frame);
  // The frames' eliminations are independent: computed in parallel, each written by index, then
  // folded in frame order. The thread count changes only rounding (Eigen's kernels take other
  // paths on differently aligned buffers: 1e-10 relative on triclops-sim, IdentifyThreads.*).
  // A frame that fails (a corner behind its camera) fails the call with the first such frame's
  // error, whichever thread met it first.
  std::vector<FrameInformation> frames(p.data->num_frames());
  std::vector<std::exception_ptr> failed(frames.size());
  ParallelFor(frames.size(), threads, 1, [&](size_t begin, size_t end, int) {
    for (size_t f = begin; f < end; ++f) {
      if (!in_problem[f]) continue;
      try {
        frames[f] = ComputeFrameInformation(p, static_cast<int>(f), by_frame[f], x, dq[f], pixel_sigma, joint_sigma);
      } catch (...) {
        failed[f] = std::current_exception();
      }
    }
  });
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
  for (int f = 0; f < p.data->num_frames(); ++f) {
    if (!in_problem[f]) continue;
    FrameInformation& fi = frames[f];
    for (int j = 0; j < nq; ++j) info.joint_square[j] += dq[f][j] * dq[f][j];
    info.pixel_square += fi.pixel_square;
    info.pixel_rows += fi.pixel_rows;
    info.extra_rows += fi.extra_rows;
    info.extra_square += fi.extra_square;
    info.local_parameters += p.LocalSize(f) - nq;
    ++info.joint_rows_per_joint;
    info.frame_a.push_back(std::move(fi.a));
    info.frame_x.push_back(std::move(fi.x));
    for (int k = 0; k < n; ++k) acc.NewRow() = fi.r.row(k);
  }
  info.rows = info.pixel_rows + info.extra_rows + nq * info.joint_rows_per_joint;
  info.r_factor = acc.Finish();
  return info;
}

Eigen::MatrixXd ClusterRobustCovariance(const IdentifyProblem& p, const Eigen::VectorXd& x0,
                                        const std::vector<Eigen::VectorXd>& dq0, double pixel_sigma,
                                        const Eigen::VectorXd& joint_sigma, const std::vector<bool>* include,
                                        const Eigen::MatrixXd& covariance) {
  const int n = p.layout.size(), nq = p.data->head->num_joints();
  Eigen::VectorXd x = x0;
  std::vector<Eigen::VectorXd> dq = dq0;
  const std::vector<std::vector<int>> by_frame = CornersByFrame(p, include);
  const std::vector<bool> in_problem = FramesInProblem(p, by_frame);
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(n, n);
  int clusters = 0;
  for (int f = 0; f < p.data->num_frames(); ++f) {
    if (!in_problem[f]) continue;
    const int nl = p.LocalSize(f);
    // X = R_ll⁻¹·R_lg: a cluster's profiled Jacobian is J_g − J_l·X (the frame's local
    // parameters re-fitted to what the cluster moves).
    const Eigen::MatrixXd xf = ComputeFrameInformation(p, f, by_frame[f], x, dq[f], pixel_sigma, joint_sigma).x;
    std::map<std::tuple<int, int, int>, Eigen::VectorXd> score;  // (camera, target, feature) -> s_c
    const auto add = [&](const Eigen::MatrixXd& rows, const Eigen::VectorXd& r, Eigen::VectorXd* s) {
      const Eigen::MatrixXd j = rows.rightCols(n) - rows.leftCols(nl) * xf;
      if (s->size() == 0) *s = Eigen::VectorXd::Zero(n);
      *s += j.transpose() * r;
    };
    for (int i : by_frame[f]) {
      const CornerResidualData& cd = p.corners[i];
      auto evaluate = [&cd](double const* const* params, double* res, double** jac) {
        return EvaluateCornerAnalytic(cd, params, res, jac);
      };
      Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(2, nl + n);
      Eigen::VectorXd r;
      double square = 0;
      if (!AddTermRows(ReferenceMask(p), CornerBlockRefs(p, i), 2, pixel_sigma, evaluate, x.data(), dq[f].data(), nl, &rows, 0, &square, &r))
        throw IdentifyError("observation " + std::to_string(i) + " (frame " + p.data->FrameName(f) +
                            "): the corner is behind the camera");
      const CornerObservation& o = p.data->observations[i];
      add(rows, r / pixel_sigma, &score[{o.camera, o.target, o.tag_id}]);
    }
    std::vector<Eigen::VectorXd> own;  // clusters of their own: each extra term, the frame's joint priors
    for (const IdentifyProblem::ResidualTerm& t : p.extra_terms) {
      if (t.frame != f) continue;
      Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(t.rows, nl + n);
      Eigen::VectorXd r;
      double square = 0;
      if (!AddTermRows(ReferenceMask(p), t.blocks, t.rows, 1.0, t.evaluate, x.data(), dq[f].data(), nl, &rows, 0, &square, &r))
        throw IdentifyError(t.name + " (frame " + p.data->FrameName(f) + "): cannot be evaluated");
      own.emplace_back();
      add(rows, r, &own.back());
    }
    if (nq > 0) {
      Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(nq, nl + n);
      Eigen::VectorXd r(nq);
      for (int j = 0; j < nq; ++j) rows(j, j) = 1.0 / joint_sigma[j], r[j] = dq[f][j] / joint_sigma[j];
      own.emplace_back();
      add(rows, r, &own.back());
    }
    for (const auto& [key, s] : score) meat += s * s.transpose(), ++clusters;
    for (const Eigen::VectorXd& s : own) meat += s * s.transpose(), ++clusters;
  }
  if (clusters < 2) throw IdentifyError("a cluster-robust covariance needs at least 2 clusters");
  return covariance * (static_cast<double>(clusters) / (clusters - 1) * meat) * covariance;
}

double UpdateNoise(const WhitenedInformation& info, const Estimability& est, const IdentifyOptions& options,
                   NoiseModel* noise) {
  const int nq = static_cast<int>(noise->joint_sigma.size());
  // tr(N⁻¹ N_prior_j) = Σ_f [(A Aᵀ)_jj + (X Σ Xᵀ)_jj] / σ_j², N⁻¹'s δq_f block being
  // R_qq⁻¹R_qq⁻ᵀ + X Σ Xᵀ (X = R_qq⁻¹R_qg, Σ the reduced system's pseudo-inverse).
  Eigen::VectorXd trace = Eigen::VectorXd::Zero(nq), lambda_sq = Eigen::VectorXd::Zero(nq);  // Σ_f λ_f² (plausibility.h)
  for (size_t f = 0; f < info.frame_a.size(); ++f) {
    const Eigen::MatrixXd& a = info.frame_a[f];
    const Eigen::MatrixXd& xf = info.frame_x[f];
    const Eigen::MatrixXd xs = xf * est.covariance;
    for (int j = 0; j < nq; ++j) {
      const double t = a.row(j).squaredNorm() + xs.row(j).dot(xf.row(j));
      trace[j] += t;
      lambda_sq[j] += std::pow(1 - t / (noise->joint_sigma[j] * noise->joint_sigma[j]), 2);
    }
  }
  for (int j = 0; j < nq; ++j) trace[j] /= noise->joint_sigma[j] * noise->joint_sigma[j];
  const int frames = info.joint_rows_per_joint;
  noise->joint_redundancy = Eigen::VectorXd::Constant(nq, frames) - trace;
  // The total redundancy is rows − (frames·nq + rank); the priors take Σ_j (frames − trace_j).
  // Free-target poses take their own parameters; rows of extra terms (given σ) share the rest with
  // the corners in proportion to their rows.
  noise->pixel_redundancy = info.pixel_rows + info.extra_rows -
                            (frames * nq + info.local_parameters + est.rank - trace.sum());
  const double extra_redundancy =
      info.extra_rows > 0 ? noise->pixel_redundancy * info.extra_rows / (info.pixel_rows + info.extra_rows) : 0;
  if (info.extra_rows > 0)
    noise->pixel_redundancy *= static_cast<double>(info.pixel_rows) / (info.pixel_rows + info.extra_rows);
  double change = 0;
  noise->trusted = true;
  std::ostringstream note;
  // Extra terms (pose measurements) are whitened by their stated σ: their residuals must not
  // scatter more than it allows (calib/plausibility.h GivenSigmaLimit).
  if (info.extra_rows > 0 && info.extra_square > calib::GivenSigmaLimit(extra_redundancy)) {
    noise->trusted = false;
    note << "the pose measurements scatter about " << std::setprecision(2)
         << std::sqrt(info.extra_square / std::max(extra_redundancy, 1e-9)) << std::setprecision(6)
         << " times their stated sigma (sum of squared whitened residuals " << info.extra_square << " > "
         << calib::GivenSigmaLimit(extra_redundancy)
         << "): give each measurement's real sigma in the pose file; ";
  }
  if (info.pixel_rows == 0) {
    noise->pixel_redundancy = 0;  // no corners (pose measurements only): no pixel σ to estimate
  } else if (!(noise->pixel_redundancy >= options.min_redundancy)) {
    noise->trusted = false;
    note << "the corners have a redundancy of " << noise->pixel_redundancy << ": the pixel sigma cannot be estimated; ";
  } else {
    double s = std::sqrt(info.pixel_square / noise->pixel_redundancy);
    // The inliers are the corners with |r| <= loss_scale: a truncated sample (calib/plausibility.h).
    if (options.loss != LossKind::kNone) {
      const double untruncated = calib::UntruncatedPixelSigma(s, options.loss_scale);
      if (std::isnan(untruncated)) {
        noise->trusted = false;
        note << "the inlier residuals (" << s << " px per axis) are as large as the robust loss's scale ("
             << options.loss_scale << " px) allows: the pixel noise is not below it, raise --loss_scale; ";
      } else {
        s = untruncated;
      }
    }
    change = std::max(change, std::abs(s / noise->pixel_sigma - 1));
    noise->pixel_sigma = s;
  }
  noise->joint_sigma_estimated.assign(nq, options.joint_noise.size() == 0);
  for (int j = 0; j < nq; ++j) {
    const double red = noise->joint_redundancy[j];
    if (!noise->joint_sigma_estimated[j]) {
      // A given σ the joint offsets contradict (calib/plausibility.h): no PASS/FAIL on it.
      const double t = info.joint_square[j] / (noise->joint_sigma[j] * noise->joint_sigma[j]);
      if (t > calib::GivenJointNoiseLimit(red, lambda_sq[j])) {
        noise->trusted = false;
        note << "joint " << j << "'s readings scatter about " << std::setprecision(2) << std::sqrt(t / red)
             << std::setprecision(6) << " times the given --joint_noise (test statistic " << t << " > "
             << calib::GivenJointNoiseLimit(red, lambda_sq[j])
             << "): give its real reading sigma, or leave --joint_noise out to have it estimated; ";
      }
      continue;
    }
    // When the prior supplies most of the offsets' information (redundancy share below 15 %),
    // the reading noise is below what the data resolve: the estimate keeps shrinking towards 0
    // (the classic behaviour of variance components near 0), the covariance hardly changes, and
    // a larger true σ would have shown in the residuals. Its change then does not hold the loop.
    const bool unresolved = frames > 0 && red < 0.15 * frames;
    if (!unresolved && !(red >= options.min_redundancy)) {
      noise->trusted = false;
      note << "joint " << j << "'s reading sigma rests on a redundancy of " << red << " only (add frames or give --joint_noise); ";
      continue;
    }
    // Floor 1e-9 rad or mm: no detectable reading noise (keeps the prior weight finite).
    const double s = std::max(std::sqrt(info.joint_square[j] / std::max(red, 1e-3)), 1e-9);
    if (!unresolved) change = std::max(change, std::abs(s / noise->joint_sigma[j] - 1));
    noise->joint_sigma[j] = s;
  }
  noise->note = note.str();
  return change;
}

namespace {

// base_from_target through the nominal kinematics from cv::solvePnP in one view (its corners idx).
Eigen::Isometry3d ViewPose(const CaptureData& data, const std::vector<int>& idx, int frame, int camera) {
  const Head& head = *data.head;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (int i : idx) {
    const CornerObservation& o = data.observations[i];
    object.emplace_back(o.target_point.x(), o.target_point.y(), o.target_point.z());
    image.emplace_back(o.pixel.x(), o.pixel.y());
  }
  const CameraIntrinsics& c = data.intrinsics[camera];
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const std::vector<double> dist = {c.k1, c.k2, c.p1, c.p2, c.k3};
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(object, image, k, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
    throw IdentifyError("cv::solvePnP failed for frame " + data.FrameName(frame) + ", camera '" +
                        head.cameras()[camera].name + "'");
  Eigen::Isometry3d camera_from_target = Eigen::Isometry3d::Identity();
  camera_from_target.linear() = AngleAxisToMatrix(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]));
  camera_from_target.translation() = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  KinematicsData kin(head);
  ForwardKinematics(head, data.frame_joints[frame], nullptr, &kin);
  return BaseFromCamera(head, kin, camera) * camera_from_target;
}

// Views (frame, camera) → corners of one target.
std::map<std::pair<int, int>, std::vector<int>> TargetViews(const CaptureData& data, int target) {
  std::map<std::pair<int, int>, std::vector<int>> views;
  for (size_t i = 0; i < data.observations.size(); ++i)
    if (data.observations[i].target == target)
      views[{data.observations[i].frame, data.observations[i].camera}].push_back(static_cast<int>(i));
  return views;
}

}  // namespace

Eigen::Isometry3d StartTargetPose(const CaptureData& data) {
  const std::map<std::pair<int, int>, std::vector<int>> views = TargetViews(data, 0);
  const std::vector<int>* best = nullptr;
  std::pair<int, int> best_key;
  for (const auto& [key, idx] : views)
    if (!best || idx.size() > best->size()) best = &idx, best_key = key;
  if (!best || best->size() < 4) throw IdentifyError("no frame has 4 corners in one camera: the target's start pose cannot be found");
  return ViewPose(data, *best, best_key.first, best_key.second);
}

TargetStarts StartTargetPoses(const CaptureData& data, const std::vector<TargetMount>& targets) {
  const Head& head = *data.head;
  TargetStarts s;
  s.pose.assign(targets.size(), Eigen::Isometry3d::Identity());
  s.free.resize(targets.size());
  for (size_t t = 0; t < targets.size(); ++t) {
    const int ti = static_cast<int>(t);
    const std::map<std::pair<int, int>, std::vector<int>> views = TargetViews(data, ti);
    if (targets[t].placement == TargetPlacement::kFree) {
      std::map<int, std::pair<int, const std::vector<int>*>> best;  // frame → (camera, corners)
      for (const auto& [key, idx] : views) {
        auto it = best.find(key.first);
        if (idx.size() >= 4 && (it == best.end() || idx.size() > it->second.second->size())) best[key.first] = {key.second, &idx};
      }
      for (const auto& [frame, view] : best) s.free[t][frame] = ViewPose(data, *view.second, frame, view.first);
      continue;
    }
    const std::vector<int>* best = nullptr;
    std::pair<int, int> best_key;
    for (const auto& [key, idx] : views)
      if (!best || idx.size() > best->size()) best = &idx, best_key = key;
    if (!best || best->size() < 4)
      throw IdentifyError("target '" + targets[t].name + "': no frame has 4 of its corners in one camera: its start pose "
                          "cannot be found");
    const Eigen::Isometry3d base_from_target = ViewPose(data, *best, best_key.first, best_key.second);
    if (targets[t].placement == TargetPlacement::kStatic) {
      s.pose[t] = base_from_target;
    } else {  // on a link: the mount that puts it there at that frame's nominal joints
      KinematicsData kin(head);
      ForwardKinematics(head, data.frame_joints[best_key.first], nullptr, &kin);
      s.pose[t] = BaseFromLink(kin, targets[t].link).inverse() * base_from_target;
    }
  }
  return s;
}


namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Reprojection statistics: RMS before and after (all, per camera, per frame) and the corners the
// robust loss down-weights (|r| > loss_scale at the solution).
void Statistics(const IdentifyProblem& p, const IdentifyOptions& options, const CornerResiduals& before,
                const CornerResiduals& after, IdentificationResult* res, std::vector<bool>* inlier) {
  const CaptureData& data = *p.data;
  const Head& head = *data.head;
  const int m = static_cast<int>(p.corners.size());
  inlier->assign(m, true);
  res->down_weighted.clear();
  double sum_b = 0, sum_a = 0;
  std::vector<ReprojectionRms> cams(head.num_cameras()), frames(data.num_frames());
  for (int c = 0; c < head.num_cameras(); ++c) cams[c].name = head.cameras()[c].name;
  for (int f = 0; f < data.num_frames(); ++f) frames[f].name = data.FrameName(f);
  int used = 0;
  for (int i = 0; i < m; ++i) {
    if (!p.use[i]) {
      (*inlier)[i] = false;  // not in the problem (listed in res->skipped)
      continue;
    }
    ++used;
    const CornerObservation& o = data.observations[i];
    const double rb = before.ok[i] ? before.residuals[i].squaredNorm() : NAN;
    const double ra = after.ok[i] ? after.residuals[i].squaredNorm() : NAN;
    sum_b += rb, sum_a += ra;
    for (ReprojectionRms* r : {&cams[o.camera], &frames[o.frame]}) r->corners++, r->before += rb, r->after += ra;
    if (!after.ok[i] || (options.loss != LossKind::kNone && !(std::sqrt(ra) <= options.loss_scale))) {
      (*inlier)[i] = false;
      res->down_weighted.push_back({i, o.frame, o.camera, o.tag_id, o.corner, std::sqrt(ra)});
    }
  }
  for (std::vector<ReprojectionRms>* v : {&cams, &frames})
    for (ReprojectionRms& r : *v)
      if (r.corners > 0) r.before = std::sqrt(r.before / (2 * r.corners)), r.after = std::sqrt(r.after / (2 * r.corners));
  res->rms_per_camera = cams;
  res->rms_per_frame = frames;
  res->rms_before = used ? std::sqrt(sum_b / (2.0 * used)) : 0.0;
  res->rms_after = used ? std::sqrt(sum_a / (2.0 * used)) : 0.0;
}

// What each non-link block is to a reader: "the pose of static camera 'cam' (mount[cam])".
std::string BlockDescription(const Head& head, const std::vector<TargetMount>& targets, const IdentifyLayout& layout,
                             int i) {
  switch (layout.KindOf(i)) {
    case IdentifyLayout::Kind::kMount: {
      const Camera& c = head.cameras()[(i - layout.MountOffset(0)) / 6];
      return c.link < 0 ? "the pose of static camera '" + c.name + "' (mount[" + c.name + "])"
                        : "the mount of camera '" + c.name + "' on link '" + head.links()[c.link].name + "' (mount[" +
                              c.name + "])";
    }
    case IdentifyLayout::Kind::kTarget: {
      const TargetMount& t = targets[layout.TargetOf(i)];
      const std::string label = layout.labels[layout.BlockStart(i)];
      const std::string block = label.substr(0, label.rfind('.'));
      return t.placement == TargetPlacement::kOnLink
                 ? "the mount of target '" + t.name + "' on link '" + head.links()[t.link].name + "' (" + block + ")"
                 : "the pose of static target '" + t.name + "' (" + block + ")";
    }
    case IdentifyLayout::Kind::kIntrinsics: return "the intrinsics (" + layout.labels[layout.BlockStart(i)] + "...)";
    case IdentifyLayout::Kind::kDevice:
    case IdentifyLayout::Kind::kTool: {
      const IdentifyLayout::PoseBlock& b = layout.pose_blocks[layout.PoseBlockOf(i)];
      const bool device = b.kind == IdentifyLayout::Kind::kDevice;
      const std::string label = (device ? "device[" : "tool[") + b.name + "]";
      const std::string what = device ? "device '" : "tool '";
      return b.link < 0 ? "the pose of " + what + b.name + "' in the base frame (" + label + ")"
                        : "the mount of " + what + b.name + "' on link '" + head.links()[b.link].name + "' (" + label + ")";
    }
    case IdentifyLayout::Kind::kLinkError: break;
  }
  return layout.labels[i];
}

}  // namespace

std::vector<std::string> DescribeAbsorption(const Head& head, const std::vector<TargetMount>& targets,
                                            const IdentifyLayout& layout, const IdentifiabilityAnalysis& a) {
  // Per absorbing block (in layout order): the link errors whose null directions it takes up.
  std::map<int, std::vector<int>> by_block;
  for (const NullDirection& d : a.null_directions) {
    std::vector<int> blocks, links;
    for (const auto& [i, c] : d.components) {
      if (layout.IsLinkError(i)) links.push_back(i);
      else blocks.push_back(layout.BlockStart(i));
    }
    std::sort(blocks.begin(), blocks.end());
    blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
    for (int b : blocks) by_block[b].insert(by_block[b].end(), links.begin(), links.end());
  }
  std::vector<std::string> out;
  for (auto& [b, links] : by_block) {
    if (links.empty()) continue;
    std::sort(links.begin(), links.end());
    links.erase(std::unique(links.begin(), links.end()), links.end());
    std::string s = BlockDescription(head, targets, layout, b) + " absorbs ";
    for (size_t k = 0; k < links.size(); ++k) s += (k ? ", " : "") + layout.labels[links[k]];
    out.push_back(s);
  }
  return out;
}

namespace {

// kPrior: move x along the weak directions (only) to the representative of least
// Σ_links (x/tol)² (+ 1e-6·Σ_others (x/b)², so directions without link errors are defined too).
Eigen::VectorXd PriorGaugeRepresentative(const Estimability& e, const IdentifyLayout& layout,
                                         const Eigen::VectorXd& tolerance, const Eigen::VectorXd& x) {
  const int w = e.weak_dimension();
  if (w == 0) return x;
  const Eigen::MatrixXd dirs = e.scale.cwiseInverse().asDiagonal() * e.weak;  // n × w physical
  Eigen::VectorXd weight(layout.size());
  for (int i = 0; i < layout.size(); ++i)
    weight[i] = layout.IsLinkError(i) ? 1.0 / tolerance[i] : 1e-3 / e.gauge_bound[i];
  const Eigen::MatrixXd a = weight.asDiagonal() * dirs;
  const Eigen::VectorXd b = -weight.cwiseProduct(x);
  const Eigen::VectorXd step = a.colPivHouseholderQr().solve(b);
  return x + dirs * step;
}

}  // namespace

IdentificationResult IdentifyHead(const CaptureData& data, const IdentifyOptions& options) {
  return IdentifyFromProblem(BuildIdentifyProblem(data, options), options);
}

IdentificationResult IdentifyFromProblem(const IdentifyProblem& p, const IdentifyOptions& options) {
  const CaptureData& data = *p.data;
  const Head& head = *data.head;
  IdentificationResult res;
  res.layout = p.layout;
  res.warnings = p.warnings;
  res.start = p.start;
  res.start_base_from_target = p.start_base_from_target;
  res.num_corners = static_cast<int>(std::count(p.use.begin(), p.use.end(), true));
  res.targets = p.targets;
  res.skipped = p.skipped;
  res.reference = p.reference_note;
  const IdentifyLayout& layout = res.layout;
  const int n = layout.size(), nq = head.num_joints();
  std::vector<bool> prefer(n, false);
  for (int i = 0; i < n; ++i) prefer[i] = layout.IsLinkError(i);

  NoiseModel& noise = res.noise;
  noise.pixel_sigma = options.assumed_pixel_noise;
  noise.joint_sigma = options.joint_noise.size() ? options.joint_noise : DefaultJointSigma(head);
  noise.joint_sigma_estimated.assign(nq, options.joint_noise.size() == 0);
  Eigen::VectorXd x = p.start;
  std::vector<Eigen::VectorXd> dq = p.ZeroLocal();

  // Identifiability at the start, from the model and the views alone (pixels do not enter): which
  // parameters the fix gauge holds, and whether anything but link errors is undetermined.
  auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> cannot;
  {
    const WhitenedInformation info =
        ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, nullptr, options.num_threads);
    res.before = AnalyseIdentifiability(info.r_factor, prefer, options.rank_tolerance, 1.0, info.rows);
    // A null direction is a failure of the data only when it remains with every link error held
    // (e.g. the mounts trading with the target): one that needs a link error is that error
    // absorbed by a pose (a static camera's pose takes the first link's dθ), reported as such.
    // Judged on the information of the other parameters alone, not on the components a null
    // direction lists: a link error's share of it may be small in column-scaled units (a
    // tracker 2.5 m away turns the tool by the same angle as dθ with a 10x larger column)
    // and still be what makes it null. The reference is no failure.
    std::vector<int> others;
    std::vector<std::string> labels;
    for (int i = 0; i < n; ++i)
      if (!layout.IsLinkError(i) && std::find(p.reference.begin(), p.reference.end(), i) == p.reference.end())
        others.push_back(i), labels.push_back(layout.labels[i]);
    Eigen::MatrixXd sub(info.r_factor.rows(), others.size());
    for (size_t k = 0; k < others.size(); ++k) sub.col(k) = info.r_factor.col(others[k]);
    const IdentifiabilityAnalysis held = AnalyseIdentifiability(sub, std::vector<bool>(others.size(), false),
                                                                options.rank_tolerance, 1.0, info.rows);
    for (const NullDirection& d : held.null_directions) cannot.push_back(d.Describe(labels));
  }
  if (!cannot.empty()) {
    std::ostringstream s;
    s << "the data (" << data.num_frames() << " frames, " << res.num_corners << " corners";
    if (!p.poses.residuals.empty()) s << ", " << p.poses.residuals.size() << " pose measurements";
    s << ") cannot determine ";
    for (size_t i = 0; i < cannot.size(); ++i) s << (i ? "; " : "") << cannot[i];
    s << " — add frames that move the joints and show the target to every camera";
    throw IdentifyError(s.str());
  }
  res.analysis_seconds += Seconds(t0);

  const CornerResiduals before = EvaluateCorners(p, x, dq);
  const std::vector<Vector6d> poses_before = EvaluatePoses(p, x, dq);
  // Solve, re-estimate the variance components, re-solve while they move by more than 2 %.
  const int max_solves = options.joint_noise.size() ? 3 : 8;
  std::vector<bool> inlier;
  WhitenedInformation info;
  Estimability est;
  const Eigen::VectorXd bound = GaugeBound(layout);
  t0 = std::chrono::steady_clock::now();
  CeresSolves solves(p, options, res.before.resolved, &x, &dq);
  res.solve_seconds += Seconds(t0);
  for (int solve = 0;; ++solve) {
    t0 = std::chrono::steady_clock::now();
    const SolverSummary s = solves.Run(noise);
    res.solve_seconds += Seconds(t0);
    if (solve == 0) res.summary = s;
    res.summary.iterations += solve ? s.iterations : 0;
    res.summary.termination = s.termination;
    res.summary.final_cost = s.final_cost;
    res.summary.converged = s.converged;
    res.summary.usable = s.usable;
    res.summary.solves = solve + 1;
    if (!s.usable) break;
    t0 = std::chrono::steady_clock::now();
    const CornerResiduals after = EvaluateCorners(p, x, dq);
    Statistics(p, options, before, after, &res, &inlier);
    info = ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, &inlier, options.num_threads);
    est = AnalyseEstimability(info.r_factor, bound, options.rank_tolerance);
    const double change = UpdateNoise(info, est, options, &noise);
    res.analysis_seconds += Seconds(t0);
    if (change < 0.02 || solve + 1 >= max_solves) {
      if (change >= 0.02)
        res.warnings.push_back("the variance components were still changing after " + std::to_string(solve + 1) + " solves");
      break;
    }
  }
  if (res.num_corners > 0 && res.down_weighted.size() > kDownWeightedShareWarning * res.num_corners) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "%zu of %d corners (%.1f %%) are down-weighted by the robust loss (|r| > %g px), more than the %.0f %% "
                  "at which avs warns: the fit rests on the others; check the data for wrong tag ids, a board that "
                  "moved, or bad detections (the corners are listed in the report)",
                  res.down_weighted.size(), res.num_corners, 100.0 * res.down_weighted.size() / res.num_corners,
                  options.loss_scale, 100 * kDownWeightedShareWarning);
    res.warnings.push_back(buf);
  }
  res.converged = res.summary.converged;
  res.cost_before = res.summary.initial_cost / std::max(1, res.num_corners);
  res.cost_after = res.summary.final_cost / std::max(1, res.num_corners);
  res.frame_local = dq;
  for (const Eigen::VectorXd& l : dq) res.joint_offsets.push_back(l.head(nq));

  res.sigma = Eigen::VectorXd::Constant(n, NAN);
  res.measured.assign(n, false);
  Eigen::VectorXd presented = x;
  if (res.summary.usable && options.compute_covariance) {
    // The covariance at the final variance components.
    t0 = std::chrono::steady_clock::now();
    info = ComputeWhitenedInformation(p, x, dq, noise.pixel_sigma, noise.joint_sigma, &inlier, options.num_threads);
    est = AnalyseEstimability(info.r_factor, bound, options.rank_tolerance);
    res.after = AnalyseIdentifiability(info.r_factor, prefer, options.rank_tolerance, 1.0, info.rows);
    res.estimability = est;
    res.covariance = est.covariance;
    if (options.cluster_robust_covariance)
      res.covariance = ClusterRobustCovariance(p, x, dq, noise.pixel_sigma, noise.joint_sigma, &inlier, est.covariance);
    std::vector<int> unmeasured_links;
    for (int i = 0; i < n; ++i) {
      double sigma = 0;
      res.measured[i] = est.IsEstimable(Eigen::VectorXd::Unit(n, i), &sigma);
      if (res.measured[i]) res.sigma[i] = options.cluster_robust_covariance ? std::sqrt(res.covariance(i, i)) : sigma;
      else if (layout.IsLinkError(i)) unmeasured_links.push_back(i);
    }
    res.combinations = EstimableCombinations(est, unmeasured_links, x);
    res.correlation = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (res.measured[i] && res.measured[j])
          res.correlation(i, j) = res.covariance(i, j) / (res.sigma[i] * res.sigma[j]);
    if (options.gauge == GaugeMode::kPrior) {
      presented = PriorGaugeRepresentative(est, layout, options.link_error_tolerance, x);
      // A measured value does not depend on the gauge (it moves by rounding only): keep it exact.
      for (int i = 0; i < n; ++i)
        if (res.measured[i]) presented[i] = x[i];
    }
    res.analysis_seconds += Seconds(t0);
    res.covariance_method = "errors in variables: per-frame joint-reading offsets with a prior, corners whitened by "
                            "the pixel sigma; (J'WJ)+ with the offsets eliminated";
    if (options.cluster_robust_covariance)
      res.covariance_method += "; cluster-robust (sandwich) by tag: corners of one tag in one image may be correlated";
    if (!p.poses.residuals.empty()) res.covariance_method += "; pose measurements whitened by their stated sigma";
    if (!noise.trusted) res.warnings.push_back("the noise model cannot be trusted: " + noise.note + "no PASS/FAIL");
  } else if (!res.summary.usable) {
    res.warnings.push_back("the solve produced no usable solution: no covariance");
  }
  res.residual_sigma = noise.pixel_sigma;

  std::ostringstream gauge;
  if (res.before.resolved.empty()) {
    gauge << "nothing to resolve: every parameter is determined";
  } else {
    gauge << (options.gauge == GaugeMode::kPrior
                  ? "prior gauge: solved with one parameter per null direction held, then moved along the weak directions to the least "
                    "tolerance-weighted norm; the data cannot determine:"
                  : "held at 0 (one per direction the data cannot determine):");
    for (int i : res.before.resolved) gauge << " " << layout.labels[i];
  }
  res.gauge_resolution = gauge.str();

  // Identified quantities, as presented.
  res.estimate = presented;
  res.link_errors = presented.head(head.num_errors());
  for (int c = 0; c < head.num_cameras(); ++c)
    res.link_from_camera.push_back(head.cameras()[c].link_from_camera * PoseFromBlock(presented.data() + layout.MountOffset(c)));
  res.target_poses.assign(p.targets.size(), Eigen::Isometry3d::Identity());
  res.free_target_poses.resize(p.targets.size());
  for (size_t t = 0; t < p.targets.size(); ++t) {
    const int ti = static_cast<int>(t);
    switch (p.targets[t].placement) {
      case TargetPlacement::kStatic:
        res.target_poses[t] = PoseFromBlock(presented.data() + layout.TargetOffset(ti)) * p.target_starts.pose[t];
        break;
      case TargetPlacement::kOnLink:
        res.target_poses[t] = p.target_starts.pose[t] * PoseFromBlock(presented.data() + layout.TargetOffset(ti));
        break;
      case TargetPlacement::kFree:
        for (const auto& [f, start] : p.target_starts.free[t]) {
          const int off = p.LocalTargetOffset(f, ti);
          if (off >= 0) res.free_target_poses[t][f] = PoseFromBlock(dq[f].data() + off) * start;
        }
        break;
    }
  }
  if (p.targets[0].placement == TargetPlacement::kStatic) res.base_from_target = res.target_poses[0];
  // Pose measurements: the identified device and tool poses, and each device's error RMS.
  const IdentifyProblem::PoseObservations& po = p.poses;
  res.num_poses = static_cast<int>(po.residuals.size());
  auto identified = [&](const Eigen::Isometry3d& start, int block, bool left) {
    if (block < 0) return start;
    const Eigen::Isometry3d d = PoseFromBlock(presented.data() + block);
    return left ? d * start : start * d;
  };
  for (size_t k = 0; k < po.devices.size(); ++k)
    res.parent_from_device.push_back(identified(po.start.parent_from_device[k], po.device_block[k], po.devices[k].link < 0));
  for (size_t k = 0; k < po.tools.size(); ++k)
    res.parent_from_tool.push_back(identified(po.start.parent_from_tool[k], po.tool_block[k], po.tools[k].link < 0));
  if (res.num_poses > 0) {
    const std::vector<Vector6d> poses_after = EvaluatePoses(p, x, dq);  // the solution itself (any gauge)
    res.pose_rms.resize(po.devices.size());
    for (size_t k = 0; k < po.devices.size(); ++k) res.pose_rms[k].device = po.devices[k].name;
    for (int i = 0; i < res.num_poses; ++i) {
      PoseRms& r = res.pose_rms[po.device[i]];
      ++r.measurements;
      r.position_before += poses_before[i].head<3>().squaredNorm(), r.angle_before += poses_before[i].tail<3>().squaredNorm();
      r.position_after += poses_after[i].head<3>().squaredNorm(), r.angle_after += poses_after[i].tail<3>().squaredNorm();
    }
    for (PoseRms& r : res.pose_rms) {
      const double d = 3.0 * std::max(1, r.measurements);
      r.position_before = std::sqrt(r.position_before / d), r.position_after = std::sqrt(r.position_after / d);
      r.angle_before = std::sqrt(r.angle_before / d), r.angle_after = std::sqrt(r.angle_after / d);
    }
  }
  res.absorbed = DescribeAbsorption(head, p.targets, layout, res.before);
  for (int c = 0; c < head.num_cameras(); ++c)
    res.intrinsics.push_back(layout.intrinsics ? CameraIntrinsics::FromArray(presented.data() + layout.IntrinsicsOffset(c),
                                                                             data.intrinsics[c].width, data.intrinsics[c].height)
                                               : data.intrinsics[c]);
  for (std::string& w : calib::ImplausibleSizeWarnings(head, res.link_errors, res.link_from_camera, res.base_from_target))
    res.warnings.push_back(std::move(w));  // lengths 1000x off (issue 16; calib/plausibility.h)
  std::ostringstream msg;
  msg << (res.converged ? "converged" : "did not converge") << " after " << res.summary.iterations << " iterations in "
      << res.summary.solves << " re-weighted solve(s) (" << res.summary.termination << ")";
  if (res.num_corners > 0) msg << "; reprojection RMS " << res.rms_before << " -> " << res.rms_after << " px";
  for (const PoseRms& r : res.pose_rms)
    if (r.measurements > 0)
      msg << "; pose RMS of '" << r.device << "' " << r.position_before << " -> " << r.position_after << " mm, "
          << RadToDeg(r.angle_before) << " -> " << RadToDeg(r.angle_after) << " deg";
  res.message = msg.str();
  return res;
}

}  // namespace avs
