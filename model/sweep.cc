#include "model/sweep.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <new>
#include <stdexcept>
#include <type_traits>

#ifdef __linux__
#include <sys/mman.h>
#endif

#include "model/parallel.h"
#include "model/random.h"
#include "model/worst_case.h"

namespace avs {

namespace {

// One block for every column of a RunSweeps. On Linux a large block is an anonymous mapping the
// kernel faults in ahead of the writes: profiled on the 2-core VM, touching a fresh page at a
// time cost a trap per 4 KiB, 15 % of `avs design --mode paper`. Faulting it in is kernel work
// on the calling thread before the sweep (MAP_POPULATE: ~2 ms for the six-plan study's 7 MB,
// 5.5 % of its CPU, the largest serial part left), so it is done in 1 MiB pieces on the sweep's
// threads (MADV_POPULATE_WRITE, Linux 5.14; one MAP_POPULATE call where that is missing).
#ifndef MADV_POPULATE_WRITE
#define MADV_POPULATE_WRITE 23
#endif
std::shared_ptr<void> AllocateBlock(size_t bytes, int threads) {
#ifdef __linux__
  if (bytes >= (size_t{1} << 20)) {
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p != MAP_FAILED) {
      constexpr size_t kPiece = size_t{1} << 20;  // a multiple of the page size
      std::atomic<bool> unsupported{false};
      ParallelFor((bytes + kPiece - 1) / kPiece, threads, 1, [&](size_t begin, size_t end, int) {
        for (size_t k = begin; k < end; ++k) {
          char* const piece = static_cast<char*>(p) + k * kPiece;
          if (madvise(piece, std::min(kPiece, bytes - k * kPiece), MADV_POPULATE_WRITE) != 0) unsupported = true;
        }
      });
      if (!unsupported) return std::shared_ptr<void>(p, [bytes](void* q) { munmap(q, bytes); });
      munmap(p, bytes);
      p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
      if (p != MAP_FAILED) return std::shared_ptr<void>(p, [bytes](void* q) { munmap(q, bytes); });
    }
  }
#endif
  (void)threads;
  constexpr std::align_val_t kAlign{64};
  return std::shared_ptr<void>(::operator new(std::max<size_t>(bytes, 1), kAlign),
                               [](void* q) { ::operator delete(q, kAlign); });
}

}  // namespace

// Lays out the RecordTable columns of every input in one block (each column 64-byte aligned),
// and stores records into them: every index of every present column is written exactly once.
class SweepWriter {
 public:
  SweepWriter(size_t total, size_t n_points, const std::vector<SweepInput>& inputs, const SweepOptions& opt,
              std::vector<SweepResult>* results)
      : cols_(inputs.size()) {
    // Two passes: offsets (from 64, so that 0 means absent), then the block and the pointers.
    size_t bytes = 64;
    auto carve = [&](auto** column, bool present) {
      using T = std::remove_pointer_t<std::remove_reference_t<decltype(*column)>>;
      if (!present) return;
      *column = reinterpret_cast<T*>(bytes);
      bytes += (total * sizeof(T) + 63) / 64 * 64;
    };
    carve(&status_, true);
    carve(&point_, true);
    for (size_t p = 0; p < inputs.size(); ++p) {
      const SweepInput& in = inputs[p];
      Columns& c = cols_[p];
      const bool tol = in.tolerances.size() > 0, mc = tol && opt.monte_carlo.samples > 0;
      carve(&c.status, in.true_head != nullptr);
      carve(&c.fixed, in.fixed_errors.size() || in.true_head);
      carve(&c.rss, tol);
      carve(&c.worst, tol && opt.worst);
      carve(&c.mc_mean, mc);
      carve(&c.mc_percentile, mc);
      carve(&c.mc_max, mc);
      carve(&c.covariance, in.covariance.size() > 0);
    }
    storage_ = AllocateBlock(bytes, ResolveThreads(opt.threads));
    char* base = static_cast<char*>(storage_.get());
    auto rebase = [&](auto** column) {
      using T = std::remove_pointer_t<std::remove_reference_t<decltype(*column)>>;
      if (*column) *column = reinterpret_cast<T*>(base + reinterpret_cast<size_t>(*column));
    };
    rebase(&status_);
    rebase(&point_);
    for (size_t p = 0; p < inputs.size(); ++p) {
      Columns& c = cols_[p];
      for (double** col : {&c.rss, &c.worst, &c.mc_mean, &c.mc_percentile, &c.mc_max, &c.covariance}) rebase(col);
      rebase(&c.status);
      rebase(&c.fixed);
      RecordTable& t = (*results)[p].records;
      t.size_ = total;
      t.n_points_ = n_points;
      t.storage_ = storage_;
      t.status_ = c.status ? c.status : status_;
      t.point_ = point_;
      t.fixed_ = c.fixed;
      t.rss_ = c.rss;
      t.worst_ = c.worst;
      t.mc_mean_ = c.mc_mean;
      t.mc_percentile_ = c.mc_percentile;
      t.mc_max_ = c.mc_max;
      t.covariance_ = c.covariance;
    }
  }
  // The plan-independent columns of index i.
  void StoreShared(size_t i, PointStatus status, const Eigen::Vector3d& p) {
    status_[i] = status;
    new (&point_[i]) Eigen::Vector3d(status == PointStatus::kOk ? p : Eigen::Vector3d::Zero());
  }
  // Every present column of input `input`'s record i.
  void Store(size_t input, size_t i, const ConfigurationRecord& r) {
    Columns& c = cols_[input];
    if (c.status) c.status[i] = r.status;
    if (c.fixed) new (&c.fixed[i]) Eigen::Vector3d(r.fixed_error);
    if (c.rss) c.rss[i] = r.rss;
    if (c.worst) c.worst[i] = r.worst;
    if (c.mc_mean) c.mc_mean[i] = r.mc_mean, c.mc_percentile[i] = r.mc_percentile, c.mc_max[i] = r.mc_max;
    if (c.covariance) c.covariance[i] = r.covariance_rms;
  }

 private:
  struct Columns {
    PointStatus* status = nullptr;
    Eigen::Vector3d* fixed = nullptr;
    double *rss = nullptr, *worst = nullptr, *mc_mean = nullptr, *mc_percentile = nullptr, *mc_max = nullptr,
           *covariance = nullptr;
  };
  std::shared_ptr<void> storage_;
  PointStatus* status_ = nullptr;
  Eigen::Vector3d* point_ = nullptr;
  std::vector<Columns> cols_;
};

namespace {

struct ThreadState {
  ThreadState(const Head& head, size_t inputs) : ws(head), true_ws(head), coverage(inputs) {}
  DepthErrorWorkspace ws, true_ws;
  Eigen::VectorXd axis_values, joints, errors, signs;
  Eigen::Matrix3Xd generators, extended;
  std::vector<double> samples;
  WorstSignsWorkspace worst;
  std::vector<Coverage> coverage;  // per input, of the records this worker wrote
};

double Percentile(std::vector<double>* v, double pct) {
  if (v->empty()) return 0;
  const double pos = pct / 100.0 * (v->size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  std::nth_element(v->begin(), v->begin() + lo, v->end());
  const double a = (*v)[lo];
  if (lo + 1 >= v->size()) return a;
  const double b = *std::min_element(v->begin() + lo + 1, v->end());
  return a + (pos - lo) * (b - a);
}

// The plan-independent part of one record: P^N and (when needed) G, left in st->ws.
PointStatus EvaluateNominal(const Head& head, const SweepDomain& domain, bool need_gradient,
                            const std::vector<std::vector<double>>& grid, size_t index, ThreadState* st,
                            Triangulation* nominal) {
  const size_t n_points = domain.NumPoints();
  domain.Configuration(index / n_points, grid, &st->axis_values, &st->joints);
  return NominalStudyPoint(head, domain, index % n_points, st->joints, &st->ws, need_gradient, nominal);
}

// One input's record at the configuration EvaluateNominal left in st.
void Evaluate(const Head& head, const SweepDomain& domain, const SweepInput& in, const SweepOptions& opt,
              size_t index, PointStatus status, const Triangulation& nominal, ThreadState* st,
              ConfigurationRecord* rec) {
  const size_t n_points = domain.NumPoints();
  const size_t config = index / n_points, point = index % n_points;
  rec->configuration = static_cast<uint32_t>(config);
  rec->point = static_cast<uint32_t>(point);
  rec->status = status;
  if (rec->status != PointStatus::kOk) return;
  rec->nominal_point = nominal.point;
  const Eigen::Matrix3Xd& g = st->ws.gradient;
  auto error_of = [&](const Eigen::VectorXd& e) -> Eigen::Vector3d {
    if (opt.model == ErrorModel::kFirstOrder) return g * e;
    return PointWithErrors(head, st->joints, e, opt.model, &st->ws).point - nominal.point;
  };
  if (in.fixed_errors.size()) rec->fixed_error = error_of(in.fixed_errors);
  if (in.true_head) {
    // The real head sees the nominal head's image points; its own rays give P.
    ForwardKinematics(*in.true_head, st->joints, nullptr, &st->true_ws.nominal);
    CameraViews(*in.true_head, st->true_ws.nominal, st->ws.image_points.data(), &st->true_ws.views);
    const Triangulation real = Triangulate(st->true_ws.views.data(), in.true_head->num_cameras());
    if (real.status != TriangulationStatus::kOk) {
      // The built head's rays do not give a point where the nominal head's do: not evaluable.
      rec->status = ToPointStatus(real.status);
      return;
    }
    rec->fixed_error = real.point - nominal.point;
  }
  if (in.tolerances.size()) {
    const Eigen::VectorXd& t = in.tolerances;
    st->generators = g * t.asDiagonal();
    rec->rss = st->generators.colwise().norm().norm();
    if (opt.worst) {
      const WorstSigns w = MaxNormOverSigns(st->generators, &st->signs, &st->worst);
      if (opt.model == ErrorModel::kFirstOrder) {
        rec->worst = w.norm;
      } else {
        st->errors = st->signs.cwiseProduct(t);
        rec->worst = error_of(st->errors).norm();
      }
    }
    if (opt.monte_carlo.samples > 0) {
      SplitMix64 rng(opt.monte_carlo.seed, config, point);
      st->samples.resize(opt.monte_carlo.samples);
      st->errors.resize(t.size());
      double sum = 0;
      for (int s = 0; s < opt.monte_carlo.samples; ++s) {
        for (int k = 0; k < t.size(); ++k) {
          st->errors[k] = opt.monte_carlo.distribution == MonteCarloOptions::Distribution::kUniform
                              ? rng.Uniform(-t[k], t[k])
                              : rng.Normal() * t[k] / 3.0;
        }
        const double e = error_of(st->errors).norm();
        st->samples[s] = e;
        sum += e;
      }
      rec->mc_mean = sum / opt.monte_carlo.samples;
      rec->mc_max = *std::max_element(st->samples.begin(), st->samples.end());
      rec->mc_percentile = Percentile(&st->samples, opt.monte_carlo.percentile);
    }
  }
  if (in.covariance.size()) {
    Eigen::Matrix3d c;
    if (in.covariance.rows() == g.cols()) {
      c = g * in.covariance * g.transpose();
    } else {
      // [G | ∂P/∂ξ_1 … ∂P/∂ξ_C]: the camera-pose corrections enter through the triangulation.
      st->extended.resize(3, in.covariance.cols());
      st->extended.leftCols(g.cols()) = g;
      for (int cam = 0; cam < head.num_cameras(); ++cam)
        st->extended.middleCols<6>(g.cols() + 6 * cam) = st->ws.triangulation_jacobians[cam];
      c = st->extended * in.covariance * st->extended.transpose();
    }
    rec->covariance_rms = std::sqrt(std::max(0.0, c.trace()));
  }
}

}  // namespace

const char* StudyModeName(StudyMode m) {
  switch (m) {
    case StudyMode::kPaper: return "paper";
    case StudyMode::kWorst: return "worst";
    case StudyMode::kStatistical: return "statistical";
  }
  return "?";
}

Coverage& Coverage::operator+=(const Coverage& o) {
  total += o.total, valid += o.valid, behind += o.behind, degenerate += o.degenerate;
  not_visible += o.not_visible, outside_depth += o.outside_depth;
  return *this;
}

void Coverage::Count(PointStatus s) {
  ++total;
  switch (s) {
    case PointStatus::kOk: ++valid; break;
    case PointStatus::kBehindCamera: ++behind; break;
    case PointStatus::kDegenerate: ++degenerate; break;
    case PointStatus::kNotVisible: ++not_visible; break;
    case PointStatus::kOutsideDepthRange: ++outside_depth; break;
  }
}

CoverageVerdict CheckCoverage(const Coverage& c, const SweepDomain& domain, const Head& head, double max_left_out) {
  CoverageVerdict v;
  const size_t left_out = c.total - c.valid;
  if (c.total == 0 || (left_out <= max_left_out * c.total && c.valid > 0)) return v;
  v.error = c.valid == 0;
  v.warning = !v.error;
  std::ostringstream os;
  os << (v.error ? "nothing evaluated" : "a large share of the study left out") << ": " << left_out << " of "
     << c.total << " study points (" << std::lround(100.0 * left_out / std::max<size_t>(1, c.total)) << " %) — "
     << c.degenerate << " degenerate (parallel rays or no gaze), " << c.behind << " behind a camera, "
     << c.not_visible << " outside the field of view, " << c.outside_depth << " outside the depth range";
  // Two cameras on one link at the same mount position share their centre in every
  // configuration: no baseline, whatever the study points (issue 16).
  std::string twins;
  for (int a = 0; a < head.num_cameras() && twins.empty(); ++a)
    for (int b = a + 1; b < head.num_cameras() && twins.empty(); ++b)
      if (head.cameras()[a].link == head.cameras()[b].link &&
          (head.cameras()[a].link_from_camera.translation() - head.cameras()[b].link_from_camera.translation()).norm() < 1e-9)
        twins = "'" + head.cameras()[a].name + "' and '" + head.cameras()[b].name + "'";
  if (head.num_cameras() < 2) {
    os << ". The head has " << head.num_cameras() << " camera(s): triangulation needs two or more";
  } else if (!twins.empty() && c.degenerate * 2 > left_out) {
    os << ". The centres of cameras " << twins << " coincide (the same link and mount position): there is no "
          "baseline, and no choice of study points can triangulate";
  } else if (c.degenerate * 2 > left_out && domain.point_kind == StudyPointKind::kImage) {
    os << ". The study uses the paper's image points (the same (u, v) in every camera), whose rays do not meet "
          "on a head with parallel or diverging optical axes: study task-space points instead (study "
          "'workspace_points' / 'workspace_grid' or 'gaze_distances'; flags --gaze_distances, --workspace_points)";
  } else if (c.degenerate * 2 > left_out) {
    os << ". The cameras' centres coincide or the rays are parallel: the head cannot triangulate these points";
  } else if (c.not_visible * 2 > left_out) {
    os << ". Widen the field of view or move the points into it";
  } else if (c.behind * 2 > left_out && domain.point_kind == StudyPointKind::kImage) {
    os << ". The image point's rays meet behind the cameras at these configurations (diverging optical axes, "
          "e.g. outward vergence)";
  } else if (c.behind * 2 > left_out) {
    os << ". The points lie behind the cameras at these configurations: check the points' frame (the base "
          "frame) and the cameras' mounts (the optical axis is +z)";
  }
  v.message = os.str();
  return v;
}

std::vector<DepthBin> DepthProfile(const SweepResult& r, double (*value)(const ConfigurationRecord&), int bins) {
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < r.records.size(); ++i)
    if (r.records.status(i) == PointStatus::kOk) lo = std::min(lo, r.records.Range(i)), hi = std::max(hi, r.records.Range(i));
  if (!(hi >= lo) || bins < 1) return {};
  std::vector<DepthBin> out(bins);
  const double width = (hi - lo) / bins;
  for (int b = 0; b < bins; ++b) {
    out[b].min_range = lo + b * width;
    out[b].max_range = b + 1 == bins ? hi : lo + (b + 1) * width;
  }
  for (size_t i = 0; i < r.records.size(); ++i) {
    if (r.records.status(i) != PointStatus::kOk) continue;
    const ConfigurationRecord rec = r.records[i];
    const int b = width > 0 ? std::min(bins - 1, static_cast<int>((rec.Range() - lo) / width)) : 0;
    DepthBin& bin = out[b];
    ++bin.count;
    const double a = value(rec);
    bin.max_abs = std::max(bin.max_abs, a);
    bin.max_rel = std::max(bin.max_rel, a / rec.Range());
  }
  return out;
}

double MetricMax(const ModeSummary& s, const SweepDomain& d) {
  switch (d.metric) {
    case ErrorMetric::kRelative: return s.max_rel;
    case ErrorMetric::kAbsolute: return s.max_abs;
    case ErrorMetric::kWorkingDistance: return s.max_abs / d.working_distance;
  }
  return s.max_rel;
}

size_t MetricArgmax(const ModeSummary& s, const SweepDomain& d) {
  return d.metric == ErrorMetric::kRelative ? s.argmax_rel : s.argmax_abs;
}

namespace {

// One half of a ModeSummary: the absolute (relative = false) or the relative statistics. The two
// halves are independent (their own values, maximum, mean and percentiles), so RunSweeps computes
// them on different threads; each is the same arithmetic, in the same order, as a whole summary.
// value(i): the quantity of record i.
template <typename Value>
void SummariseHalf(const SweepResult& r, const Value& value, bool relative, ModeSummary* s) {
  std::vector<double> v;
  v.reserve(r.coverage.valid);
  double best = -1, mean = 0;
  size_t argmax = 0;
  for (size_t i = 0; i < r.records.size(); ++i) {
    if (r.records.status(i) != PointStatus::kOk) continue;
    const double a = value(i), x = relative ? a / r.records.Range(i) : a;
    v.push_back(x);
    if (x > best) best = x, argmax = i;
  }
  (relative ? s->argmax_rel : s->argmax_abs) = argmax;
  if (v.empty()) return;
  for (double x : v) mean += x;
  (relative ? s->max_rel : s->max_abs) = best;
  (relative ? s->mean_rel : s->mean_abs) = mean / v.size();
  double* p = relative ? s->p_rel : s->p_abs;
  for (int k = 0; k < 4; ++k) p[k] = Percentile(&v, kSummaryPercentiles[k]);
}

}  // namespace

ModeSummary Summarise(const SweepResult& r, double (*value)(const ConfigurationRecord&)) {
  ModeSummary s;
  s.present = true;
  auto of = [&](size_t i) { return value(r.records[i]); };
  SummariseHalf(r, of, false, &s);
  SummariseHalf(r, of, true, &s);
  return s;
}

std::vector<SweepResult> RunSweeps(const Head& head, const SweepDomain& domain, const std::vector<SweepInput>& inputs,
                                   const SweepOptions& options, const SweepVisitor& visit) {
  const int n = head.num_errors();
  for (const SweepInput& input : inputs) {
    if (input.fixed_errors.size() && input.fixed_errors.size() != n)
      throw std::invalid_argument("fixed error vector has the wrong size");
    if (input.tolerances.size() && input.tolerances.size() != n)
      throw std::invalid_argument("tolerance vector has the wrong size");
    const int nm = n + 6 * head.num_cameras();
    if (input.covariance.size() && !((input.covariance.rows() == n || input.covariance.rows() == nm) &&
                                     input.covariance.cols() == input.covariance.rows()))
      throw std::invalid_argument("covariance has the wrong size");
    if (input.true_head && (input.true_head->num_links() != head.num_links() ||
                            input.true_head->num_cameras() != head.num_cameras() ||
                            input.true_head->num_joints() != head.num_joints()))
      throw std::invalid_argument("the real head does not have the nominal head's structure");
  }
  if (domain.NumPoints() == 0)
    throw std::invalid_argument(std::string("the study has no ") + StudyPointKindName(domain.point_kind) + " point");
  if (domain.base_joints.size() != head.num_joints())
    throw std::invalid_argument("the study's joint vector does not match the head");

  // The exact and eq20 models need the gradient only for worst signs, RSS and covariance.
  bool need_gradient = options.model == ErrorModel::kFirstOrder || static_cast<bool>(visit);
  for (const SweepInput& in : inputs) need_gradient = need_gradient || in.tolerances.size() || in.covariance.size();
  std::vector<SweepResult> results(inputs.size());
  const size_t total = domain.NumConfigurations() * domain.NumPoints();
  for (SweepResult& r : results) r.model = options.model;
  SweepWriter writer(total, domain.NumPoints(), inputs, options, &results);
  const std::vector<std::vector<double>> grid = domain.Grid();
  const int threads = ResolveThreads(options.threads);
  // Each worker builds its own state on first use: its buffers then come from that thread's heap
  // arena, not interleaved with another worker's (writes to neighbouring buffers of two threads
  // share cache lines: false sharing).
  std::vector<std::unique_ptr<ThreadState>> states(threads);
  ParallelFor(
      total, threads, 256,
      [&](size_t begin, size_t end, int thread) {
        if (!states[thread]) states[thread] = std::make_unique<ThreadState>(head, inputs.size());
        ThreadState* st = states[thread].get();
        for (size_t i = begin; i < end; ++i) {
          // P^N and G once per configuration, for every input and the visitor.
          Triangulation nominal;
          const PointStatus status = EvaluateNominal(head, domain, need_gradient, grid, i, st, &nominal);
          writer.StoreShared(i, status, nominal.point);
          if (visit && status == PointStatus::kOk) visit(thread, i, nominal, st->ws.gradient);
          for (size_t p = 0; p < inputs.size(); ++p) {
            ConfigurationRecord rec;
            Evaluate(head, domain, inputs[p], options, i, status, nominal, st, &rec);
            writer.Store(p, i, rec);
            st->coverage[p].Count(rec.status);
          }
        }
      },
      options.progress);

  // The coverage the workers counted (integers: their sum does not depend on the split).
  for (const std::unique_ptr<ThreadState>& st : states)
    if (st)
      for (size_t p = 0; p < inputs.size(); ++p) results[p].coverage += st->coverage[p];

  // The summaries, every half of every mode of every input a task of its own, on the sweep's
  // threads (profiled: serial, they were a fifth of a six-plan paper study's CPU, and most of
  // what kept two threads from halving a 20 ms sweep). Each task writes its own fields.
  // Each half reads only its own column (and status, P^N), not whole records.
  enum class Column { kFixed, kWorst, kRss, kMonteCarlo, kCovariance };
  struct Task {
    SweepResult* result;
    ModeSummary* summary;
    Column column;
    bool relative;
  };
  std::vector<Task> tasks;
  auto add = [&](SweepResult& r, ModeSummary& s, Column column) {
    s.present = true;  // here: the two halves' tasks write only their own fields
    for (bool relative : {false, true}) tasks.push_back({&r, &s, column, relative});
  };
  for (size_t p = 0; p < inputs.size(); ++p) {
    const SweepInput& input = inputs[p];
    SweepResult& result = results[p];
    if (input.fixed_errors.size() || input.true_head) add(result, result.fixed, Column::kFixed);
    if (input.tolerances.size()) {
      if (options.worst) add(result, result.worst, Column::kWorst);
      add(result, result.rss, Column::kRss);
      if (options.monte_carlo.samples > 0) add(result, result.monte_carlo, Column::kMonteCarlo);
    }
    if (input.covariance.size()) add(result, result.covariance, Column::kCovariance);
  }
  ParallelFor(tasks.size(), threads, 1, [&](size_t begin, size_t end, int) {
    for (size_t k = begin; k < end; ++k) {
      const Task& t = tasks[k];
      const RecordTable& rt = t.result->records;
      switch (t.column) {
        case Column::kFixed:
          SummariseHalf(*t.result, [&](size_t i) { return rt.fixed_error(i).norm(); }, t.relative, t.summary);
          break;
        case Column::kWorst:
          SummariseHalf(*t.result, [&](size_t i) { return rt.worst(i); }, t.relative, t.summary);
          break;
        case Column::kRss:
          SummariseHalf(*t.result, [&](size_t i) { return rt.rss(i); }, t.relative, t.summary);
          break;
        case Column::kMonteCarlo:
          SummariseHalf(*t.result, [&](size_t i) { return rt.mc_percentile(i); }, t.relative, t.summary);
          break;
        case Column::kCovariance:
          SummariseHalf(*t.result, [&](size_t i) { return rt.covariance_rms(i); }, t.relative, t.summary);
          break;
      }
    }
  });
  return results;
}

SweepResult RunSweep(const Head& head, const SweepDomain& domain, const SweepInput& input,
                     const SweepOptions& options) {
  return std::move(RunSweeps(head, domain, {input}, options).front());
}

}  // namespace avs
