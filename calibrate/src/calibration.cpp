#include "biax/calibrate/calibration.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include <ceres/ceres.h>
#include <spdlog/spdlog.h>

#include "biax/calibrate/surrogate.h"
#include "biax/common/error.h"

namespace biax::calibrate {
namespace {

// One surrogate residual component as a Ceres cost: r_k(u) with its exact gradient.
class SurrogateComponent final : public ceres::CostFunction {
 public:
  SurrogateComponent(const Surrogate* surrogate, int component) : s_(surrogate), k_(component) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(s_->dimension);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    Eigen::Map<const Eigen::VectorXd> u(parameters[0], s_->dimension);
    const Eigen::VectorXd z = (u - s_->center) / s_->scale;
    const int n = s_->dimension;
    // Same basis ordering as surrogate.cpp: 1, z_i, z_i z_j (i <= j).
    double value = s_->coefficients(0, k_);
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
    int row = 1;
    if (s_->degree >= 1)
      for (int i = 0; i < n; ++i, ++row) {
        value += s_->coefficients(row, k_) * z[i];
        grad[i] += s_->coefficients(row, k_);
      }
    if (s_->degree >= 2)
      for (int i = 0; i < n; ++i)
        for (int j = i; j < n; ++j, ++row) {
          const double c = s_->coefficients(row, k_);
          value += c * z[i] * z[j];
          grad[i] += c * z[j];
          grad[j] += c * z[i];
        }
    residuals[0] = value;
    if (jacobians && jacobians[0])
      for (int i = 0; i < n; ++i) jacobians[0][i] = grad[i] / s_->scale;
    return true;
  }

 private:
  const Surrogate* s_;
  int k_;
};

ceres::LossFunction* make_loss(Loss loss, double scale) {
  switch (loss) {
    case Loss::huber: return new ceres::HuberLoss(scale);
    case Loss::cauchy: return new ceres::CauchyLoss(scale);
    case Loss::soft_l1: return new ceres::SoftLOneLoss(scale);
    case Loss::none: break;
  }
  return nullptr;
}

// Integrated autocorrelation factor of a residual sequence: 1 + 2 sum of positive-lag
// autocorrelations, truncated at the first non-positive one. Neighbouring grid points of one
// curve share the same sample's fluctuations; treating them as independent would understate the
// uncertainty by about sqrt of this factor.
double correlation_factor(const Eigen::VectorXd& r) {
  const int m = static_cast<int>(r.size());
  if (m < 4) return 1.0;
  const double mean = r.mean();
  const Eigen::VectorXd d = r.array() - mean;
  const double c0 = d.squaredNorm() / m;
  if (c0 <= 0) return 1.0;
  double tau = 1.0;
  for (int lag = 1; lag < m / 2; ++lag) {
    double c = 0;
    for (int i = 0; i + lag < m; ++i) c += d[i] * d[i + lag];
    const double rho = c / (m * c0);
    if (rho <= 0) break;
    tau += 2.0 * rho;
  }
  return tau;
}

std::string format_parameters(const std::vector<double>& v) {
  std::string s;
  char buf[32];
  for (double x : v) {
    std::snprintf(buf, sizeof buf, "%s%.5g", s.empty() ? "" : ", ", x);
    s += buf;
  }
  return s;
}

struct DesignPoint {
  Eigen::VectorXd u;
  Eigen::VectorXd residuals;
  double cost = 0;
  int packing = 0;  // 0: the calibration's own; k: seed + 7919 k (ensemble design)
};

class Calibrator {
 public:
  Calibrator(const std::vector<GridCurves>& experiments, const ModelRun& model, const CalibrationOptions& options,
             const RunStore* store, const ReplicateRun* replicates)
      : experiments_(experiments), model_(model), o_(options), store_(store), replicates_(replicates),
        n_(static_cast<int>(options.parameters.size())) {
    design_budget_ = o_.max_runs - (use_replicates() ? o_.packing_replicates : 0);
    lower_.resize(n_);
    upper_.resize(n_);
    for (int i = 0; i < n_; ++i) {
      lower_[i] = std::log(o_.parameters[static_cast<std::size_t>(i)].lower);
      upper_[i] = std::log(o_.parameters[static_cast<std::size_t>(i)].upper);
    }
  }

  // The confirming run at the surrogate's optimum and, when a second run fits in the parallel
  // slots and the budget, a stencil run one local scale beside it (alternating sides and cycling
  // through the parameters), so each iteration adds slope information near the optimum, not
  // just one more noisy point on it.
  std::vector<Eigen::VectorXd> confirmation_points(const Eigen::VectorXd& optimum, int iteration) const {
    std::vector<Eigen::VectorXd> points{optimum};
    const int remaining = design_budget_ - static_cast<int>(summary_.runs.size());
    if (o_.parallel_runs >= 2 && remaining >= 2) {
      Eigen::VectorXd side = optimum;
      const int axis = (iteration - 1) % n_;
      const double sign = (iteration % 2 == 1) ? 1.0 : -1.0;
      side[axis] = std::clamp(side[axis] + sign * local_scale_, lower_[axis], upper_[axis]);
      if ((side - optimum).norm() > 1e-12) points.push_back(side);
    }
    return points;
  }

  CalibrationSummary run() {
    local_scale_ = 0.5 * std::log(o_.initial_spread);
    for (const auto& p : o_.parameters) summary_.names.push_back(p.name);
    Eigen::VectorXd estimate(n_);
    for (int i = 0; i < n_; ++i) estimate[i] = std::log(o_.parameters[static_cast<std::size_t>(i)].initial);

    evaluate(initial_design(estimate), 0);
    if (static_cast<int>(design_.size()) < 2)
      throw Error("calibration: only " + std::to_string(design_.size()) +
                  " of the initial design runs succeeded; at least 2 are needed to fit a surrogate (see the failed runs above)");

    // Start from the best run measured so far.
    estimate = best_design_point();
    Eigen::VectorXd previous = estimate;
    for (int iteration = 1;; ++iteration) {
      IterationRecord record;
      record.iteration = iteration;
      const Eigen::VectorXd optimum = solve_surrogate(estimate, record);
      double relative_step = 0;
      for (int i = 0; i < n_; ++i) relative_step = std::max(relative_step, std::abs(std::exp(optimum[i] - previous[i]) - 1.0));
      record.relative_step = relative_step;
      record.runs_so_far = static_cast<int>(summary_.runs.size());
      summary_.iterations.push_back(record);
      summary_.estimate = record.estimate;
      summary_.sigma = record.sigma;
      spdlog::info("calibration iteration {}: {} = {} (step {:.3g} %, {} runs)", iteration, summary_.names.front(),
                   format_parameters(record.estimate), 100 * relative_step, record.runs_so_far);
      previous = optimum;
      estimate = optimum;
      // An ensemble design is not done before each packing has the runs of its own optimum
      // (ensemble_spread): until then its estimate rests on one or two runs of some packings, and
      // the packing part of sigma would be missing (bench/README.md, the ensemble design).
      const bool ensemble_complete = o_.packings <= 1 || min_runs_per_packing() >= basis_size(n_, 2);
      if (iteration > 1 && relative_step < o_.tolerance && inside_design(optimum) && ensemble_complete) {
        summary_.converged = true;
        summary_.termination = "converged: the estimate moved by " + format_percent(relative_step) +
                               " < tolerance " + format_percent(o_.tolerance);
        break;
      }
      if (already_in_design(optimum) && ensemble_complete) {
        summary_.converged = true;
        summary_.termination = "converged: the surrogate optimum coincides with a run already in the design";
        break;
      }
      if (static_cast<int>(summary_.runs.size()) >= design_budget_) {
        summary_.termination = "run budget of " + std::to_string(design_budget_) +
                               " spent before convergence (last step " + format_percent(relative_step) +
                               "); raise calibration.max_runs — finished runs are reused";
        break;
      }
      evaluate(confirmation_points(optimum, iteration), iteration);
      // The next surrogate may be more local: the stencil halves each iteration, down to a few
      // times the tolerance (below that, runs differ by their noise only). An ensemble design
      // stops at +-20 %: each packing's own optimum (ensemble_spread) is a quadratic through its
      // few runs, which must stay apart, or the optimum is pinned inside them and the packings'
      // spread comes out too small (bench/README.md).
      const double floor = o_.packings > 1 ? std::log(1.2) : 4.0 * std::log1p(o_.tolerance);
      local_scale_ = std::max(0.5 * local_scale_, floor);
    }
    for (int i = 0; i < n_; ++i) {
      const double margin = 1e-3;
      if (std::log(summary_.estimate[static_cast<std::size_t>(i)]) < lower_[i] + margin ||
          std::log(summary_.estimate[static_cast<std::size_t>(i)]) > upper_[i] - margin)
        summary_.at_bound = true;
    }
    if (summary_.at_bound) summary_.termination += " (an estimate sits at its bound: widen the bounds)";
    jackknife(best_estimate_u());
    summary_.sigma_fit = summary_.sigma;
    if (o_.packings > 1) ensemble_spread(best_estimate_u());
    if (use_replicates()) packing_spread();
    return summary_;
  }

 private:
  int min_runs_per_packing() const {
    std::vector<int> count(static_cast<std::size_t>(std::max(1, o_.packings)), 0);
    for (const auto& d : design_)
      if (d.packing >= 0 && d.packing < o_.packings) ++count[static_cast<std::size_t>(d.packing)];
    return *std::min_element(count.begin(), count.end());
  }

  static std::string format_percent(double fraction) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g %%", 100 * fraction);
    return buf;
  }

  std::vector<Eigen::VectorXd> initial_design(const Eigen::VectorXd& center) const {
    // One parameter: centre and +/- k steps of log(spread); several: centre and +/- one step
    // along each axis, as many as initial_design_runs allows (at least 2n+1 for a quadratic).
    const double step = std::log(o_.initial_spread);
    std::vector<Eigen::VectorXd> points{center};
    for (int k = 1; static_cast<int>(points.size()) < std::max(o_.initial_design_runs, 2); ++k)
      for (int i = 0; i < n_ && static_cast<int>(points.size()) < std::max(o_.initial_design_runs, 2); ++i)
        for (int sign : {-1, 1}) {
          if (static_cast<int>(points.size()) >= std::max(o_.initial_design_runs, 2)) break;
          Eigen::VectorXd u = center;
          u[i] = std::clamp(u[i] + sign * k * step, lower_[i], upper_[i]);
          points.push_back(u);
        }
    return points;
  }

  std::vector<double> natural(const Eigen::VectorXd& u) const {
    std::vector<double> p(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) p[static_cast<std::size_t>(i)] = std::exp(u[i]);
    return p;
  }

  bool already_in_design(const Eigen::VectorXd& u) const {
    for (const auto& d : design_)
      if ((d.u - u).cwiseAbs().maxCoeff() < 1e-9) return true;
    return false;
  }

  // True when u lies within the span of the design in every parameter: an optimum outside it is
  // an extrapolation of the surrogate and needs a run there before it can be trusted.
  bool inside_design(const Eigen::VectorXd& u) const {
    const double slack = 1e-6;
    for (int i = 0; i < n_; ++i) {
      double lo = design_.front().u[i], hi = lo;
      for (const auto& d : design_) {
        lo = std::min(lo, d.u[i]);
        hi = std::max(hi, d.u[i]);
      }
      if (u[i] < lo - slack || u[i] > hi + slack) return false;
    }
    return true;
  }

  Eigen::VectorXd best_design_point() const {
    const DesignPoint* best = &design_.front();
    for (const auto& d : design_)
      if (d.cost < best->cost) best = &d;
    return best->u;
  }

  bool use_replicates() const { return replicates_ && o_.packings == 1 && o_.packing_replicates > 0; }

  Eigen::VectorXd best_estimate_u() const {
    Eigen::VectorXd u(n_);
    for (int i = 0; i < n_; ++i) u[i] = std::log(summary_.estimate[static_cast<std::size_t>(i)]);
    return u;
  }

  // Keeps the full design's surrogate state (what solve_surrogate replaces) while refits on parts
  // of the design run, and puts it back when it goes out of scope.
  class SurrogateSnapshot {
   public:
    explicit SurrogateSnapshot(Calibrator& c)
        : c_(c), design_(c.design_), surrogate_(c.surrogate_), weights_(c.weights_), lo_(c.trust_lo_), hi_(c.trust_hi_),
          local_scale_(c.local_scale_), residual_scale_(c.summary_.residual_scale),
          residual_count_(c.summary_.residual_count) {}
    ~SurrogateSnapshot() {
      c_.design_ = design_;
      c_.surrogate_ = surrogate_;
      c_.weights_ = weights_, c_.trust_lo_ = lo_, c_.trust_hi_ = hi_;
      c_.local_scale_ = local_scale_;
      c_.summary_.residual_scale = residual_scale_;
      c_.summary_.residual_count = residual_count_;
    }
    const std::vector<DesignPoint>& design() const { return design_; }

   private:
    Calibrator& c_;
    const std::vector<DesignPoint> design_;
    const Surrogate surrogate_;
    const Eigen::VectorXd weights_, lo_, hi_;
    const double local_scale_, residual_scale_;
    const int residual_count_;
  };

  // The surrogate optimum from `estimate` with only `runs` in the design (inside a snapshot).
  Eigen::VectorXd optimum_of(std::vector<DesignPoint> runs, const Eigen::VectorXd& estimate) {
    design_ = std::move(runs);
    IterationRecord scratch;
    return solve_surrogate(estimate, scratch);
  }

  // Sum over the optima of the squared deviations from their mean, per parameter.
  Eigen::VectorXd squared_deviations(const std::vector<Eigen::VectorXd>& optima) const {
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(n_);
    for (const auto& o : optima) mean += o;
    mean /= static_cast<double>(optima.size());
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(n_);
    for (const auto& o : optima) sum += (o - mean).cwiseAbs2();
    return sum;
  }

  // Student's t quantile at p = 0.841345 (the normal distribution's 1 sigma) for `dof` degrees of
  // freedom: tabulated to 1e-4 up to 10 (dof 1 is tan(pi (p - 1/2)) = 1.8373), then
  // 1 + 1/(2 dof) + 0.3/dof^2, within 0.1 % beyond 10.
  static double student_t_one_sigma(int dof) {
    static constexpr double kTable[] = {1.8373, 1.3213, 1.1969, 1.1416, 1.1105, 1.0906, 1.0767, 1.0665, 1.0587, 1.0526};
    if (dof < 1) return kTable[0];
    if (dof <= 10) return kTable[dof - 1];
    return 1 + 0.5 / dof + 0.3 / (static_cast<double>(dof) * dof);
  }

  // The packing part of sigma from its standard deviation in u, added in quadrature to the fit's
  // (replicates), or the larger of the two (ensemble). In an ensemble each packing's optimum
  // carries its runs' noise, and the fit's covariance, scaled by residuals that hold the
  // packings' scatter, sees that scatter too: adding them counts it twice. But a spread from 4
  // packings can come out small by chance, so the fit's sigma stays as a floor (bench/README.md
  // has the cases).
  void add_packing_sigma(const Eigen::VectorXd& packing_sd_u, bool ensemble = false) {
    summary_.sigma_packing.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) {
      const auto I = static_cast<std::size_t>(i);
      const double packing_u = packing_sd_u[i];
      const double fit_u = summary_.sigma_fit[I] / summary_.estimate[I];
      summary_.sigma_packing[I] = summary_.estimate[I] * packing_u;
      summary_.sigma[I] = summary_.estimate[I] * (ensemble ? std::max(fit_u, packing_u) : std::sqrt(fit_u * fit_u + packing_u * packing_u));
    }
  }

  // Leave-one-out (jackknife) spread of the surrogate's optimum over the design runs: how much
  // the estimate rests on the chaotic noise of single runs near it, which the covariance on the
  // surrogate (a smooth fit through them) does not see. The fit's sigma becomes the larger of the
  // two (both estimate the same noise; the jackknife also sees the surrogate's own error).
  void jackknife(const Eigen::VectorXd& estimate) {
    const int points = static_cast<int>(design_.size());
    if (points <= basis_size(n_, 2) + 1) return;  // too few runs to leave one out
    std::vector<Eigen::VectorXd> optima;
    {
      const SurrogateSnapshot full(*this);
      for (int i = 0; i < points; ++i) {
        std::vector<DesignPoint> others;
        for (int j = 0; j < points; ++j)
          if (j != i) others.push_back(full.design()[static_cast<std::size_t>(j)]);
        optima.push_back(optimum_of(std::move(others), estimate));
      }
    }
    Eigen::VectorXd var = squared_deviations(optima);
    var *= (points - 1.0) / points;
    summary_.sigma_jackknife.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) {
      const auto I = static_cast<std::size_t>(i);
      summary_.sigma_jackknife[I] = summary_.estimate[I] * std::sqrt(var[i]);
      summary_.sigma[I] = std::max(summary_.sigma[I], summary_.sigma_jackknife[I]);
    }
  }

  // Ensemble design: each packing's own optimum, from a surrogate of its runs alone, and their
  // spread. The experiment is one more packing, so its deviation from the typical packing is of
  // that size: the packing part of sigma (add_packing_sigma; unlike the replicates' offset model
  // this sees that each packing also answers to G differently).
  void ensemble_spread(const Eigen::VectorXd& estimate) {
    std::vector<Eigen::VectorXd> optima;
    {
      const SurrogateSnapshot full(*this);
      for (int k = 0; k < o_.packings; ++k) {
        std::vector<DesignPoint> own;
        for (const auto& d : full.design())
          if (d.packing == k) own.push_back(d);
        if (static_cast<int>(own.size()) < basis_size(n_, 2)) continue;  // too few runs for its own quadratic
        // Wide kernel: a packing has few runs, spread over the whole design.
        local_scale_ = std::log(o_.initial_spread);
        optima.push_back(optimum_of(std::move(own), estimate));
        std::vector<double> implied = natural(optima.back());
        summary_.replicate_estimates.push_back(implied);
        spdlog::info("packing {} alone: {} = {}", k, summary_.names.front(), format_parameters(implied));
      }
    }
    if (optima.size() < 2) return;
    Eigen::VectorXd var = squared_deviations(optima);
    const double k = static_cast<double>(optima.size());
    var /= k - 1;  // sample variance: a few packings
    // The experiment is a new packing: the 1-sigma prediction interval for one more draw from K,
    // s * sqrt(1 + 1/K) * t, with t Student's quantile for K - 1 degrees of freedom at the
    // probability of a normal 1 sigma (0.8413): a spread from 3-4 packings is itself uncertain.
    add_packing_sigma(var.cwiseSqrt() * (std::sqrt(1 + 1 / k) * student_t_one_sigma(static_cast<int>(k) - 1)), true);
  }

  // The replicate packings at the estimate and the spread of u* they imply (calibration.h).
  void packing_spread() {
    const int m = surrogate_.residual_count();
    const Eigen::VectorXd u = best_estimate_u();
    // The weighted surrogate (solve_surrogate applied the noise weights) at u*.
    const Eigen::VectorXd r0 = surrogate_.evaluate(u);
    std::vector<Request> requests;
    for (int k = 1; k <= o_.packing_replicates; ++k) requests.push_back({u, k});
    const int iteration = summary_.iterations.empty() ? 0 : summary_.iterations.back().iteration;
    Eigen::VectorXd sum_sq = Eigen::VectorXd::Zero(n_);
    int used = 0;
    for (PointResult& p : run_points(requests, iteration)) {
      if (p.record.status == "ok" && static_cast<int>(p.residuals.size()) != m)
        p.record.status = "failed: residuals of a different length";
      if (p.record.status == "ok") {
        const Eigen::VectorXd rk = Eigen::Map<const Eigen::VectorXd>(p.residuals.data(), m).cwiseProduct(weights_);
        p.record.cost = 0.5 * rk.squaredNorm();
        // This packing's residuals as the surrogate's plus its offset r_k - r_0 (the packing moves
        // the curves, G moves them the same way on every packing): the optimum of that surrogate,
        // with the robust loss and the trust region of the fit itself.
        Surrogate offset = surrogate_;
        offset.coefficients.row(0) += (rk - r0).transpose();  // basis function 0 is the constant 1
        Eigen::VectorXd uk = u;
        ceres::Problem problem(problem_options());
        double cost = 0;
        minimise(offset, problem, uk, cost);
        const Eigen::VectorXd shift = uk - u;
        sum_sq += shift.cwiseProduct(shift);
        ++used;
        std::vector<double> implied(static_cast<std::size_t>(n_));
        for (int i = 0; i < n_; ++i) implied[static_cast<std::size_t>(i)] = std::exp(u[i] + shift[i]);
        summary_.replicate_estimates.push_back(implied);
        spdlog::info("packing replicate {}: implies {} = {}", p.record.replicate, summary_.names.front(),
                     format_parameters(implied));
      } else {
        spdlog::warn("packing replicate {} {}", p.record.replicate, p.record.status);
      }
      summary_.runs.push_back(p.record);
    }
    if (used == 0) return;
    add_packing_sigma((sum_sq / used).cwiseSqrt());
  }

  struct Request {
    Eigen::VectorXd u;
    int replicate = 0;  // 0: the calibration's packing
  };
  struct PointResult {
    RunRecord record;               // index, iteration, parameters, replicate, reused, seconds, status
    std::vector<double> residuals;  // all experiments, in order (when status is ok)
  };

  // Runs every request for every experiment, `parallel_runs` at a time, reusing stored runs.
  std::vector<PointResult> run_points(const std::vector<Request>& requests, int iteration) {
    struct Job {
      std::size_t point, experiment;
      GridCurves curves;
      std::string error;
      bool reused = false;
      double seconds = 0;
    };
    std::vector<Job> jobs;
    for (std::size_t p = 0; p < requests.size(); ++p)
      for (std::size_t e = 0; e < experiments_.size(); ++e) jobs.push_back({p, e, {}, {}, false, 0});
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
      for (std::size_t j; (j = next.fetch_add(1)) < jobs.size();) {
        Job& job = jobs[j];
        const int replicate = requests[job.point].replicate;
        const std::vector<double> parameters = natural(requests[job.point].u);
        const auto start = std::chrono::steady_clock::now();
        try {
          if (store_) {
            if (auto stored = store_->load(parameters, job.experiment, replicate)) {
              job.curves = std::move(*stored);
              job.reused = true;
              continue;
            }
          }
          job.curves = replicate == 0 ? model_(parameters, job.experiment)
                                      : (*replicates_)(parameters, job.experiment, replicate);
          job.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          if (store_) store_->save(parameters, job.experiment, job.curves, job.seconds, replicate);
        } catch (const std::exception& e) {
          job.error = e.what();
        }
      }
    };
    const int threads = std::max(1, std::min<int>(o_.parallel_runs, static_cast<int>(jobs.size())));
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();

    std::vector<PointResult> results(requests.size());
    for (std::size_t p = 0; p < requests.size(); ++p) {
      RunRecord& record = results[p].record;
      record.index = static_cast<int>(summary_.runs.size() + p);
      record.iteration = iteration;
      record.parameters = natural(requests[p].u);
      record.replicate = requests[p].replicate;
      record.reused = true;
      for (const Job& job : jobs) {
        if (job.point != p) continue;
        record.seconds += job.seconds;
        record.reused = record.reused && job.reused;
        if (!job.error.empty()) {
          record.status = "failed: " + job.error;
          continue;
        }
        const auto r = residual_vector(job.curves, experiments_[job.experiment], o_.residual);
        results[p].residuals.insert(results[p].residuals.end(), r.begin(), r.end());
      }
    }
    return results;
  }

  // Runs every point on the packing assign_packings gives it and adds the successful ones to the
  // design.
  void evaluate(const std::vector<Eigen::VectorXd>& points, int iteration) {
    std::vector<Request> requests;
    const std::vector<int> packing = assign_packings(points);
    for (std::size_t i = 0; i < points.size(); ++i) requests.push_back({points[i], packing[i]});
    std::vector<PointResult> results = run_points(requests, iteration);
    for (std::size_t i = 0; i < results.size(); ++i) {
      PointResult& p = results[i];
      if (p.record.status == "ok") {
        DesignPoint d;
        d.u = requests[i].u;
        d.packing = requests[i].replicate;
        d.residuals = Eigen::Map<const Eigen::VectorXd>(p.residuals.data(), static_cast<Eigen::Index>(p.residuals.size()));
        d.cost = 0.5 * d.residuals.squaredNorm();
        p.record.cost = d.cost;
        design_.push_back(std::move(d));
      } else {
        spdlog::warn("calibration run {} at {} {}", p.record.index, format_parameters(p.record.parameters), p.record.status);
      }
      summary_.runs.push_back(p.record);
    }
  }

  // Weights 1/sqrt(1 + v_k) of the residual components, v_k the model's own run-to-run scatter
  // at component k (in units of the measurement variance): the kernel-weighted lack of fit of
  // the surrogate over the design runs, corrected for the fitted coefficients, and smoothed over
  // neighbouring grid points of the same curve (a few runs cannot estimate it point by point).
  // A DEM run's curves are smooth in G while the packing deforms affinely and turn chaotic past
  // the peak; without this the chaotic points, whose differences between runs carry no
  // information on G, would dominate the fit. With no more runs than coefficients the scatter is
  // not estimable and every weight is 1.
  Eigen::VectorXd noise_weights(const std::vector<Eigen::VectorXd>& us, const std::vector<Eigen::VectorXd>& rs,
                                const Eigen::VectorXd& around, double bandwidth) const {
    const int m = surrogate_.residual_count();
    Eigen::VectorXd weights = Eigen::VectorXd::Ones(m);
    const int points = static_cast<int>(us.size());
    const int p = basis_size(n_, surrogate_.degree);
    if (points <= p) return weights;
    Eigen::VectorXd lack = Eigen::VectorXd::Zero(m);
    double weight_sum = 0;
    for (int i = 0; i < points; ++i) {
      const double w = std::exp(-0.5 * (us[static_cast<std::size_t>(i)] - around).squaredNorm() / (bandwidth * bandwidth));
      const Eigen::VectorXd e = rs[static_cast<std::size_t>(i)] - surrogate_.evaluate(us[static_cast<std::size_t>(i)]);
      lack += w * e.cwiseProduct(e);
      weight_sum += w;
    }
    if (weight_sum <= 0) return weights;
    const Eigen::VectorXd v = lack / weight_sum * (static_cast<double>(points) / (points - p));
    // Smooth within each curve: blocks of the grid length, a window of +/- 4 points.
    const int block = experiments_.empty() ? m : static_cast<int>(experiments_.front().eps_s.size());
    constexpr int kHalfWindow = 4;
    for (int k = 0; k < m; ++k) {
      const int start = block > 0 && m % block == 0 ? (k / block) * block : 0;
      const int end = block > 0 && m % block == 0 ? start + block : m;
      double sum = 0;
      int count = 0;
      for (int j = std::max(start, k - kHalfWindow); j < std::min(end, k + kHalfWindow + 1); ++j, ++count) sum += v[j];
      weights[k] = 1.0 / std::sqrt(1.0 + sum / std::max(count, 1));
    }
    return weights;
  }

  static ceres::Problem::Options problem_options() {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    o.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    return o;
  }

  // Ceres on the robust cost of `surrogate` from u (in place), within the trust region.
  void minimise(const Surrogate& surrogate, ceres::Problem& problem, Eigen::VectorXd& u, double& final_cost) const {
    for (int c = 0; c < surrogate.residual_count(); ++c)
      problem.AddResidualBlock(new SurrogateComponent(&surrogate, c), make_loss(o_.loss, o_.loss_scale), u.data());
    for (int i = 0; i < n_; ++i) {
      problem.SetParameterLowerBound(u.data(), i, trust_lo_[i]);
      problem.SetParameterUpperBound(u.data(), i, trust_hi_[i]);
    }
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::DENSE_QR;
    solver_options.max_num_iterations = 200;
    solver_options.function_tolerance = 1e-12;
    solver_options.parameter_tolerance = 1e-12;
    solver_options.logging_type = ceres::SILENT;
    ceres::Solver::Summary solver_summary;
    ceres::Solve(solver_options, &problem, &solver_summary);
    final_cost = solver_summary.final_cost;
  }

  Eigen::VectorXd solve_surrogate(const Eigen::VectorXd& around, IterationRecord& record) {
    // Bandwidth: wide enough that the quadratic's basis (p points) carries weight >= ~0.8, so
    // the fit is local around the estimate and far runs of the first design stop biasing it;
    // but never below half the first design's step: DEM runs a few percent apart in G differ
    // mostly by their chaotic noise, and a quadratic through close runs interpolates that noise
    // into a curvature (and a sigma) that mean nothing.
    const int p = basis_size(n_, 2);
    std::vector<double> distances;
    for (const auto& d : design_) distances.push_back((d.u - around).norm());
    std::sort(distances.begin(), distances.end());
    const std::size_t k = std::min<std::size_t>(distances.size() - 1, static_cast<std::size_t>(p - 1));
    const double bandwidth = std::max(local_scale_, 1.5 * distances[k]);
    std::vector<Eigen::VectorXd> us, rs;
    for (const auto& d : design_) {
      us.push_back(d.u);
      rs.push_back(d.residuals);
    }
    surrogate_ = fit_surrogate(us, rs, around, bandwidth);
    record.surrogate_degree = surrogate_.degree;
    const Eigen::VectorXd weights = noise_weights(us, rs, around, bandwidth);
    weights_ = weights;
    // Residual k becomes r_k / sqrt(1 + v_k): the surrogate is linear in its coefficients.
    for (int c = 0; c < surrogate_.residual_count(); ++c) surrogate_.coefficients.col(c) *= weights[c];

    // Trust region: the design's span plus one initial step, within the user's bounds.
    const double step = std::log(o_.initial_spread);
    Eigen::VectorXd lo = us.front(), hi = us.front();
    for (const auto& u : us) {
      lo = lo.cwiseMin(u);
      hi = hi.cwiseMax(u);
    }
    Eigen::VectorXd u = around;
    trust_lo_.resize(n_);
    trust_hi_.resize(n_);
    for (int i = 0; i < n_; ++i) {
      trust_lo_[i] = std::max(lower_[i], lo[i] - step);
      trust_hi_[i] = std::min(upper_[i], hi[i] + step);
    }
    ceres::Problem problem(problem_options());
    const int m = surrogate_.residual_count();
    minimise(surrogate_, problem, u, record.surrogate_cost);

    // Covariance of u on the surrogate (J^T J)^-1, scaled by the residual variance and the
    // residuals' correlation along the grid.
    // The residual variance: the surrogate's residuals at u* average the runs' noise away, so
    // the real run nearest u* (its own noise included) sets the scale when it is larger; the
    // correlation factor is taken from the same residuals.
    Eigen::VectorXd r = surrogate_.evaluate(u);
    const DesignPoint* nearest = &design_.front();
    for (const auto& d : design_)
      if ((d.u - u).norm() < (nearest->u - u).norm()) nearest = &d;
    const Eigen::VectorXd nearest_weighted = nearest->residuals.cwiseProduct(weights);
    if (nearest_weighted.squaredNorm() > r.squaredNorm()) r = nearest_weighted;
    const double dof = std::max(1, m - n_);
    // Scaled up when the residuals exceed the stated measurement uncertainties (a Birge ratio
    // above 1: the model or the sample differs from the experiment by more than the noise), never
    // down: residuals below the stated uncertainty mean the fit is as good as the data can tell,
    // not that the data are more precise than the user said.
    const double variance_factor = std::max(r.squaredNorm() / dof, 1.0) * correlation_factor(r);
    summary_.residual_scale = std::sqrt(variance_factor);
    summary_.residual_count = m;
    std::vector<double> sigma_u(static_cast<std::size_t>(n_), std::numeric_limits<double>::quiet_NaN());
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    covariance_options.null_space_rank = -1;
    ceres::Covariance covariance(covariance_options);
    std::vector<std::pair<const double*, const double*>> blocks{{u.data(), u.data()}};
    if (covariance.Compute(blocks, &problem)) {
      Eigen::MatrixXd cov(n_, n_);
      covariance.GetCovarianceBlock(u.data(), u.data(), cov.data());
      for (int i = 0; i < n_; ++i) sigma_u[static_cast<std::size_t>(i)] = std::sqrt(std::max(0.0, cov(i, i) * variance_factor));
    }
    record.estimate = natural(u);
    record.sigma.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i)
      record.sigma[static_cast<std::size_t>(i)] = record.estimate[static_cast<std::size_t>(i)] * sigma_u[static_cast<std::size_t>(i)];
    return u;
  }

  const std::vector<GridCurves>& experiments_;
  const ModelRun& model_;
  const CalibrationOptions& o_;
  const RunStore* store_;
  const ReplicateRun* replicates_;
  int n_;
  int design_budget_ = 0;  // max_runs less the replicate runs
  // Per packing, the points of the design runs requested on it (failed ones included).
  std::vector<std::vector<Eigen::VectorXd>> requested_by_packing_;

  // The packings of a batch of design runs (0: the calibration's own). Runs are handed out one at
  // a time to the packings with the fewest so far (so every packing gets its share), each to the
  // packing whose span of runs in u it widens most (then: whose runs lie farthest from it), so
  // that every packing's runs spread over G and its own quadratic (ensemble_spread) is
  // determined. (Plain cycling gave, with 4 packings and runs requested in pairs, one packing
  // only optima, which converge onto each other.) Deterministic, so a resumed calibration
  // requests the same runs.
  std::vector<int> assign_packings(const std::vector<Eigen::VectorXd>& points) {
    const std::size_t count = static_cast<std::size_t>(std::max(1, o_.packings));
    if (requested_by_packing_.size() != count) requested_by_packing_.assign(count, {});
    std::vector<int> out(points.size(), 0);
    std::vector<char> done(points.size(), 0);
    for (std::size_t assigned = 0; assigned < points.size(); ++assigned) {
      std::size_t fewest = SIZE_MAX;
      for (const auto& runs : requested_by_packing_) fewest = std::min(fewest, runs.size());
      std::size_t best_point = 0, best_packing = 0;
      double best_gain = -1, best_distance = -1;
      for (std::size_t k = 0; k < count; ++k) {
        const auto& runs = requested_by_packing_[k];
        if (runs.size() != fewest) continue;
        for (std::size_t i = 0; i < points.size(); ++i) {
          if (done[i]) continue;
          double gain = std::numeric_limits<double>::infinity(), distance = gain;
          if (!runs.empty()) {
            gain = 0;
            for (int d = 0; d < n_; ++d) {
              double lo = runs.front()[d], hi = lo;
              for (const auto& v : runs) lo = std::min(lo, v[d]), hi = std::max(hi, v[d]);
              gain += std::max(0.0, points[i][d] - hi) + std::max(0.0, lo - points[i][d]);
            }
            for (const auto& v : runs) distance = std::min(distance, (v - points[i]).norm());
          }
          if (gain > best_gain || (gain == best_gain && distance > best_distance)) {
            best_gain = gain, best_distance = distance, best_point = i, best_packing = k;
          }
        }
      }
      done[best_point] = 1;
      out[best_point] = static_cast<int>(best_packing);
      requested_by_packing_[best_packing].push_back(points[best_point]);
    }
    return out;
  }
  Eigen::VectorXd weights_;  // the last surrogate's residual weights
  Eigen::VectorXd trust_lo_, trust_hi_;  // the last surrogate solve's trust region (u)
  Eigen::VectorXd lower_, upper_;
  std::vector<DesignPoint> design_;
  Surrogate surrogate_;
  // Scale (in u) of the current local design: the kernel's smallest bandwidth and the offset of
  // the stencil run beside each confirming run. Starts at half the first design's step.
  double local_scale_ = 0;
  CalibrationSummary summary_;
};

}  // namespace

std::vector<std::string> loss_names() {
  std::vector<std::string> out;
  for (const auto& l : kLossNames) out.emplace_back(l.name);
  return out;
}

const char* loss_name(Loss loss) {
  for (const auto& l : kLossNames)
    if (l.loss == loss) return l.name;
  return "";
}

Loss loss_from_name(const std::string& name, const std::string& where) {
  std::string list;
  for (const auto& l : kLossNames) {
    if (name == l.name) return l.loss;
    list += (list.empty() ? "" : ", ") + std::string(l.name);
  }
  throw Error(where + ": expected one of " + list + ", got '" + name + "'");
}

void CalibrationOptions::validate() const {
  if (parameters.empty()) throw Error("calibration: parameters: expected at least one parameter to fit");
  for (const auto& p : parameters) {
    const std::string where = "calibration: parameter '" + p.name + "'";
    if (!(p.lower > 0) || !(p.upper > p.lower))
      throw Error(where + ": expected 0 < lower < upper (the fit is in log space)");
    if (!(p.initial >= p.lower && p.initial <= p.upper))
      throw Error(where + ": initial: expected a value within [lower, upper]");
  }
  if (initial_design_runs < 2) throw Error("calibration: initial_design_runs: expected at least 2");
  if (!(initial_spread > 1)) throw Error("calibration: initial_spread: expected a factor > 1");
  if (packing_replicates < 0) throw Error("calibration: packing_replicates: expected 0 or more");
  if (packings < 1) throw Error("calibration: packings: expected 1 or more");
  // Each packing's own optimum is a quadratic through its runs.
  const int per_packing = basis_size(static_cast<int>(parameters.size()), 2);
  if (packings > 1 && max_runs < packings * per_packing)
    throw Error("calibration: max_runs: expected at least " + std::to_string(packings * per_packing) + " (" +
                std::to_string(per_packing) + " runs for each of calibration.packings = " + std::to_string(packings) +
                ": each packing's own optimum needs them)");
  if (max_runs < initial_design_runs)
    throw Error("calibration: max_runs: expected at least initial_design_runs (" + std::to_string(initial_design_runs) + ")");
  if (!(tolerance > 0)) throw Error("calibration: tolerance: expected a positive fraction");
  if (parallel_runs < 1) throw Error("calibration: parallel_runs: expected at least 1");
  if (!*loss_name(loss))
    throw Error("calibration: loss: expected one of none, huber, cauchy, soft_l1, got the value " +
                std::to_string(static_cast<int>(loss)));
  if (!(loss_scale > 0)) throw Error("calibration: loss_scale: expected a positive number of sigmas");
  residual.validate();
}

CalibrationSummary calibrate(const std::vector<GridCurves>& experiments, const ModelRun& model,
                             const CalibrationOptions& options, const RunStore* store, const ReplicateRun* replicates) {
  options.validate();
  if (experiments.empty()) throw Error("calibration: expected at least one experiment");
  if (options.packings > 1 && !replicates)
    throw Error("calibration: packings: more than 1 needs a model that can run other packings");
  if (replicates && options.packings == 1 && options.max_runs - options.packing_replicates < options.initial_design_runs)
    throw Error("calibration: max_runs: expected at least initial_design_runs + packing_replicates (" +
                std::to_string(options.initial_design_runs + options.packing_replicates) + ")");
  Calibrator calibrator(experiments, model, options, store, replicates);
  return calibrator.run();
}

std::string CalibrationSummary::stop_text() const {
  if (at_bound) return "not converged: at a bound of the search";
  if (converged) return "converged";
  char b[160];
  std::snprintf(b, sizeof b, "stopped at the run budget of %zu runs, last step %.2g %%", runs.size(),
                iterations.empty() ? std::nan("") : 100 * iterations.back().relative_step);
  return b;
}

std::string CalibrationSummary::brief_report() const {
  std::ostringstream out;
  out << "Calibration " << (converged ? "converged" : "did not converge") << " after " << runs.size() << " runs, "
      << iterations.size() << " iterations:";
  char buf[128];
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    std::snprintf(buf, sizeof buf, " %s = %.4g +/- %.2g", names[i].c_str(), estimate[i], sigma[i]);
    out << buf;
    if (i < sigma_packing.size()) {
      std::snprintf(buf, sizeof buf, " (fit %.2g, packing %.2g)", sigma_fit[i], sigma_packing[i]);
      out << buf;
    }
  }
  out << " (" << termination << ")";
  return out.str();
}

std::string CalibrationSummary::full_report() const {
  std::ostringstream out;
  out << brief_report() << "\n\nRuns\n  #  iter  status  cost  reused  seconds  parameters\n";
  char buf[256];
  for (const auto& r : runs) {
    std::snprintf(buf, sizeof buf, "%3d  %4d  %-6s  %10.4g  %-3s  %8.1f  ", r.index, r.iteration,
                  r.status == "ok" ? "ok" : "failed", r.cost, r.reused ? "yes" : "no", r.seconds);
    out << buf << format_parameters(r.parameters) << (r.replicate ? "  (packing " + std::to_string(r.replicate) + ")" : "")
        << "\n";
  }
  out << "\nIterations\n  iter  runs  degree  surrogate_cost  step_%  estimate +/- sigma\n";
  for (const auto& it : iterations) {
    std::snprintf(buf, sizeof buf, "%6d  %4d  %6d  %14.5g  %6.3f  ", it.iteration, it.runs_so_far, it.surrogate_degree,
                  it.surrogate_cost, 100 * it.relative_step);
    out << buf << format_parameters(it.estimate) << " +/- " << format_parameters(it.sigma) << "\n";
  }
  std::snprintf(buf, sizeof buf, "\nresidual scale %.3g over %d residuals\n", residual_scale, residual_count);
  out << buf;
  return out.str();
}

nlohmann::json CalibrationSummary::to_json() const {
  nlohmann::json j;
  j["converged"] = converged;
  j["at_bound"] = at_bound;
  j["termination"] = termination;
  j["residual_scale"] = residual_scale;
  j["parameters"] = nlohmann::json::object();
  for (std::size_t i = 0; i < names.size(); ++i) {
    j["parameters"][names[i]] = {{"value", estimate[i]}, {"sigma", sigma[i]}};
    if (i < sigma_fit.size()) j["parameters"][names[i]]["sigma_fit"] = sigma_fit[i];
    if (i < sigma_packing.size()) j["parameters"][names[i]]["sigma_packing"] = sigma_packing[i];
  }
  j["replicate_estimates"] = replicate_estimates;
  for (std::size_t i = 0; i < names.size() && i < sigma_jackknife.size(); ++i)
    j["parameters"][names[i]]["sigma_jackknife"] = sigma_jackknife[i];
  j["runs"] = nlohmann::json::array();
  for (const auto& r : runs)
    j["runs"].push_back({{"index", r.index}, {"iteration", r.iteration}, {"parameters", r.parameters}, {"cost", r.cost},
                         {"reused", r.reused}, {"seconds", r.seconds}, {"status", r.status}, {"replicate", r.replicate}});
  j["iterations"] = nlohmann::json::array();
  for (const auto& it : iterations)
    j["iterations"].push_back({{"iteration", it.iteration}, {"estimate", it.estimate}, {"sigma", it.sigma},
                               {"surrogate_cost", it.surrogate_cost}, {"relative_step", it.relative_step},
                               {"runs_so_far", it.runs_so_far}, {"surrogate_degree", it.surrogate_degree}});
  return j;
}

}  // namespace biax::calibrate
