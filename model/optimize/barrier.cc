#include "model/optimize/barrier.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>

namespace avs::optimize {

double ConvexConstraint::Value(const Eigen::VectorXd& x) const {
  if (linear) return (a.dot(x) + b0) / r - 1;
  // (A x + b) as Eigen evaluates it into a temporary (zeroed, then the matrix-vector kernel),
  // in a buffer of this thread: the solver's Phase I calls this for every constraint per step.
  thread_local Eigen::VectorXd ax;
  ax.noalias() = A * x;
  return ((ax + b).squaredNorm() + c) / (r * r) - 1;
}

namespace {

// The problem in scaled free variables y ∈ [0, 1]: x = lower + width ∘ y, fixed variables
// folded into the constants.
class Scaled {
 public:
  explicit Scaled(const BarrierProblem& p) : p_(p) {
    const int n = static_cast<int>(p.lower.size());
    for (int j = 0; j < n; ++j)
      if (p.upper[j] - p.lower[j] > 1e-14 * std::max(1.0, std::abs(p.upper[j]))) free_.push_back(j);
    nf_ = static_cast<int>(free_.size());
    width_.resize(nf_);
    for (int k = 0; k < nf_; ++k) width_[k] = p.upper[free_[k]] - p.lower[free_[k]];
    for (const ConvexConstraint& c : p.constraints) {
      ConvexConstraint s;
      s.linear = c.linear;
      s.r = c.r;
      if (c.linear) {
        s.a.resize(nf_);
        for (int k = 0; k < nf_; ++k) s.a[k] = c.a[free_[k]] * width_[k];
        s.b0 = c.a.dot(p.lower) + c.b0;
      } else {
        s.A.resize(c.A.rows(), nf_);
        for (int k = 0; k < nf_; ++k) s.A.col(k) = c.A.col(free_[k]) * width_[k];
        s.b = c.A * p.lower + c.b;
        s.c = c.c;
      }
      cons_.push_back(std::move(s));
      gram_.push_back(cons_.back().linear ? Eigen::MatrixXd() : Eigen::MatrixXd(cons_.back().A.transpose() * cons_.back().A));
    }
  }
  int nf() const { return nf_; }
  int m() const { return static_cast<int>(cons_.size()); }
  const std::vector<ConvexConstraint>& cons() const { return cons_; }
  const Eigen::MatrixXd& gram(int i) const { return gram_[i]; }  // AᵀA of quadratic constraint i

  Eigen::VectorXd X(const Eigen::VectorXd& y) const {
    Eigen::VectorXd x = p_.lower;
    for (int k = 0; k < nf_; ++k) x[free_[k]] += width_[k] * y[k];
    return x;
  }
  double Width(int k) const { return width_[k]; }
  int FreeIndex(int k) const { return free_[k]; }

  // Σ f_j at y, and its gradient and (diagonal) Hessian in y when asked.
  double Cost(const Eigen::VectorXd& y, Eigen::VectorXd* g, Eigen::VectorXd* h) const {
    Eigen::VectorXd x;
    return Cost(y, g, h, &x);
  }
  // The same with a caller's buffer for x (no allocation per call).
  template <typename Y>
  double Cost(const Y& y, Eigen::VectorXd* g, Eigen::VectorXd* h, Eigen::VectorXd* x_buffer) const {
    if (!p_.cost) return 0;
    Eigen::VectorXd& x = *x_buffer;
    x = p_.lower;
    for (int k = 0; k < nf_; ++k) x[free_[k]] += width_[k] * y[k];
    double total = 0;
    for (int j = 0; j < static_cast<int>(x.size()); ++j) {
      double f = 0, df = 0, d2 = 0;
      p_.cost(j, x[j], &f, &df, &d2);
      total += f;
    }
    if (g) {
      g->resize(nf_);
      h->resize(nf_);
      for (int k = 0; k < nf_; ++k) {
        double f = 0, df = 0, d2 = 0;
        p_.cost(free_[k], x[free_[k]], &f, &df, &d2);
        (*g)[k] = df * width_[k];
        (*h)[k] = d2 * width_[k] * width_[k];
      }
    }
    return total;
  }

 private:
  const BarrierProblem& p_;
  std::vector<int> free_;
  int nf_ = 0;
  Eigen::VectorXd width_;
  std::vector<ConvexConstraint> cons_;
  std::vector<Eigen::MatrixXd> gram_;
};

// Buffers of Barrier and Centre, sized once per solve: the solver takes hundreds of thousands of
// steps of a few dozen variables, where allocating per call was a third of its time (profiled).
struct Workspace {
  Eigen::VectorXd y, cg, ch, x, gh, v, g, dz, trial;
  Eigen::MatrixXd H;
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
  // Phase I, at the last point where Barrier computed a gradient: Σ w_i, Σ w_i h_i and
  // Σ w_i ∇h_i (y part) with w_i = 1/slack_i, the weights of InfeasibilityBound.
  double dual_w = 0, dual_h = 0;
  Eigen::VectorXd dual_g;
  bool prove_infeasible = false;  // Phase I: stop when ProvedInfeasible (the value is not wanted)
  bool infeasible = false;        // Phase I: InfeasibilityBound proved min max_i h_i > 0
};

// The barrier function of either phase at z = [y] (Phase II) or [y; s] (Phase I). Returns false
// outside the domain (a slack ≤ 0 or y outside (0, 1)). phi null: the value is not wanted (the
// caller has it from the line search at this very z), so its logarithms are skipped.
bool Barrier(const Scaled& sp, const Eigen::VectorXd& z, double t, bool phase1, double* phi,
             Eigen::VectorXd* grad, Eigen::MatrixXd* hess, Workspace* w) {
  const int nf = sp.nf(), nz = static_cast<int>(z.size());
  Eigen::VectorXd& y = w->y;  // a copy (the products below keep their dense kernels)
  y = z.head(nf);
  const double s = phase1 ? z[nf] : 0;
  double value = 0;
  for (int k = 0; k < nf; ++k) {
    if (!(y[k] > 0 && y[k] < 1)) return false;
    if (phi) value -= std::log(y[k]) + std::log(1 - y[k]);
  }
  if (grad) {
    grad->setZero(nz);
    hess->setZero(nz, nz);
    for (int k = 0; k < nf; ++k) {
      (*grad)[k] += -1 / y[k] + 1 / (1 - y[k]);
      (*hess)(k, k) += 1 / (y[k] * y[k]) + 1 / ((1 - y[k]) * (1 - y[k]));
    }
  }
  if (phase1) {
    value += t * s;
    if (grad) (*grad)[nf] += t;
  } else {
    Eigen::VectorXd &cg = w->cg, &ch = w->ch;
    value += t * sp.Cost(y, grad ? &cg : nullptr, grad ? &ch : nullptr, &w->x);
    if (grad) {
      grad->head(nf) += t * cg;
      hess->topLeftCorner(nf, nf).diagonal() += t * ch;
    }
  }
  Eigen::VectorXd &gh = w->gh, &v = w->v;
  gh.resize(nz);
  double* H = hess ? hess->data() : nullptr;
  const bool dual = phase1 && grad;
  if (dual) {
    w->dual_w = w->dual_h = 0;
    w->dual_g.setZero(nf);
  }
  for (int i = 0; i < sp.m(); ++i) {
    const ConvexConstraint& c = sp.cons()[i];
    double h;
    if (c.linear) {
      h = (c.a.dot(y) + c.b0) / c.r - 1;
    } else if (c.A.rows() == 3) {
      // The usual case (|E|² of a 3-vector): fixed-size, no dynamic-size kernel per constraint.
      v.resize(3);
      const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> a3(c.A.data(), 3, nf);
      const Eigen::Vector3d v3 = a3 * y + Eigen::Map<const Eigen::Vector3d>(c.b.data());
      v = v3;
      h = (v3.squaredNorm() + c.c) / (c.r * c.r) - 1;
    } else {
      v.resize(c.b.size());
      v.noalias() = c.A * y;
      v += c.b;
      h = (v.squaredNorm() + c.c) / (c.r * c.r) - 1;
    }
    const double slack = (phase1 ? s : 0) - h;
    if (!(slack > 0)) return false;
    if (phi) value -= std::log(slack);
    if (!grad) continue;
    // −log(slack): gradient ∇h/slack (minus e_s/slack in Phase I), Hessian ∇h∇hᵀ/slack² + ∇²h/slack.
    if (c.linear) {
      gh.head(nf) = c.a / c.r;
    } else if (c.A.rows() == 3) {
      const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> a3(c.A.data(), 3, nf);
      gh.head(nf).noalias() = a3.transpose() * Eigen::Map<const Eigen::Vector3d>(v.data());
      gh.head(nf) *= 2 / (c.r * c.r);
    } else {
      gh.head(nf).noalias() = c.A.transpose() * v;
      gh.head(nf) *= 2 / (c.r * c.r);
    }
    if (phase1) gh[nf] = -1;
    *grad += gh / slack;
    if (dual) {
      const double wi = 1 / slack;
      w->dual_w += wi;
      w->dual_h += wi * h;
      w->dual_g += wi * gh.head(nf);
    }
    // The lower triangle only (symmetrised below), in the arithmetic of Eigen's rank-1 update
    // (selfadjoint_rank1_update: H(k, j) += (α·u_j)·u_k) and of `H += s·AᵀA`, element by element,
    // without their per-call overhead at this size.
    const double alpha = 1 / (slack * slack);
    const double* u = gh.data();
    for (int j = 0; j < nz; ++j) {
      const double au = alpha * u[j];
      double* col = H + static_cast<size_t>(j) * nz;
      for (int k = j; k < nz; ++k) col[k] += au * u[k];
    }
    if (!c.linear) {
      const double sg = 2 / (c.r * c.r * slack);
      const Eigen::MatrixXd& G = sp.gram(i);
      for (int j = 0; j < nf; ++j) {
        double* col = H + static_cast<size_t>(j) * nz;
        const double* gcol = G.data() + static_cast<size_t>(j) * nf;
        for (int k = j; k < nf; ++k) col[k] += sg * gcol[k];
      }
    }
  }
  if (grad) *hess = hess->selfadjointView<Eigen::Lower>();
  if (phi) *phi = value;
  return true;
}

// Phase I: a lower bound on min over the box of max_i h_i from the weights of the last gradient
// evaluation (Workspace::dual_*). For any λ ≥ 0 with Σ λ_i = 1, max_i h_i ≥ L(y') = Σ λ_i h_i(y')
// at every y', and L is convex, so over the box [0, 1]^nf
//   min max_i h_i ≥ min L ≥ L(y) + Σ_k min(−∂_k L(y)·y_k, ∂_k L(y)·(1 − y_k))
// (its tangent plane at the iterate y, minimised over the box's corners). λ_i ∝ 1/slack_i are the
// barrier's multipliers. Valid at any y, centred or not: no optimality is assumed.
double InfeasibilityBound(const Eigen::VectorXd& y, const Workspace& w) {
  if (!(w.dual_w > 0) || !std::isfinite(w.dual_w)) return -std::numeric_limits<double>::infinity();
  double bound = w.dual_h / w.dual_w;
  for (int k = 0; k < y.size(); ++k) {
    const double g = w.dual_g[k] / w.dual_w;
    bound += std::min(-g * y[k], g * (1 - y[k]));
  }
  return bound;
}

// An infeasible node's Phase I ends as soon as the bound proves min max_i h_i > 0, far from the
// rounding of the h_i (their weighted magnitude), instead of running to the step budget: the
// answer (infeasible: feasibility needs max_i h_i < −1e-10) is the same, only found sooner.
bool ProvedInfeasible(const Eigen::VectorXd& y, const Workspace& w) {
  const double bound = InfeasibilityBound(y, w);
  return bound > 1e-6 * std::max(1.0, std::abs(w.dual_h / w.dual_w));
}

// Newton's method on the barrier at fixed t. Returns false if no progress could be made.
// `stop` (optional) ends the centring early (Phase I: a strictly feasible point was found).
bool Centre(const Scaled& sp, Eigen::VectorXd* z, double t, bool phase1, int* newton_left,
            const std::function<bool(const Eigen::VectorXd&)>& stop, int* steps, Workspace* w) {
  Eigen::VectorXd &g = w->g, &dz = w->dz, &trial = w->trial;
  Eigen::MatrixXd& H = w->H;
  double phi;
  bool have_phi = false;  // φ at *z from the accepted line-search trial (same z, same t)
  while (*newton_left > 0) {
    if (!Barrier(sp, *z, t, phase1, have_phi ? nullptr : &phi, &g, &H, w)) return false;
    --*newton_left;
    ++*steps;
    if (phase1 && w->prove_infeasible && ProvedInfeasible(z->head(sp.nf()), *w)) {
      w->infeasible = true;
      return true;
    }
    const double reg = 1e-14 * std::max(1.0, H.diagonal().cwiseAbs().maxCoeff());
    H.diagonal().array() += reg;
    w->ldlt.compute(H);
    dz = w->ldlt.solve(g);
    dz = -dz;
    const double dec2 = -g.dot(dz);
    if (!std::isfinite(dec2)) return false;
    // The decrement's floor at large t is the rounding of t·∇f (about 1e-10): centred enough,
    // since the barrier's suboptimality in objective units is dec²/(2t).
    if (dec2 / 2 < 1e-9) return true;
    // Backtracking (Armijo). Near the centre the expected decrease falls below the rounding of
    // φ ≈ t·f (large t); there a pure Newton step is taken, which is what converges
    // quadratically in that region (Newton decrement below 0.1).
    double alpha = 1, phi_new;
    bool accepted = false;
    for (; alpha > 1e-14; alpha *= 0.5) {
      trial = *z + alpha * dz;
      if (!Barrier(sp, trial, t, phase1, &phi_new, nullptr, nullptr, w)) continue;
      if (phi_new <= phi - 0.25 * alpha * dec2) {
        accepted = true;
        break;
      }
      if (dec2 < 1e-2 && alpha == 1) {
        accepted = true;
        break;
      }
    }
    if (!accepted) return dec2 < 1e-6;  // stalled: accept when nearly centred
    *z = trial;
    phi = phi_new;
    have_phi = true;
    if (stop && stop(*z)) return true;
  }
  return true;
}

// Whether every h_i(y) < target (MaxH(sp, y) < target, the same values), trying first the
// constraint that failed last time (*hint): Phase I asks after every step, and until it is done
// one constraint usually answers.
bool AllBelow(const Scaled& sp, const Eigen::VectorXd& y, double target, int* hint) {
  const std::vector<ConvexConstraint>& cons = sp.cons();
  const int m = static_cast<int>(cons.size());
  if (*hint >= 0 && *hint < m && !(cons[*hint].Value(y) < target)) return false;
  for (int i = 0; i < m; ++i)
    if (i != *hint && !(cons[i].Value(y) < target)) {
      *hint = i;
      return false;
    }
  return true;
}

double MaxH(const Scaled& sp, const Eigen::VectorXd& y) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const ConvexConstraint& c : sp.cons()) worst = std::max(worst, c.Value(y));
  return worst;
}

// Phase II: a lower bound on the optimum from multipliers λ ≥ 0 at a strictly feasible y (any y:
// no centring is assumed). For λ ≥ 0 the optimum is ≥ min over the box of L = f + Σ λ_i h_i,
// and L, convex, lies above its tangent plane at y:
//   bound(λ) = f(y) + Σ λ_i h_i(y) + Σ_k min(−∂_k L·y_k, ∂_k L·(1 − y_k)).
// The barrier's λ_i = 1/(t·(−h_i)) give ∂L = the box multipliers exactly at the centre; a point
// centred to the Newton-decrement test still leaves ∂L a residual along the stiff normals of the
// active constraints (their barrier curvature grows like t²), which the box term multiplies by
// the box width. So λ is also corrected by least-squares steps on the active constraints that
// cancel that residual (clipped at 0 and re-solved, up to 10 rounds), and the largest of the
// bounds (all valid) is returned. TRICLOPS worst mode (3421 cuts): 5.7e-9 at the optimum, where
// the first correction alone left 7.4e-5.
// h and gh: every h_i(y) and its gradient (column i), computed once by the caller.
double DualBound(const Eigen::VectorXd& y, double f, const Eigen::VectorXd& grad_f, double t,
                 const Eigen::VectorXd& lambda, const Eigen::VectorXd& h, const Eigen::MatrixXd& gh) {
  const int nf = static_cast<int>(y.size()), m = static_cast<int>(h.size());
  auto bound = [&](const Eigen::VectorXd& lam) {
    const Eigen::VectorXd dl = grad_f + gh * lam;
    double b = f + lam.dot(h);
    for (int k = 0; k < nf; ++k) b += std::min(-dl[k] * y[k], dl[k] * (1 - y[k]));
    return b;
  };
  double best = bound(lambda);
  // The centre's box multipliers, and the residual of ∂L against them.
  Eigen::VectorXd rho = grad_f + gh * lambda;
  for (int k = 0; k < nf; ++k) rho[k] -= 1 / (t * y[k]) - 1 / (t * (1 - y[k]));
  const double top = m > 0 ? lambda.maxCoeff() : 0;
  if (!(top > 0)) return best;
  // Corrections on the constraints still active (λ > 1e-6 of the largest), re-solved after
  // clipping at 0 (a few rounds of an active-set least squares).
  Eigen::VectorXd corrected = lambda;
  for (int round = 0; round < 10; ++round) {
    std::vector<int> active;
    for (int i = 0; i < m; ++i)
      if (corrected[i] > 1e-6 * top) active.push_back(i);
    if (active.empty()) break;
    Eigen::MatrixXd ga(nf, active.size());
    for (size_t a = 0; a < active.size(); ++a) ga.col(a) = gh.col(active[a]);
    const Eigen::VectorXd delta = ga.completeOrthogonalDecomposition().solve(-rho);
    if (!delta.allFinite()) break;
    bool clipped = false;
    for (size_t a = 0; a < active.size(); ++a) {
      const double v = corrected[active[a]] + delta[a];
      clipped = clipped || v < 0;
      corrected[active[a]] = std::max(0.0, v);
    }
    best = std::max(best, bound(corrected));
    if (!clipped) break;
    rho = grad_f + gh * corrected;
    for (int k = 0; k < nf; ++k) rho[k] -= 1 / (t * y[k]) - 1 / (t * (1 - y[k]));
  }
  return best;
}

}  // namespace

BarrierResult SolveBarrier(const BarrierProblem& problem, const BarrierOptions& options) {
  const Scaled sp(problem);
  const int nf = sp.nf(), m = sp.m();
  BarrierResult out;
  out.lambda = Eigen::VectorXd::Zero(problem.constraints.size());
  out.lambda_lower = out.lambda_upper = Eigen::VectorXd::Zero(problem.lower.size());
  int newton_left = options.max_newton;
  Workspace ws;

  Eigen::VectorXd y = Eigen::VectorXd::Constant(nf, 0.5);
  // ---- Phase I: min s s.t. h_i(y) ≤ s.
  if (m == 0) {
    out.phase1 = -1;
    out.phase1_converged = true;
  } else if (nf == 0) {
    out.phase1 = MaxH(sp, y);
    out.phase1_converged = true;
    out.infeasible_proved = !(out.phase1 < -1e-10);  // the exact value: nothing is free
  } else {
    const double h0 = MaxH(sp, y);
    const bool need_value = options.phase1_only;
    if (!need_value && h0 < -1e-3) {
      out.phase1 = h0;
    } else {
      Eigen::VectorXd z(nf + 1);
      z << y, h0 + 1;
      const double target = -1e-3;
      int hint = -1;
      Eigen::VectorXd yy;
      auto stop = [&](const Eigen::VectorXd& zz) {
        if (need_value) return false;
        yy = zz.head(nf);
        return AllBelow(sp, yy, target, &hint);
      };
      ws.prove_infeasible = !need_value && options.prove_infeasible;
      const int total = m + 2 * nf;
      double t = 1;
      for (;;) {
        const bool ok = Centre(sp, &z, t, true, &newton_left, stop, &out.newton_steps, &ws);
        if (ws.infeasible) break;
        if (stop(z)) break;
        if (!ok || newton_left <= 0) break;
        if (total / t < 1e-11) {
          out.phase1_converged = true;
          break;
        }
        t *= options.mu;
      }
      y = z.head(nf);
      out.phase1 = MaxH(sp, y);
      if (ws.infeasible) {
        out.infeasible_proved = true;
      } else if (!(out.phase1 < -1e-10)) {
        // Not shown feasible: proved infeasible only if a lower bound says min max_i h_i ≥ −1e-10
        // (no point of the box passes the feasibility test). The weights are those of a gradient
        // at this very z (Centre's last one was taken before its last step).
        if (Barrier(sp, z, t, true, nullptr, &ws.g, &ws.H, &ws))
          out.infeasible_proved = InfeasibilityBound(y, ws) >= -1e-10;
      }
    }
  }
  out.feasible = out.phase1 < -1e-10;
  out.x = sp.X(y);
  if (!out.feasible || options.phase1_only) {
    out.objective = sp.Cost(y, nullptr, nullptr);
    return out;
  }

  // ---- Phase II: the central path.
  Eigen::VectorXd g, h;
  const double f0 = sp.Cost(y, nullptr, nullptr);
  const int total = m + 2 * nf;
  if (nf == 0) {
    out.objective = out.objective_bound = f0;
    out.converged = true;
    return out;
  }
  double t = total / std::max(1.0, std::abs(f0));
  for (;;) {
    const bool ok = Centre(sp, &y, t, false, &newton_left, {}, &out.newton_steps, &ws);
    const double f = sp.Cost(y, nullptr, nullptr);
    if (!ok || newton_left <= 0) break;
    if (total / t < options.gap * std::max(1.0, std::abs(f))) {
      out.converged = true;
      break;
    }
    t *= options.mu;
  }
  out.x = sp.X(y);
  out.objective = sp.Cost(y, &g, &h);
  // Multipliers and the KKT residual in scaled variables; each h_i and ∇h_i once (the dual
  // bound reads them too).
  Eigen::VectorXd r = g, hv(m);
  Eigen::MatrixXd gh(nf, m);
  for (int i = 0; i < m; ++i) {
    const ConvexConstraint& c = sp.cons()[i];
    hv[i] = c.Value(y);
    if (c.linear)
      gh.col(i) = c.a / c.r;
    else
      gh.col(i) = 2 * c.A.transpose() * (c.A * y + c.b) / (c.r * c.r);
    const double lam = 1 / (t * -hv[i]);
    out.lambda[i] = lam;
    r += lam * gh.col(i);
  }
  out.objective_bound = DualBound(y, out.objective, g, t, out.lambda, hv, gh);
  out.duality_gap = out.objective - out.objective_bound;
  // The KKT residual adds the box multipliers.
  for (int k = 0; k < nf; ++k) {
    const double ml = 1 / (t * y[k]), mu = 1 / (t * (1 - y[k]));
    r[k] += -ml + mu;
    out.lambda_lower[sp.FreeIndex(k)] = ml / sp.Width(k);
    out.lambda_upper[sp.FreeIndex(k)] = mu / sp.Width(k);
  }
  out.kkt_residual = r.cwiseAbs().maxCoeff() / std::max(1.0, std::abs(out.objective));
  return out;
}

}  // namespace avs::optimize
