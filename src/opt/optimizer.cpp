#include "vcore/opt/optimizer.hpp"

#include <lbfgs.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <ostream>

#include "vcore/core/error.hpp"
#include "vcore/opt/lbfgs.hpp"
#include "work_units.hpp"

namespace vcore::opt {

const char* to_string(SolverKind k) noexcept {
  switch (k) {
    case SolverKind::kLBFGS: return "lbfgs";
    case SolverKind::kLibLBFGS: return "liblbfgs";
    case SolverKind::kNLoptLBFGS: return "nlopt_lbfgs";
  }
  return "?";
}
std::ostream& operator<<(std::ostream& os, SolverKind k) { return os << to_string(k); }

const char* to_string(SolveStatus s) noexcept {
  switch (s) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kApproximate: return "approximate";
    case SolveStatus::kFailed: return "failed";
  }
  return "?";
}
std::ostream& operator<<(std::ostream& os, SolveStatus s) { return os << to_string(s); }

void SolverConfig::validate() const {
  require(kind == SolverKind::kLBFGS || kind == SolverKind::kLibLBFGS || kind == SolverKind::kNLoptLBFGS,
          "SolverConfig.kind",
          static_cast<int>(kind), "unknown solver");
  require(max_iterations >= 1, "SolverConfig.max_iterations", max_iterations, "must be >= 1");
  require(max_evaluations >= 1, "SolverConfig.max_evaluations", max_evaluations, "must be >= 1");
  require(memory >= 1 && memory <= 64, "SolverConfig.memory", memory, "must be in [1, 64]");
  require(std::isfinite(gradient_tolerance) && gradient_tolerance >= 0.0, "SolverConfig.gradient_tolerance",
          gradient_tolerance, "must be finite and >= 0");
  require(std::isfinite(relative_cost_tolerance) && relative_cost_tolerance >= 0.0,
          "SolverConfig.relative_cost_tolerance", relative_cost_tolerance, "must be finite and >= 0");
  require(std::isfinite(max_seconds) && max_seconds >= 0.0, "SolverConfig.max_seconds", max_seconds,
          "must be finite and >= 0 (0 = no budget)");
}

using Clock = std::chrono::steady_clock;

struct Optimizer::Impl {
  // Problem of the current call.
  const std::vector<WeightedTerm>* terms = nullptr;
  int degree = 3, first = 0, last = 0;  // free columns [first, last)
  double dt = 1.0, t0 = 0.0;
  ControlPoints work;      // full control points during the solve
  ControlPoints grad;      // full gradient
  ControlPoints tmp;       // one term's gradient
  std::vector<double> x;   // free variables
  std::vector<double> best_x;
  double best_f = std::numeric_limits<double>::infinity();
  int evaluations = 0, iterations = 0;
  int max_evaluations = 0;
  double max_seconds = 0.0;
  Clock::time_point start;
  bool timed_out = false;
  double eval_units = 0.0;  // work charged per cost evaluation (work_units.hpp), set per solve
  double gtol = 0.0;
  bool grad_converged = false;
  Lbfgs lbfgs;  // vcore's own L-BFGS: keeps its work arrays between calls
  // NLopt object kept between calls with the same size (its construction allocates).
  std::unique_ptr<nlopt::opt> nl;
  int nl_n = -1;
  SolverConfig nl_config;

  double objective(const double* xv, double* g) {
    const int nfree = last - first;
    // Out of time inside a line search: an infinite cost ends it at once
    // (the best point so far is what minimize() returns).
    if (budget) budget->charge(eval_units);
    if (budget && (timed_out || ((evaluations & 3) == 3 && budget->expired()))) {
      timed_out = true;
      ++evaluations;
      if (g)
        for (int i = 0; i < 3 * nfree; ++i) g[i] = 0.0;
      return std::numeric_limits<double>::infinity();
    }
    for (int c = 0; c < nfree; ++c)
      for (int k = 0; k < 3; ++k) work(k, first + c) = xv[3 * c + k];
    grad.setZero();
    const SplineView view{work, degree, dt, t0, first};
    double f = 0.0;
    for (const WeightedTerm& t : *terms) {
      if (t.weight == 0.0 || !t.term) continue;
      if (t.weight == 1.0) {
        f += t.term->evaluate(view, grad);
      } else {
        tmp.setZero();
        f += t.weight * t.term->evaluate(view, tmp);
        grad += t.weight * tmp;
      }
    }
    ++evaluations;
    if (!std::isfinite(f)) f = std::numeric_limits<double>::infinity();
    double gn2 = 0.0, xn2 = 0.0;
    for (int c = 0; c < nfree; ++c)
      for (int k = 0; k < 3; ++k) {
        const double gv = grad(k, first + c);
        if (g) g[3 * c + k] = gv;
        gn2 += gv * gv;
        xn2 += xv[3 * c + k] * xv[3 * c + k];
      }
    if (f < best_f) {
      best_f = f;
      std::copy(xv, xv + 3 * nfree, best_x.begin());
      if (std::sqrt(gn2) < gtol * std::max(1.0, std::sqrt(xn2))) grad_converged = true;
    }
    return f;
  }

  const CpuBudget* budget = nullptr;

  bool out_of_time() {
    if (timed_out) return true;
    if (max_seconds > 0.0 && std::chrono::duration<double>(Clock::now() - start).count() > max_seconds)
      timed_out = true;
    if (budget && budget->expired()) timed_out = true;
    return timed_out;
  }

  static lbfgsfloatval_t lbfgs_eval(void* inst, const lbfgsfloatval_t* x, lbfgsfloatval_t* g, const int,
                                    const lbfgsfloatval_t) {
    return static_cast<Impl*>(inst)->objective(x, g);
  }
  static int lbfgs_progress(void* inst, const lbfgsfloatval_t*, const lbfgsfloatval_t*, const lbfgsfloatval_t,
                            const lbfgsfloatval_t, const lbfgsfloatval_t, const lbfgsfloatval_t, int, int k,
                            int) {
    Impl* self = static_cast<Impl*>(inst);
    self->iterations = k;
    if (self->evaluations >= self->max_evaluations) return 1;
    if (self->out_of_time()) return 1;
    return 0;
  }
  static double nlopt_eval(unsigned n, const double* x, double* g, void* inst) {
    Impl* self = static_cast<Impl*>(inst);
    const double before = self->best_f;
    const double f = self->objective(x, g);
    if (f < before) ++self->iterations;
    (void)n;
    if (self->grad_converged || self->out_of_time()) self->nl->force_stop();
    return f;
  }
};

Optimizer::Optimizer(const SolverConfig& config) : impl_(std::make_unique<Impl>()) { set_config(config); }
Optimizer::~Optimizer() = default;
Optimizer::Optimizer(Optimizer&&) noexcept = default;
Optimizer& Optimizer::operator=(Optimizer&&) noexcept = default;

void Optimizer::set_budget(const CpuBudget* budget) noexcept { impl_->budget = budget; }

void Optimizer::set_config(const SolverConfig& config) {
  config.validate();
  config_ = config;
  impl_->nl_n = -1;  // rebuild the NLopt object on the next call
}

double Optimizer::evaluate(const ControlPoints& q, int degree, double knot_span, double start_time,
                           int first_free, int fixed_tail, const std::vector<WeightedTerm>& terms,
                           ControlPoints& gradient) const {
  const int n = static_cast<int>(q.cols());
  gradient.setZero(3, n);
  const SplineView view{q, degree, knot_span, start_time, first_free};
  double f = 0.0;
  ControlPoints& g = impl_->grad;
  for (const WeightedTerm& t : terms) {
    if (t.weight == 0.0 || !t.term) continue;
    g.setZero(3, n);
    f += t.weight * t.term->evaluate(view, g);
    gradient += t.weight * g;
  }
  const int last = std::max(0, n - fixed_tail);
  for (int i = 0; i < n; ++i)
    if (i < first_free || i >= last) gradient.col(i).setZero();
  return f;
}

SolveResult Optimizer::minimize(ControlPoints& q, int degree, double knot_span, double start_time,
                                int first_free, int fixed_tail, const std::vector<WeightedTerm>& terms) {
  SolveResult r;
  const auto t_start = Clock::now();
  auto finish = [&](SolveResult& res) -> SolveResult& {
    res.compute_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
    return res;
  };
  const int n = static_cast<int>(q.cols());
  if (degree < 1 || !(knot_span > 0.0) || !std::isfinite(knot_span) || !std::isfinite(start_time) ||
      first_free < 0 || fixed_tail < 0 || n < degree + 1 || !q.allFinite()) {
    r.status = SolveStatus::kFailed;
    r.detail = "invalid problem (degree, knot_span, start_time, first_free, fixed_tail or non-finite q)";
    return finish(r);
  }
  for (const WeightedTerm& t : terms)
    if (!std::isfinite(t.weight) || t.weight < 0.0) {
      r.status = SolveStatus::kFailed;
      r.detail = "invalid term weight";
      return finish(r);
    }
  Impl& m = *impl_;
  m.terms = &terms;
  m.degree = degree;
  m.dt = knot_span;
  m.t0 = start_time;
  m.first = std::min(first_free, n);
  m.last = std::max(m.first, n - fixed_tail);
  const int nfree = m.last - m.first;
  double per_point = kEvalUnitsPerPoint;
  for (const WeightedTerm& t : terms)
    if (t.weight != 0.0 && t.term) per_point += kEvalUnitsPerPointTerm * t.term->work_per_point();
  m.eval_units = nfree * per_point;
  m.work = q;  // reuses capacity when sizes match
  m.grad.resize(3, n);
  m.tmp.resize(3, n);
  m.x.resize(static_cast<std::size_t>(3 * nfree));
  m.best_x.resize(m.x.size());
  for (int c = 0; c < nfree; ++c)
    for (int k = 0; k < 3; ++k) m.x[static_cast<std::size_t>(3 * c + k)] = q(k, m.first + c);
  m.best_f = std::numeric_limits<double>::infinity();
  m.evaluations = 0;
  m.iterations = 0;
  m.max_evaluations = config_.max_evaluations;
  m.max_seconds = config_.max_seconds;
  m.start = t_start;
  m.timed_out = false;
  m.gtol = config_.gradient_tolerance;
  m.grad_converged = false;

  r.initial_cost = m.objective(m.x.data(), nullptr);
  m.evaluations = 0;
  if (!std::isfinite(r.initial_cost)) {
    r.status = SolveStatus::kFailed;
    r.cost = r.initial_cost;
    r.detail = "non-finite cost at the start point";
    return finish(r);
  }
  if (nfree == 0) {
    r.status = SolveStatus::kConverged;
    r.cost = r.initial_cost;
    r.detail = "no free control points";
    return finish(r);
  }

  bool converged = false;
  // Both L-BFGS backends stop alike: the gradient test, the relative
  // decrease over 3 iterations, iterations, 40 evaluations a line search.
  LbfgsParams lp;
  lp.memory = config_.memory;
  lp.epsilon = config_.gradient_tolerance;
  lp.max_iterations = config_.max_iterations;
  if (config_.relative_cost_tolerance > 0.0) {
    lp.past = 3;
    lp.delta = config_.relative_cost_tolerance;
  }
  lp.max_linesearch = 40;
  if (config_.kind == SolverKind::kLBFGS) {
    const LbfgsResult lr = m.lbfgs.minimize(
        3 * nfree, m.x.data(), [&m](const double* xv, double* g) { return m.objective(xv, g); },
        [&m](int k, double) {
          m.iterations = k;
          return m.evaluations >= m.max_evaluations || m.out_of_time();
        },
        lp);
    converged = vcore::opt::converged(lr.status);
    r.detail = lr.status == LbfgsStatus::kCanceled ? (m.timed_out ? "time budget" : "maximum evaluations")
                                                   : to_string(lr.status);
  } else if (config_.kind == SolverKind::kLibLBFGS) {
    lbfgs_parameter_t param;
    lbfgs_parameter_init(&param);
    param.m = lp.memory;
    param.epsilon = lp.epsilon;
    param.max_iterations = lp.max_iterations;
    param.past = lp.past;
    param.delta = lp.delta;
    param.linesearch = LBFGS_LINESEARCH_MORETHUENTE;
    param.max_linesearch = lp.max_linesearch;
    double fx = 0.0;
    const int ret = lbfgs(3 * nfree, m.x.data(), &fx, &Impl::lbfgs_eval, &Impl::lbfgs_progress, &m, &param);
    switch (ret) {
      case LBFGS_SUCCESS: converged = true; r.detail = "gradient tolerance"; break;
      case LBFGS_STOP: converged = true; r.detail = "relative cost tolerance"; break;
      case LBFGS_ALREADY_MINIMIZED: converged = true; r.detail = "start point already minimizes"; break;
      case LBFGSERR_MAXIMUMITERATION: r.detail = "maximum iterations"; break;
      case LBFGSERR_CANCELED: r.detail = m.timed_out ? "time budget" : "maximum evaluations"; break;
      case LBFGSERR_ROUNDING_ERROR: r.detail = "line search: rounding error"; break;
      case LBFGSERR_MAXIMUMLINESEARCH: r.detail = "line search: maximum evaluations"; break;
      case LBFGSERR_MINIMUMSTEP: r.detail = "line search: minimum step"; break;
      case LBFGSERR_MAXIMUMSTEP: r.detail = "line search: maximum step"; break;
      case LBFGSERR_WIDTHTOOSMALL: r.detail = "line search: interval too small"; break;
      case LBFGSERR_INCREASEGRADIENT: r.detail = "search direction increases the cost"; break;
      default: r.detail = "liblbfgs error " + std::to_string(ret); break;
    }
  } else {
    try {
      if (!m.nl || m.nl_n != 3 * nfree) {
        m.nl = std::make_unique<nlopt::opt>(nlopt::LD_LBFGS, static_cast<unsigned>(3 * nfree));
        m.nl_n = 3 * nfree;
        m.nl->set_vector_storage(static_cast<unsigned>(config_.memory));
        m.nl->set_maxeval(config_.max_evaluations);
        if (config_.relative_cost_tolerance > 0.0) m.nl->set_ftol_rel(config_.relative_cost_tolerance);
        m.nl->set_xtol_rel(1e-8);
        if (config_.max_seconds > 0.0) m.nl->set_maxtime(config_.max_seconds);
      }
      m.nl->set_min_objective(&Impl::nlopt_eval, &m);
      double fx = 0.0;
      const nlopt::result res = m.nl->optimize(m.x, fx);
      switch (res) {
        case nlopt::FTOL_REACHED: converged = true; r.detail = "relative cost tolerance"; break;
        case nlopt::XTOL_REACHED: converged = true; r.detail = "relative step tolerance"; break;
        case nlopt::SUCCESS: converged = true; r.detail = "success"; break;
        case nlopt::MAXEVAL_REACHED: r.detail = "maximum evaluations"; break;
        case nlopt::MAXTIME_REACHED: r.detail = "time budget"; break;
        default: r.detail = "nlopt result " + std::to_string(static_cast<int>(res)); break;
      }
    } catch (const nlopt::forced_stop&) {
      if (m.grad_converged) {
        converged = true;
        r.detail = "gradient tolerance";
      } else {
        r.detail = "time budget";
      }
    } catch (const nlopt::roundoff_limited&) {
      r.detail = "roundoff limited";
    } catch (const std::exception& e) {
      r.detail = std::string("nlopt: ") + e.what();  // generic failure: often a line-search breakdown
    }
  }
  if (m.timed_out) r.detail = "time budget";
  if (m.grad_converged && !converged) {
    converged = true;
    r.detail += " (gradient tolerance met at best point)";
  }

  r.iterations = m.iterations;
  r.evaluations = m.evaluations;
  if (std::isfinite(m.best_f) && m.best_f <= r.initial_cost) {
    for (int c = 0; c < nfree; ++c)
      for (int k = 0; k < 3; ++k) q(k, m.first + c) = m.best_x[static_cast<std::size_t>(3 * c + k)];
    r.cost = m.best_f;
    r.status = converged ? SolveStatus::kConverged : SolveStatus::kApproximate;
  } else {
    r.cost = r.initial_cost;  // q unchanged
    r.status = (converged && std::isfinite(r.initial_cost)) ? SolveStatus::kConverged : SolveStatus::kFailed;
    if (r.status == SolveStatus::kFailed) r.detail += "; no improvement";
  }
  return finish(r);
}

}  // namespace vcore::opt
