#pragma once
/// @file lbfgs.hpp
/// vcore's own limited-memory BFGS (Nocedal 1980, two-loop recursion) with
/// the Moré-Thuente line search (ACM TOMS 20(3), 1994: sufficient decrease
/// and the strong curvature condition, safeguarded cubic / quadratic steps).
///
/// Why not only libLBFGS: on our replans (20-40 control points, 60-120
/// variables, memory 16) libLBFGS spent more time in its own scalar loops
/// than we spent in all cost terms together (perf, docs/performance.md):
/// its dot products are one dependent chain of scalar adds. Here every
/// vector operation is an Eigen expression (SIMD, several accumulators),
/// and the work arrays are kept between calls: no allocation once a
/// problem of the largest size has been seen. The stop tests and defaults
/// are those of libLBFGS, so the two are interchangeable
/// (`SolverKind::kLBFGS` / `kLibLBFGS`).
///
/// Header-only and C++17. Not thread-safe; one per thread.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace vcore::opt {

struct LbfgsParams {
  int memory = 16;           ///< correction pairs kept, >= 1
  int max_iterations = 200;  ///< 0 = no limit
  /// Converged when |g| < epsilon * max(1, |x|) (Euclidean norms).
  double epsilon = 1e-5;
  /// Converged when (f_{k-past} - f_k) / |f_k| < delta; past = 0 turns it off.
  int past = 0;
  double delta = 1e-5;
  int max_linesearch = 40;  ///< evaluations per line search
  double min_step = 1e-20;
  double max_step = 1e20;
  double ftol = 1e-4;  ///< sufficient decrease (Armijo) constant mu
  double wolfe = 0.9;  ///< curvature constant eta (strong Wolfe), in (ftol, 1)
  double xtol = 1e-16; ///< relative width of the bracket below which the search stops
};

enum class LbfgsStatus {
  kGradient,          ///< |g| < epsilon * max(1, |x|)
  kCostStalled,       ///< relative decrease over `past` iterations below delta
  kAlreadyMinimized,  ///< the start point passes the gradient test
  kMaxIterations,
  kCanceled,          ///< the progress callback asked to stop
  kNotDescent,        ///< the search direction does not decrease the cost
  kLineSearchMaxEvaluations,
  kLineSearchRounding,  ///< the step fell outside the bracket (rounding)
  kLineSearchMinStep,
  kLineSearchMaxStep,
  kLineSearchWidth,  ///< the bracket became narrower than xtol
  kInvalid,          ///< n < 1, bad parameters or a non-finite start cost
};

/// True for the statuses that are convergence (kGradient, kCostStalled,
/// kAlreadyMinimized).
inline bool converged(LbfgsStatus s) noexcept {
  return s == LbfgsStatus::kGradient || s == LbfgsStatus::kCostStalled || s == LbfgsStatus::kAlreadyMinimized;
}

inline const char* to_string(LbfgsStatus s) noexcept {
  switch (s) {
    case LbfgsStatus::kGradient: return "gradient tolerance";
    case LbfgsStatus::kCostStalled: return "relative cost tolerance";
    case LbfgsStatus::kAlreadyMinimized: return "start point already minimizes";
    case LbfgsStatus::kMaxIterations: return "maximum iterations";
    case LbfgsStatus::kCanceled: return "canceled";
    case LbfgsStatus::kNotDescent: return "search direction increases the cost";
    case LbfgsStatus::kLineSearchMaxEvaluations: return "line search: maximum evaluations";
    case LbfgsStatus::kLineSearchRounding: return "line search: rounding error";
    case LbfgsStatus::kLineSearchMinStep: return "line search: minimum step";
    case LbfgsStatus::kLineSearchMaxStep: return "line search: maximum step";
    case LbfgsStatus::kLineSearchWidth: return "line search: interval too small";
    case LbfgsStatus::kInvalid: return "invalid problem";
  }
  return "?";
}

struct LbfgsResult {
  LbfgsStatus status = LbfgsStatus::kInvalid;
  double f = 0.0;       ///< cost at the returned x
  int iterations = 0;   ///< completed iterations (accepted steps)
  int evaluations = 0;  ///< calls of the objective, the first included
};

class Lbfgs {
 public:
  /// Minimizes `fg` from x (in: start, out: the last accepted iterate; on a
  /// failed line search, the iterate before it).
  /// @param fg   double(const double* x, double* g): cost at x, gradient into g.
  /// @param stop bool(int k, double f): called after iteration k with its
  ///             cost, and inside a line search whenever a trial point has
  ///             no finite cost (with the last accepted k and f); true
  ///             stops (kCanceled, x the last accepted iterate).
  template <class Objective, class Stop>
  LbfgsResult minimize(int n, double* x, Objective&& fg, Stop&& stop, const LbfgsParams& p = {});

 private:
  using Vec = Eigen::Map<Eigen::VectorXd>;
  enum class Search { kOk, kMaxEvals, kRounding, kMinStep, kMaxStep, kWidth, kNotDescent, kAborted };

  template <class Objective, class Abort>
  Search line_search(Vec& x, double& f, Vec& g, const Vec& d, double& step, const Vec& xp, Objective& fg,
                     Abort&& abort, const LbfgsParams& p, int& evaluations);
  static void cstep(double& stx, double& fx, double& dx, double& sty, double& fy, double& dy, double& stp,
                    double fp, double dp, bool& brackt, double stpmin, double stpmax);

  Vec vec(std::size_t k, int n) { return Vec(buffer_.data() + k * static_cast<std::size_t>(stride_), n); }

  std::vector<double> buffer_;   // [x, g, xp, gp, d, s_0..s_{m-1}, y_0..y_{m-1}], each `stride_` long
  std::vector<double> alpha_, ys_, past_f_;
  int stride_ = 0;
};

// ---------------------------------------------------------------------------

template <class Objective, class Stop>
LbfgsResult Lbfgs::minimize(int n, double* x_in, Objective&& fg, Stop&& stop, const LbfgsParams& p) {
  LbfgsResult r;
  if (n < 1 || p.memory < 1 || p.max_linesearch < 1 || !(p.min_step > 0.0) || !(p.max_step > p.min_step) ||
      !(p.ftol > 0.0) || !(p.wolfe > p.ftol) || !(p.wolfe < 1.0) || !(p.xtol >= 0.0) || !(p.epsilon >= 0.0) ||
      p.past < 0 || p.max_iterations < 0)
    return r;
  const int m = p.memory;
  // Work arrays: grow only (no allocation once the largest n and m were seen).
  stride_ = n;
  const std::size_t need = static_cast<std::size_t>(5 + 2 * m) * static_cast<std::size_t>(n);
  if (buffer_.size() < need) buffer_.assign(need, 0.0);
  if (alpha_.size() < static_cast<std::size_t>(m)) alpha_.assign(static_cast<std::size_t>(m), 0.0);
  if (ys_.size() < static_cast<std::size_t>(m)) ys_.assign(static_cast<std::size_t>(m), 0.0);
  if (past_f_.size() < static_cast<std::size_t>(std::max(1, p.past))) past_f_.assign(static_cast<std::size_t>(std::max(1, p.past)), 0.0);
  Vec x = vec(0, n), g = vec(1, n), xp = vec(2, n), gp = vec(3, n), d = vec(4, n);
  auto s_of = [&](int j) { return vec(static_cast<std::size_t>(5 + j), n); };
  auto y_of = [&](int j) { return vec(static_cast<std::size_t>(5 + m + j), n); };

  x = Eigen::Map<const Eigen::VectorXd>(x_in, n);
  double f = fg(x.data(), g.data());
  r.evaluations = 1;
  auto finish = [&](LbfgsStatus st) {
    Eigen::Map<Eigen::VectorXd>(x_in, n) = x;
    r.status = st;
    r.f = f;
    return r;
  };
  if (!std::isfinite(f)) return finish(LbfgsStatus::kInvalid);
  if (p.past > 0) past_f_[0] = f;
  if (g.norm() <= p.epsilon * std::max(1.0, x.norm())) return finish(LbfgsStatus::kAlreadyMinimized);

  d = -g;
  double step = 1.0 / d.norm();
  int stored = 0, newest = -1;  // correction pairs held; index of the newest
  for (int k = 1;; ++k) {
    xp = x;
    gp = g;
    const double fp = f;
    const Search ls =
        line_search(x, f, g, d, step, xp, fg, [&] { return stop(k - 1, fp); }, p, r.evaluations);
    if (ls != Search::kOk) {
      // Back to the last accepted iterate.
      x = xp;
      g = gp;
      f = fp;
      switch (ls) {
        case Search::kMaxEvals: return finish(LbfgsStatus::kLineSearchMaxEvaluations);
        case Search::kRounding: return finish(LbfgsStatus::kLineSearchRounding);
        case Search::kMinStep: return finish(LbfgsStatus::kLineSearchMinStep);
        case Search::kMaxStep: return finish(LbfgsStatus::kLineSearchMaxStep);
        case Search::kWidth: return finish(LbfgsStatus::kLineSearchWidth);
        case Search::kNotDescent: return finish(LbfgsStatus::kNotDescent);
        case Search::kAborted: return finish(LbfgsStatus::kCanceled);
        case Search::kOk: break;
      }
    }
    r.iterations = k;
    if (stop(k, f)) return finish(LbfgsStatus::kCanceled);
    if (g.norm() < p.epsilon * std::max(1.0, x.norm())) return finish(LbfgsStatus::kGradient);
    if (p.past > 0) {
      const int slot = k % p.past;
      if (k >= p.past && (past_f_[static_cast<std::size_t>(slot)] - f) / std::max(std::abs(f), 1e-300) < p.delta)
        return finish(LbfgsStatus::kCostStalled);
      past_f_[static_cast<std::size_t>(slot)] = f;
    }
    if (p.max_iterations > 0 && k + 1 > p.max_iterations) return finish(LbfgsStatus::kMaxIterations);

    // New correction pair s = x - xp, y = g - gp.
    newest = (newest + 1) % m;
    Vec s = s_of(newest), y = y_of(newest);
    s = x - xp;
    y = g - gp;
    const double ys = y.dot(s), yy = y.squaredNorm();
    ys_[static_cast<std::size_t>(newest)] = ys;
    stored = std::min(stored + 1, m);

    // Two-loop recursion: d = -H g.
    d = -g;
    int j = newest;
    for (int i = 0; i < stored; ++i) {
      alpha_[static_cast<std::size_t>(j)] = s_of(j).dot(d) / ys_[static_cast<std::size_t>(j)];
      d -= alpha_[static_cast<std::size_t>(j)] * y_of(j);
      j = (j + m - 1) % m;
    }
    d *= ys / yy;
    for (int i = 0; i < stored; ++i) {
      j = (j + 1) % m;
      const double beta = y_of(j).dot(d) / ys_[static_cast<std::size_t>(j)];
      d += (alpha_[static_cast<std::size_t>(j)] - beta) * s_of(j);
    }
    step = 1.0;
  }
}

template <class Objective, class Abort>
Lbfgs::Search Lbfgs::line_search(Vec& x, double& f, Vec& g, const Vec& d, double& stp, const Vec& xp,
                                 Objective& fg, Abort&& abort, const LbfgsParams& p, int& evaluations) {
  if (!(stp > 0.0)) return Search::kMinStep;
  const double dginit = g.dot(d);
  if (!(dginit < 0.0)) return Search::kNotDescent;
  const double finit = f, dgtest = p.ftol * dginit;
  bool brackt = false, stage1 = true;
  double width = p.max_step - p.min_step, prev_width = 2.0 * width;
  double stx = 0.0, fx = finit, dgx = dginit;
  double sty = 0.0, fy = finit, dgy = dginit;
  double limit = p.max_step;  // below the shortest step whose cost was not finite
  for (int count = 1;; ++count) {
    double stmin, stmax;
    if (brackt) {
      stmin = std::min(stx, sty);
      stmax = std::max(stx, sty);
    } else {
      stmin = stx;
      stmax = stp + 4.0 * (stp - stx);
    }
    stp = std::clamp(stp, p.min_step, p.max_step);
    if (limit < p.max_step && stp >= limit) stp = stx + 0.5 * (limit - stx);
    // No better point can be found: take the best so far.
    if (brackt && (stp <= stmin || stp >= stmax || stmax - stmin <= p.xtol * stmax)) stp = stx;

    x = xp + stp * d;
    f = fg(x.data(), g.data());
    ++evaluations;
    double dg = g.dot(d);
    if (!std::isfinite(f) || !std::isfinite(dg)) {
      // No cost here (infinite or NaN, e.g. a spent time budget): bisect
      // toward the best step; no later trial goes this far again. The
      // bracket is left alone (its cubic steps need finite values).
      if (abort()) return Search::kAborted;
      if (count >= p.max_linesearch) return Search::kMaxEvals;
      limit = stp;
      stp = stx + 0.5 * (stp - stx);
      if (!(stp > p.min_step) || limit - stx <= p.xtol * limit) return Search::kWidth;
      continue;
    }
    const double ftest = finit + stp * dgtest;
    if (brackt && (stp <= stmin || stp >= stmax)) return Search::kRounding;
    if (stp == p.max_step && f <= ftest && dg <= dgtest) return Search::kMaxStep;
    if (stp == p.min_step && (f > ftest || dg >= dgtest)) return Search::kMinStep;
    if (brackt && stmax - stmin <= p.xtol * stmax) return Search::kWidth;
    if (count >= p.max_linesearch) return Search::kMaxEvals;
    if (f <= ftest && std::abs(dg) <= p.wolfe * -dginit) return Search::kOk;  // strong Wolfe

    // Stage 1 ends once a step has sufficient decrease and a derivative
    // that is not too negative.
    if (stage1 && f <= ftest && dg >= std::min(p.ftol, p.wolfe) * dginit) stage1 = false;
    if (stage1 && f <= fx && f > ftest) {
      // The modified function psi(a) = f(a) - f(0) - a * dgtest.
      double fm = f - stp * dgtest, fxm = fx - stx * dgtest, fym = fy - sty * dgtest;
      double dgm = dg - dgtest, dgxm = dgx - dgtest, dgym = dgy - dgtest;
      cstep(stx, fxm, dgxm, sty, fym, dgym, stp, fm, dgm, brackt, stmin, stmax);
      fx = fxm + stx * dgtest;
      fy = fym + sty * dgtest;
      dgx = dgxm + dgtest;
      dgy = dgym + dgtest;
    } else {
      cstep(stx, fx, dgx, sty, fy, dgy, stp, f, dg, brackt, stmin, stmax);
    }
    // Force sufficient shrinking of the bracket.
    if (brackt) {
      if (std::abs(sty - stx) >= 0.66 * prev_width) stp = stx + 0.5 * (sty - stx);
      prev_width = width;
      width = std::abs(sty - stx);
    }
  }
}

// One safeguarded step of Moré and Thuente (1994), section 4: the interval
// [stx, sty] holds the best step stx; stp is the trial with cost fp and
// derivative dp. Updates the interval and proposes the next trial in stp.
inline void Lbfgs::cstep(double& stx, double& fx, double& dx, double& sty, double& fy, double& dy, double& stp,
                         double fp, double dp, bool& brackt, double stpmin, double stpmax) {
  const double sgnd = dp * (dx / std::abs(dx));
  double stpf;
  auto cubic_gamma = [](double theta, double a, double b, bool clamp_zero) {
    const double s = std::max({std::abs(theta), std::abs(a), std::abs(b)});
    double rad = (theta / s) * (theta / s) - (a / s) * (b / s);
    if (clamp_zero) rad = std::max(0.0, rad);
    return s * std::sqrt(std::max(0.0, rad));
  };
  if (fp > fx) {
    // Case 1: a higher cost. The minimum is bracketed; the cubic step if it
    // is closer to stx than the quadratic one, else their average.
    const double theta = 3.0 * (fx - fp) / (stp - stx) + dx + dp;
    double gamma = cubic_gamma(theta, dx, dp, false);
    if (stp < stx) gamma = -gamma;
    const double pp = (gamma - dx) + theta, q = ((gamma - dx) + gamma) + dp;
    const double stpc = stx + (pp / q) * (stp - stx);
    const double stpq = stx + ((dx / ((fx - fp) / (stp - stx) + dx)) / 2.0) * (stp - stx);
    stpf = std::abs(stpc - stx) < std::abs(stpq - stx) ? stpc : stpc + (stpq - stpc) / 2.0;
    brackt = true;
  } else if (sgnd < 0.0) {
    // Case 2: derivatives of opposite sign: bracketed; the step farther
    // from stp (cubic or secant).
    const double theta = 3.0 * (fx - fp) / (stp - stx) + dx + dp;
    double gamma = cubic_gamma(theta, dx, dp, false);
    if (stp > stx) gamma = -gamma;
    const double pp = (gamma - dp) + theta, q = ((gamma - dp) + gamma) + dx;
    const double stpc = stp + (pp / q) * (stx - stp);
    const double stpq = stp + (dp / (dp - dx)) * (stx - stp);
    stpf = std::abs(stpc - stp) > std::abs(stpq - stp) ? stpc : stpq;
    brackt = true;
  } else if (std::abs(dp) < std::abs(dx)) {
    // Case 3: the derivative shrinks in magnitude. The cubic step only if
    // it goes the right way (or the cubic tends to infinity that way).
    const double theta = 3.0 * (fx - fp) / (stp - stx) + dx + dp;
    double gamma = cubic_gamma(theta, dx, dp, true);
    if (stp > stx) gamma = -gamma;
    const double pp = (gamma - dp) + theta, q = (gamma + (dx - dp)) + gamma;
    const double rr = pp / q;
    double stpc;
    if (rr < 0.0 && gamma != 0.0)
      stpc = stp + rr * (stx - stp);
    else
      stpc = stp > stx ? stpmax : stpmin;
    const double stpq = stp + (dp / (dp - dx)) * (stx - stp);
    if (brackt) {
      stpf = std::abs(stpc - stp) < std::abs(stpq - stp) ? stpc : stpq;
      stpf = stp > stx ? std::min(stp + 0.66 * (sty - stp), stpf) : std::max(stp + 0.66 * (sty - stp), stpf);
    } else {
      stpf = std::abs(stpc - stp) > std::abs(stpq - stp) ? stpc : stpq;
      stpf = std::clamp(stpf, stpmin, stpmax);
    }
  } else {
    // Case 4: no decrease of the derivative's magnitude: the cubic step
    // between stp and sty if bracketed, else the bound.
    if (brackt) {
      const double theta = 3.0 * (fp - fy) / (sty - stp) + dy + dp;
      double gamma = cubic_gamma(theta, dy, dp, false);
      if (stp > sty) gamma = -gamma;
      const double pp = (gamma - dp) + theta, q = ((gamma - dp) + gamma) + dy;
      stpf = stp + (pp / q) * (sty - stp);
    } else {
      stpf = stp > stx ? stpmax : stpmin;
    }
  }
  // Update the interval that holds the minimum.
  if (fp > fx) {
    sty = stp;
    fy = fp;
    dy = dp;
  } else {
    if (sgnd < 0.0) {
      sty = stx;
      fy = fx;
      dy = dx;
    }
    stx = stp;
    fx = fp;
    dx = dp;
  }
  stp = stpf;
}

}  // namespace vcore::opt
