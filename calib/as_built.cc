#include "calib/as_built.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <sstream>

#include "model/text_columns.h"

namespace avs {

std::string WeakDirectionNote(const IdentificationResult& r, int i) {
  const Estimability& e = r.estimability;
  if (e.scale.size() == 0) return "no covariance was computed";
  const Eigen::VectorXd d = e.WeakDirection(i);
  if (d.norm() == 0) return "its sigma could not be computed";
  const IdentifyLayout& layout = r.layout;
  std::vector<std::pair<int, double>> parts;
  for (int k = 0; k < layout.size(); ++k) {
    if (k == i) continue;
    const double shown = d[k] * e.scale[k] / e.scale[i];  // column-scaled: effect on the data
    if (std::abs(shown) >= 0.05) parts.emplace_back(k, shown);
  }
  std::sort(parts.begin(), parts.end(), [](auto& a, auto& b) { return std::abs(a.second) > std::abs(b.second); });
  bool mount = false, target = false, link = false, intr = false, pose = false;
  std::ostringstream s;
  s << "trades with ";
  if (parts.empty()) s << "nothing the cameras see (no observation changes)";
  for (size_t k = 0; k < parts.size() && k < 6; ++k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, " (%+.2f)", parts[k].second);
    s << (k ? ", " : "") << layout.labels[parts[k].first] << buf;
  }
  if (parts.size() > 6) s << ", ...";
  for (const auto& [k, c] : parts) {
    switch (layout.KindOf(k)) {
      case IdentifyLayout::Kind::kLinkError: link = true; break;
      case IdentifyLayout::Kind::kMount: mount = true; break;
      case IdentifyLayout::Kind::kTarget: target = true; break;
      case IdentifyLayout::Kind::kIntrinsics: intr = true; break;
      case IdentifyLayout::Kind::kDevice:
      case IdentifyLayout::Kind::kTool: pose = true; break;
    }
  }
  std::vector<std::string> close;
  if (mount) close.push_back("a measured mount");
  if (target) close.push_back("another target placement (or a measured target pose)");
  if (link) close.push_back("frames that move the joints over a wider range or another target placement");
  if (intr) close.push_back("calibrated intrinsics");
  if (pose) close.push_back("a calibrated device or tool pose (known: true in the pose file)");
  if (close.empty()) close.push_back("more frames");
  s << ": ";
  for (size_t k = 0; k < close.size(); ++k) s << (k ? ", or " : "") << close[k];
  s << " would close it";
  return s.str();
}

io::AsBuiltBlock MakeAsBuiltBlock(const IdentificationResult& r, const std::string& source) {
  io::AsBuiltBlock b;
  const int ne = 4 * r.layout.num_links;
  b.link_errors = r.link_errors;
  b.link_error_sigma = r.sigma.head(ne);
  b.determined.assign(ne, false);
  b.weak.assign(ne, "");
  std::vector<int> measured;
  for (int k = 0; k < ne; ++k) {
    b.determined[k] = k < static_cast<int>(r.measured.size()) && r.measured[k] && std::isfinite(b.link_error_sigma[k]);
    if (b.determined[k]) measured.push_back(k);
    else b.weak[k] = WeakDirectionNote(r, k);
  }
  const int nm = ne + 6 * static_cast<int>(r.link_from_camera.size());
  if (r.covariance.size() > 0) {
    b.covariance = r.covariance.topLeftCorner(nm, nm);
    for (int k = 0; k < ne; ++k)
      if (!b.determined[k]) b.covariance.row(k).setZero(), b.covariance.col(k).setZero();
    // Estimable functionals: measured singles, then the combinations.
    const int n = r.layout.size();
    std::vector<Eigen::VectorXd> basis;
    for (int k : measured) basis.push_back(Eigen::VectorXd::Unit(n, k));
    for (const EstimableCombination& c : r.combinations) {
      basis.push_back(c.Vector(n));
      b.combinations.push_back({c.terms, c.value, c.sigma});
    }
    const int m = static_cast<int>(basis.size());
    b.estimable_covariance.resize(m, m);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) b.estimable_covariance(i, j) = basis[i].dot(r.covariance * basis[j]);
    b.estimable_covariance = 0.5 * (b.estimable_covariance + b.estimable_covariance.transpose()).eval();
  }
  b.mounts = r.link_from_camera;
  b.source = source;
  b.noise_trusted = r.noise.trusted;
  std::ostringstream noise;
  noise.precision(4);
  noise << "pixel sigma " << r.noise.pixel_sigma << " px (estimated); joint-reading sigma";
  for (int j = 0; j < r.noise.joint_sigma.size(); ++j)
    noise << (j ? ", " : " ") << r.noise.joint_sigma[j]
          << (j < static_cast<int>(r.noise.joint_sigma_estimated.size()) && r.noise.joint_sigma_estimated[j] ? " (estimated)" : " (given)");
  noise << " (rad or mm)";
  if (!r.noise.trusted) noise << "; NOT TRUSTED: " << r.noise.note;
  b.noise = noise.str();
  return b;
}

Head CompensatedModel(const Head& nominal, const io::AsBuiltBlock& block) {
  return nominal.WithErrors(block.link_errors, block.mounts);
}

const char* VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kPass: return "PASS";
    case Verdict::kFail: return "FAIL";
    case Verdict::kUndetermined: return "UNDETERMINED";
  }
  return "?";
}

Verdict JudgeError(double value, double sigma, bool measured, double tolerance, double k) {
  // σ = 0 is no measurement (an edited file: the loader reads any σ ≥ 0): never a PASS on it.
  if (!measured || !std::isfinite(sigma) || !(sigma > 0)) return Verdict::kUndetermined;
  if (std::abs(value) + k * sigma <= tolerance) return Verdict::kPass;
  if (std::abs(value) - k * sigma > tolerance) return Verdict::kFail;
  return Verdict::kUndetermined;
}

double ChiQuantile(int m, double confidence) {
  if (!(confidence > 0 && confidence < 1)) throw std::invalid_argument("confidence must be in (0, 1)");
  if (m < 1) return 0;
  return std::sqrt(ChiSquareQuantile(m, confidence));
}

void BoxTest(const io::AsBuiltBlock& b, const std::vector<int>& inside, const Eigen::VectorXd& tol, double confidence,
             PartVerdict* out, std::vector<int>* separating) {
  out->dimension = 0, out->distance = 0, out->k_fail = 0;
  if (separating) separating->clear();
  const int ne = static_cast<int>(b.link_errors.size());
  // Basis functionals G (rows) and their estimates.
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> values;
  for (int k = 0; k < ne; ++k)
    if (b.determined[k]) rows.push_back(Eigen::VectorXd::Unit(ne, k)), values.push_back(b.link_errors[k]);
  for (const io::LinkCombination& c : b.combinations) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(ne);
    for (const auto& [i, coef] : c.terms) v[i] += coef;
    rows.push_back(v), values.push_back(c.value);
  }
  const int m = static_cast<int>(rows.size());
  if (m == 0 || inside.empty() || b.estimable_covariance.rows() != m) return;
  Eigen::MatrixXd g(m, ne);
  Eigen::VectorXd gh(m);
  for (int i = 0; i < m; ++i) g.row(i) = rows[i].transpose(), gh[i] = values[i];
  std::vector<bool> in(ne, false);
  for (int k : inside) in[k] = true;
  std::vector<int> outside;
  for (int k = 0; k < ne; ++k)
    if (!in[k]) outside.push_back(k);
  // α with (αᵀG) zero outside: the null space of G_outᵀ.
  Eigen::MatrixXd z;
  if (outside.empty()) {
    z = Eigen::MatrixXd::Identity(m, m);
  } else {
    Eigen::MatrixXd gout(outside.size(), m);
    for (size_t k = 0; k < outside.size(); ++k) gout.row(k) = g.col(outside[k]).transpose();
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(gout, Eigen::ComputeFullV);
    const double smax = svd.singularValues().size() ? svd.singularValues()[0] : 0;
    int rank = 0;
    for (int i = 0; i < svd.singularValues().size(); ++i)
      if (svd.singularValues()[i] > 1e-10 * std::max(1.0, smax)) ++rank;
    z = svd.matrixV().rightCols(m - rank);
  }
  if (z.cols() == 0) return;
  // Functionals F = ZᵀG over the inside coordinates, estimates f̂, covariance C = ZᵀΣZ; whiten
  // by C's eigen-decomposition, dropping directions without variance (duplicates).
  const int p = static_cast<int>(inside.size());
  Eigen::MatrixXd f(z.cols(), p);
  const Eigen::MatrixXd zg = z.transpose() * g;
  for (int k = 0; k < p; ++k) f.col(k) = zg.col(inside[k]);
  const Eigen::VectorXd fh = z.transpose() * gh;
  const Eigen::MatrixXd c = z.transpose() * b.estimable_covariance * z;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (c + c.transpose()));
  const double lmax = eig.eigenvalues().maxCoeff();
  std::vector<int> keep;
  for (int i = 0; i < eig.eigenvalues().size(); ++i)
    if (eig.eigenvalues()[i] > 1e-12 * lmax && lmax > 0) keep.push_back(i);
  const int d = static_cast<int>(keep.size());
  if (d == 0) return;
  Eigen::MatrixXd w(d, z.cols());
  for (int i = 0; i < d; ++i) w.row(i) = eig.eigenvectors().col(keep[i]).transpose() / std::sqrt(eig.eigenvalues()[keep[i]]);
  const Eigen::MatrixXd a = w * f;       // d × p
  const Eigen::VectorXd y = w * fh;      // d
  // min ‖A x − y‖² over |x_k| ≤ tol_k: a convex box-constrained QP, by exact coordinate descent.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p), res = -y;
  const Eigen::VectorXd diag = a.colwise().squaredNorm();
  for (int sweep = 0; sweep < 5000; ++sweep) {
    double moved = 0;
    for (int k = 0; k < p; ++k) {
      if (diag[k] <= 0) continue;
      const double t = tol[inside[k]];
      const double xk = std::clamp(x[k] - a.col(k).dot(res) / diag[k], -t, t);
      const double dx = xk - x[k];
      if (dx != 0) res += dx * a.col(k), x[k] = xk, moved = std::max(moved, std::abs(dx) / t);
    }
    if (moved < 1e-12) break;
  }
  out->dimension = d;
  out->distance = res.norm();
  out->k_fail = ChiQuantile(d, confidence);
  if (separating && out->distance > out->k_fail) {
    // The separating functional at the minimiser: gradient Aᵀ(Ax − y), over the inside errors.
    const Eigen::VectorXd grad = a.transpose() * res;
    double big = 0;
    for (int k = 0; k < p; ++k) big = std::max(big, std::abs(grad[k]) * tol[inside[k]]);
    // An error toleranced at 0 is pinned at 0: its constraint binds wherever the gradient is not 0.
    for (int k = 0; k < p; ++k)
      if (std::abs(grad[k]) * tol[inside[k]] > 1e-3 * big ||
          (tol[inside[k]] == 0 && std::abs(grad[k]) > 1e-9 * a.col(k).norm() * res.norm()))
        separating->push_back(inside[k]);
  }
}

CheckReport CheckAsBuilt(const Head& head, const io::AsBuiltBlock& b, const TolerancePlan& plan, double confidence) {
  CheckReport rep;
  rep.confidence = confidence;
  rep.k = TwoSidedNormalQuantile(confidence);
  rep.trusted = b.noise_trusted;
  rep.noise = b.noise;
  // Each part's box uses its own tolerances, and the head's box the tightest over the parts that
  // tolerance an error, each error once: a plan made in code may give one link to several parts
  // (a plan file may not), and ToleranceVector keeps the last part's value only.
  const Eigen::VectorXd plan_tol = plan.ToleranceVector(head);
  Eigen::VectorXd head_tol = Eigen::VectorXd::Constant(plan_tol.size(), INFINITY);
  std::vector<int> all;
  std::map<int, std::string> part_of;
  for (const PlanPart& part : plan.parts) {
    PartVerdict pv;
    pv.name = part.name;
    std::vector<int> inside;
    bool all_pass = true;
    std::vector<std::string> open;
    Eigen::VectorXd tol = plan_tol;
    for (int link : part.links) {
      for (int p = 0; p < 4; ++p) {
        const int k = 4 * link + p;
        CheckLine line;
        line.part = part.name, line.link = link, line.parameter = p;
        line.value = b.link_errors[k];
        line.sigma = b.link_error_sigma[k];
        line.determined = b.determined[k];
        line.tolerance = part.features[p].tolerance;
        line.weak = k < static_cast<int>(b.weak.size()) ? b.weak[k] : "";
        line.verdict = JudgeError(line.value, line.sigma, line.determined, line.tolerance, rep.k);
        if (!rep.trusted && line.verdict != Verdict::kUndetermined) line.verdict = Verdict::kUndetermined;
        // A tolerance of 0 is toleranced: the design took the error as exactly 0 (it adds
        // nothing to the predicted depth error), which no measurement can show, so the part can
        // FAIL on it but never PASS. Only a tolerance that is not finite (in code) is no tolerance.
        if (std::isfinite(line.tolerance) && line.tolerance >= 0) {
          inside.push_back(k), all.push_back(k), part_of[k] = part.name;
          tol[k] = line.tolerance, head_tol[k] = std::min(head_tol[k], line.tolerance);
          if (line.verdict != Verdict::kPass) {
            all_pass = false;
            open.push_back(head.ErrorLabel(k) +
                           (line.tolerance == 0 ? ": tolerance 0 (the plan takes it as exactly 0, which no measurement can show)"
                            : line.determined   ? ": sigma too large for its tolerance (more frames would close it)"
                                                : " not measured on its own, " + line.weak));
          }
        }
        rep.lines.push_back(line);
      }
    }
    std::vector<int> sep;
    BoxTest(b, inside, tol, confidence, &pv, &sep);
    char buf[160];
    if (!rep.trusted) {
      pv.verdict = Verdict::kUndetermined;
      pv.reason = "the noise model cannot be trusted (" + b.noise + ")";
    } else if (pv.dimension > 0 && pv.distance > pv.k_fail) {
      pv.verdict = Verdict::kFail;
      std::snprintf(buf, sizeof buf, "no error set inside the tolerance box fits the data: d = %.3g > %.3g (m = %d); through ",
                    pv.distance, pv.k_fail, pv.dimension);
      pv.reason = buf;
      for (size_t i = 0; i < sep.size(); ++i) pv.reason += (i ? ", " : "") + head.ErrorLabel(sep[i]);
    } else if (all_pass && !inside.empty()) {
      pv.verdict = Verdict::kPass;
      pv.reason = "every toleranced error measured and |x| + k*sigma <= tol";
    } else {
      pv.verdict = Verdict::kUndetermined;
      for (size_t i = 0; i < open.size(); ++i) pv.reason += (i ? "; " : "") + open[i];
      if (inside.empty()) pv.reason = "no toleranced error";
    }
    rep.any_fail = rep.any_fail || pv.verdict == Verdict::kFail;
    rep.parts.push_back(pv);
  }
  rep.head.name = "head";
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  std::vector<int> sep;
  BoxTest(b, all, head_tol, confidence, &rep.head, &sep);
  if (rep.trusted && rep.head.dimension > 0 && rep.head.distance > rep.head.k_fail) {
    rep.head.verdict = Verdict::kFail;
    std::set<std::string> names;
    for (int k : sep) names.insert(part_of[k]);
    std::string list;
    for (const std::string& nm : names) list += (list.empty() ? "" : ", ") + nm;
    char buf[120];
    std::snprintf(buf, sizeof buf, " (d = %.3g > %.3g, m = %d)", rep.head.distance, rep.head.k_fail, rep.head.dimension);
    rep.head.reason = "at least one of " + list + " is out of tolerance" + buf;
    rep.any_fail = true;
  } else {
    rep.head.verdict = Verdict::kUndetermined;
    rep.head.reason = rep.trusted ? "the data are consistent with an in-tolerance head" : "the noise model cannot be trusted";
  }
  return rep;
}

std::string CheckReport::DecisionRule() const {
  char buf[600];
  std::snprintf(buf, sizeof buf,
                "decision rule (confidence %.4g): PASS when every toleranced error of the part is measured on its own and "
                "|x| + k*sigma <= tol (k = %.4f); FAIL when no error set inside the part's tolerance box fits the "
                "estimable functionals of its errors: d > sqrt(chi2_m(%.4g)) (m functionals, others free); otherwise "
                "UNDETERMINED. The same box test over every part gives a FAIL of the head.\n",
                confidence, k, confidence);
  return buf;
}

std::string CheckReport::Format(const Head& model, const io::FileUnits& units) const {
  std::ostringstream s;
  s << DecisionRule();
  s << "noise: " << noise << "\n";
  if (!trusted) s << "the noise model cannot be trusted: no PASS or FAIL is given\n";
  // Columns as wide as the longest part name, error label and unit (names are the user's: a
  // fixed width would break the table, a fixed buffer would cut them).
  size_t part_w = 4, label_w = 9, unit_w = std::max(units.angle.name.size(), units.length.name.size());
  for (const CheckLine& l : lines) {
    part_w = std::max(part_w, l.part.size());
    label_w = std::max(label_w, model.ErrorLabel(4 * l.link + l.parameter).size());
  }
  auto number = [&](double v, const std::string& unit) { return FixedNumber(v, 6, 11) + " " + PadRight(unit, unit_w); };
  const size_t value_w = 12 + unit_w;
  s << PadRight("part", part_w) << " " << PadRight("parameter", label_w) << " " << PadLeft("value", value_w) << " "
    << PadLeft("sigma", value_w) << " " << PadLeft("tolerance", value_w) << "  error verdict\n";
  for (const CheckLine& l : lines) {
    const bool ang = DhIsAngular(l.parameter);
    const double scale = ang ? units.angle.radians : units.length.millimetres;
    const std::string unit = ang ? units.angle.name : units.length.name;
    s << PadRight(l.part, part_w) << " " << PadRight(model.ErrorLabel(4 * l.link + l.parameter), label_w) << " ";
    if (l.determined && std::isfinite(l.sigma))
      s << number(l.value / scale, unit) << " " << number(l.sigma / scale, unit) << " " << number(l.tolerance / scale, unit)
        << "  " << VerdictName(l.verdict) << "\n";
    else
      s << PadLeft("-", value_w) << " " << PadLeft("-", value_w) << " " << number(l.tolerance / scale, unit)
        << "  not measured on its own\n";
  }
  s << "parts:\n";
  for (const PartVerdict& p : parts) s << "  " << p.name << ": " << VerdictName(p.verdict) << " — " << p.reason << "\n";
  if (head.verdict == Verdict::kFail) s << "  head: FAIL — " << head.reason << "\n";
  return s.str();
}

std::string CheckReport::Json(const Head& h) const {
  nlohmann::json j;
  j["schema_version"] = 2;
  j["confidence"] = confidence;
  j["k"] = k;
  j["any_fail"] = any_fail;
  j["trusted"] = trusted;
  j["noise"] = noise;
  j["decision_rule"] = DecisionRule();
  j["units"] = "rad, mm";
  nlohmann::json ls = nlohmann::json::array();
  for (const CheckLine& l : lines) {
    nlohmann::json o = {{"part", l.part}, {"parameter", h.ErrorLabel(4 * l.link + l.parameter)}, {"tolerance", l.tolerance},
                        {"verdict", VerdictName(l.verdict)}, {"determined", l.determined}};
    const bool m = l.determined && std::isfinite(l.sigma);
    o["value"] = m ? nlohmann::json(l.value) : nlohmann::json(nullptr);
    o["sigma"] = m ? nlohmann::json(l.sigma) : nlohmann::json(nullptr);
    if (!l.weak.empty()) o["weak"] = l.weak;
    ls.push_back(o);
  }
  j["lines"] = ls;
  nlohmann::json ps = nlohmann::json::object(), detail = nlohmann::json::array();
  for (const PartVerdict& p : parts) {
    ps[p.name] = VerdictName(p.verdict);
    detail.push_back({{"part", p.name}, {"verdict", VerdictName(p.verdict)}, {"reason", p.reason}, {"dimension", p.dimension},
                      {"distance", p.distance}, {"k_fail", p.k_fail}});
  }
  j["parts"] = ps;
  j["part_details"] = detail;
  j["head"] = {{"verdict", VerdictName(head.verdict)}, {"reason", head.reason}, {"dimension", head.dimension},
               {"distance", head.distance}, {"k_fail", head.k_fail}};
  return j.dump(2) + "\n";
}

}  // namespace avs

