// Continuous piecewise-linear least squares with free knots (docs/fitting.md).
//
// Exact dynamic programme. With knots at candidates c_{j_0} < ... < c_{j_K}
// and knot values v_0..v_K, the SSE is a sum of segment terms
//   S_ij(u, w) = sum over points of segment [c_i, c_j) of (y - u (1 - t) - w t)^2,
//   t = (x - c_i) / (c_j - c_i),
// each a quadratic in the two end values (eq. 1 of docs/fitting.md). Continuity
// couples neighbouring segments through their shared value, so the value
// function of the programme is a function of the current knot's value w:
//   V_k(j, w) = min_i min_u [ V_{k-1}(i, u) + S_ij(u, w) ],   V_0(0, w) = 0   (eq. 2).
// Minimising a quadratic over u leaves a quadratic in w, but the minimum over
// the previous knot i (and over the paths behind it) does not: V_k(j, .) is
// the lower envelope of one quadratic per knot path. We store exactly the
// quadratics that attain that envelope somewhere (functional pruning, as in
// Maidstone et al. 2017, "On optimal multiple changepoint algorithms for large
// data", and Fearnhead, Maidstone & Letchford 2019, "Detecting changes in
// slope with an L0 penalty", J. Comput. Graph. Stat. 28(2)), each with a
// pointer to the quadratic it came from, so the programme stays exact.
//
// What keeps the envelopes small are bounds that only discard what cannot be
// part of an optimum for any requested segment count (docs/fitting.md):
// every candidate is a data abscissa, so at an optimum with SSE* the points on
// knot j alone cost m_j (v_j - mean_j)^2 + s_j <= SSE* (eq. 3), which with
// upper bounds on SSE* (continuous fits through the knots of the optimal
// discontinuous fits) and lower bounds on the cost of the rest (optimal
// discontinuous fits of the remaining points) gives a short range of values
// per (k, j) on which the pieces are pruned; partial fits whose cost plus
// the lower bound of the rest exceeds every upper bound are dropped.
#include "gearshift/fit/piecewise_linear_fit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "gearshift/core/input_error.hpp"
#include "gearshift/core/statistics.hpp"
#include "gearshift/core/stopped.hpp"
#include "gearshift/fit/segment_count.hpp"

namespace gearshift::fit {
namespace {

constexpr const char* kWhere = "fit";
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Data sorted by x, mapped to x in [0, 1] and y with zero mean and unit RMS
// deviation (so the programme's sums are well scaled), with prefix sums.
struct Problem {
  std::vector<double> x_original;  // sorted
  std::vector<double> y_original;  // in the order of x_original
  std::vector<double> x;           // (x_original - x_offset) / x_scale, in [0, 1]
  std::vector<double> y;           // (y_original - y_offset) / y_scale
  double x_offset{0.0};
  double x_scale{1.0};
  double y_offset{0.0};
  double y_scale{1.0};
  // Prefix sums over the sorted points, [k] = sum over points 0..k-1. Long
  // double: a short segment's second moment is a small difference of large sums.
  std::vector<long double> sum_x, sum_xx, sum_y, sum_xy, sum_yy;
  // Candidate knots: indices into the sorted points of the first point at each
  // candidate abscissa, and one past the last point there.
  std::vector<std::size_t> candidate_first;
  std::vector<std::size_t> candidate_last;

  std::size_t points() const noexcept { return x.size(); }
  std::size_t candidates() const noexcept { return candidate_first.size(); }
  double candidate_x(std::size_t m) const noexcept { return x[candidate_first[m]]; }
  double candidate_x_original(std::size_t m) const noexcept {
    return x_original[candidate_first[m]];
  }
  // First point of the segment that starts at candidate m; the last segment
  // also holds the points at the right end.
  std::size_t segment_begin(std::size_t m) const noexcept {
    return m + 1 == candidates() ? points() : candidate_first[m];
  }
};

// The coefficients of S(u, w) = uu u^2 + 2 uw u w + ww w^2 - 2 yu u - 2 yw w + yy.
struct SegmentQuadratic {
  double uu{0.0}, uw{0.0}, ww{0.0}, yu{0.0}, yw{0.0}, yy{0.0};
};

// Segment term of the points [first, last) against a line from a to b (normalized x).
SegmentQuadratic segment_quadratic(const Problem& p, std::size_t first, std::size_t last, double a,
                                   double b) noexcept {
  SegmentQuadratic q;
  if (last <= first) {
    return q;
  }
  const auto count = static_cast<long double>(last - first);
  const long double sx = p.sum_x[last] - p.sum_x[first];
  const long double sxx = p.sum_xx[last] - p.sum_xx[first];
  const long double sy = p.sum_y[last] - p.sum_y[first];
  const long double sxy = p.sum_xy[last] - p.sum_xy[first];
  const long double syy = p.sum_yy[last] - p.sum_yy[first];
  const long double la = a;
  const long double h = static_cast<long double>(b) - la;
  const long double st = (sx - count * la) / h;
  const long double stt = std::max((sxx - 2.0L * la * sx + count * la * la) / (h * h), 0.0L);
  const long double syt = (sxy - la * sy) / h;
  q.uu = static_cast<double>(std::max(count - 2.0L * st + stt, 0.0L));
  q.uw = static_cast<double>(st - stt);
  q.ww = static_cast<double>(stt);
  q.yu = static_cast<double>(sy - syt);
  q.yw = static_cast<double>(syt);
  q.yy = static_cast<double>(syy);
  return q;
}

// Solves the tridiagonal normal equations of a continuous fit from its
// segment terms (knot s is shared by segments s - 1 and s). Returns the SSE at
// the optimum, or +inf when a knot value is undetermined. Scratch vectors are
// reused by the polish loops.
double solve_knot_values(const std::vector<SegmentQuadratic>& segments, std::vector<double>& values,
                         std::vector<long double>& diagonal, std::vector<long double>& rhs) {
  const std::size_t knots = segments.size() + 1;
  diagonal.assign(knots, 0.0L);
  rhs.assign(knots, 0.0L);
  long double total_yy = 0.0L;
  for (std::size_t s = 0; s + 1 < knots; ++s) {
    diagonal[s] += segments[s].uu;
    diagonal[s + 1] += segments[s].ww;
    rhs[s] += segments[s].yu;
    rhs[s + 1] += segments[s].yw;
    total_yy += segments[s].yy;
  }
  // Thomas algorithm (the matrix is symmetric positive semi-definite).
  std::vector<long double> pivot(knots);
  std::vector<long double> reduced(knots);
  long double scale = 0.0L;
  for (const long double d : diagonal) {
    scale = std::max(scale, d);
  }
  const long double tiny = 1e-13L * std::max(scale, 1.0L);
  pivot[0] = diagonal[0];
  reduced[0] = rhs[0];
  if (!(pivot[0] > tiny)) {
    return kInfinity;
  }
  for (std::size_t s = 1; s < knots; ++s) {
    const long double off = segments[s - 1].uw;
    const long double factor = off / pivot[s - 1];
    pivot[s] = diagonal[s] - factor * off;
    reduced[s] = rhs[s] - factor * reduced[s - 1];
    if (!(pivot[s] > tiny)) {
      return kInfinity;
    }
  }
  std::vector<long double> solution(knots);
  solution[knots - 1] = reduced[knots - 1] / pivot[knots - 1];
  for (std::size_t s = knots - 1; s-- > 0;) {
    solution[s] = (reduced[s] - segments[s].uw * solution[s + 1]) / pivot[s];
  }
  values.resize(knots);
  long double explained = 0.0L;
  for (std::size_t s = 0; s < knots; ++s) {
    values[s] = static_cast<double>(solution[s]);
    explained += rhs[s] * solution[s];
  }
  return static_cast<double>(std::max(total_yy - explained, 0.0L));
}

// Segment terms of all segments of a knot list (normalized x), from the prefix sums.
void knot_segments(const Problem& p, const std::vector<double>& knots,
                   std::vector<SegmentQuadratic>& segments) {
  segments.resize(knots.size() - 1);
  std::size_t first = 0;
  for (std::size_t s = 0; s + 1 < knots.size(); ++s) {
    const std::size_t last =
        s + 2 == knots.size()
            ? p.points()
            : static_cast<std::size_t>(std::lower_bound(p.x.begin(), p.x.end(), knots[s + 1]) -
                                       p.x.begin());
    segments[s] = segment_quadratic(p, first, last, knots[s], knots[s + 1]);
    first = last;
  }
}

// Knot values for given knot positions by accumulating the normal equations
// point by point (independent of the prefix sums; used for every reported fit
// and by the brute force). Returns false if a knot value is undetermined.
bool direct_knot_values(const Problem& p, const std::vector<double>& knots,
                        std::vector<double>& values) {
  const std::size_t segment_count = knots.size() - 1;
  std::vector<SegmentQuadratic> segments(segment_count);
  std::size_t s = 0;
  for (std::size_t i = 0; i < p.points(); ++i) {
    const double xi = p.x[i];
    while (s + 1 < segment_count && xi >= knots[s + 1]) {
      ++s;
    }
    const double t = std::clamp((xi - knots[s]) / (knots[s + 1] - knots[s]), 0.0, 1.0);
    const double yi = p.y[i];
    SegmentQuadratic& q = segments[s];
    q.uu += (1.0 - t) * (1.0 - t);
    q.uw += t * (1.0 - t);
    q.ww += t * t;
    q.yu += yi * (1.0 - t);
    q.yw += yi * t;
    q.yy += yi * yi;
  }
  std::vector<long double> diagonal;
  std::vector<long double> rhs;
  return std::isfinite(solve_knot_values(segments, values, diagonal, rhs));
}

// ---- Validation and preparation -------------------------------------------

void check_data(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) {
    throw InputError(kWhere, fmt::format("x has {} values but y has {} (expected equal lengths)",
                                         x.size(), y.size()));
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      throw InputError(kWhere, fmt::format("x[{}] is {} (expected finite numbers)", i, x[i]));
    }
    if (!std::isfinite(y[i])) {
      throw InputError(kWhere, fmt::format("y[{}] is {} (expected finite numbers)", i, y[i]));
    }
  }
}

void check_options(const FitOptions& options) {
  if (options.min_segments < 1 || options.max_segments < options.min_segments) {
    throw InputError(kWhere, fmt::format("segment counts {}..{}: expected 1 <= min_segments <= "
                                         "max_segments",
                                         options.min_segments, options.max_segments));
  }
  if (!std::isfinite(options.min_segment_length) || options.min_segment_length < 0.0) {
    throw InputError(kWhere, fmt::format("min_segment_length {}: expected a finite length >= 0",
                                         options.min_segment_length));
  }
  if (options.max_candidates < 2 || options.max_candidates < options.min_segments + 1) {
    throw InputError(kWhere, fmt::format("max_candidates {}: expected at least 2 and at least "
                                         "min_segments + 1 = {}",
                                         options.max_candidates, options.min_segments + 1));
  }
}

Problem prepare(const std::vector<double>& x, const std::vector<double>& y,
                const FitOptions& options) {
  check_data(x, y);
  check_options(options);
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&x](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  Problem p;
  const std::size_t n = x.size();
  p.x_original.resize(n);
  p.y_original.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.x_original[i] = x[order[i]];
    p.y_original[i] = y[order[i]];
  }
  std::vector<std::size_t> distinct_first;
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0 || p.x_original[i] != p.x_original[i - 1]) {
      distinct_first.push_back(i);
    }
  }
  if (distinct_first.size() < options.min_segments + 1) {
    throw InputError(kWhere, fmt::format("{} points with {} distinct x: {} segment(s) need at "
                                         "least {} distinct x",
                                         n, distinct_first.size(), options.min_segments,
                                         options.min_segments + 1));
  }
  p.x_offset = p.x_original.front();
  p.x_scale = p.x_original.back() - p.x_original.front();
  p.y_offset = mean(p.y_original);
  const double deviation = population_deviation(p.y_original);
  p.y_scale = deviation > 0.0 ? deviation : 1.0;
  p.x.resize(n);
  p.y.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = (p.x_original[i] - p.x_offset) / p.x_scale;
    p.y[i] = (p.y_original[i] - p.y_offset) / p.y_scale;
  }
  p.x.back() = 1.0;
  for (auto* sums : {&p.sum_x, &p.sum_xx, &p.sum_y, &p.sum_xy, &p.sum_yy}) {
    sums->assign(n + 1, 0.0L);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const long double xi = p.x[i];
    const long double yi = p.y[i];
    p.sum_x[i + 1] = p.sum_x[i] + xi;
    p.sum_xx[i + 1] = p.sum_xx[i] + xi * xi;
    p.sum_y[i + 1] = p.sum_y[i] + yi;
    p.sum_xy[i + 1] = p.sum_xy[i] + xi * yi;
    p.sum_yy[i + 1] = p.sum_yy[i] + yi * yi;
  }
  // Candidates: quantiles of the distinct abscissae, both ends included.
  const std::size_t distinct = distinct_first.size();
  const std::size_t wanted = std::min(distinct, options.max_candidates);
  for (std::size_t m = 0; m < wanted; ++m) {
    const std::size_t index = wanted == distinct
                                  ? m
                                  : static_cast<std::size_t>(std::llround(
                                        static_cast<double>(m) * static_cast<double>(distinct - 1) /
                                        static_cast<double>(wanted - 1)));
    const std::size_t first = distinct_first[index];
    const std::size_t last = index + 1 < distinct ? distinct_first[index + 1] : n;
    p.candidate_first.push_back(first);
    p.candidate_last.push_back(last);
  }
  return p;
}

// ---- Results ---------------------------------------------------------------

double sum_squared_residuals(const Problem& p, const PiecewiseLinearFit& fit) {
  double sse = 0.0;
  for (std::size_t i = 0; i < p.points(); ++i) {
    const double residual = p.y_original[i] - fit(p.x_original[i]);
    sse += residual * residual;
  }
  return sse;
}

// A fit from knot positions (normalized, with their original-unit values):
// knot values by least squares, SSE from the residuals in original units.
bool make_fit(const Problem& p, const std::vector<double>& knots,
              const std::vector<double>& knots_original, PiecewiseLinearFit& fit) {
  std::vector<double> values;
  if (!direct_knot_values(p, knots, values)) {
    return false;
  }
  fit.segments = knots.size() - 1;
  fit.knots_x = knots_original;
  fit.knots_y.resize(values.size());
  for (std::size_t k = 0; k < values.size(); ++k) {
    fit.knots_y[k] = p.y_offset + p.y_scale * values[k];
  }
  fit.sse = sum_squared_residuals(p, fit);
  fit.sse_before_polish = fit.sse;
  return true;
}

bool segment_allowed(const Problem& p, std::size_t i, std::size_t j, double min_length) {
  return p.candidate_x_original(j) - p.candidate_x_original(i) >= min_length;
}

// ---- The dynamic programme -------------------------------------------------

// One quadratic a w^2 + b w + c of a value function, with the knot path behind it.
struct Piece {
  double a{0.0};
  double b{0.0};
  double c{0.0};
  std::uint32_t from_candidate{0};
  std::uint32_t from_piece{0};
  // Where this piece is the envelope of its own value function (the hull of
  // its stretches, the outermost ones extended to infinity).
  double tile_lo{-kInfinity};
  double tile_hi{kInfinity};
  // For a new candidate: the w whose optimal previous value u*(w) falls in
  // the previous piece's tile. Elsewhere another piece of the same previous
  // knot does at least as well (the minimum over u of a minimum of convex
  // pieces is never at one of its kinks), so the candidate is needed only here.
  double needed_lo{-kInfinity};
  double needed_hi{kInfinity};

  double operator()(double w) const noexcept { return (a * w + b) * w + c; }
  double slope(double w) const noexcept { return 2.0 * a * w + b; }
  // Minimum over all w (-inf for a falling line, which cannot occur for a real cost).
  double floor() const noexcept {
    if (a > 0.0) {
      return c - b * b / (4.0 * a);
    }
    return b == 0.0 ? c : -kInfinity;
  }
  double min_over(double lo, double hi) const noexcept {
    if (a > 0.0) {
      const double vertex = std::clamp(-b / (2.0 * a), lo, hi);
      return (*this)(vertex);
    }
    return std::min((*this)(lo), (*this)(hi));
  }
};

// min over u of piece(u) + S(u, w), a quadratic in w (eq. 2 of docs/fitting.md).
Piece compose(const Piece& previous, const SegmentQuadratic& s) noexcept {
  const double alpha = previous.a + s.uu;  // > 0: the point at c_i has t = 0
  const double beta0 = previous.b - 2.0 * s.yu;
  Piece next;
  next.a = std::max(s.ww - s.uw * s.uw / alpha, 0.0);
  next.b = -2.0 * s.yw - beta0 * s.uw / alpha;
  next.c = previous.c + s.yy - beta0 * beta0 / (4.0 * alpha);
  // u*(w) = -(beta0 + 2 uw w) / (2 alpha); invert it at the tile's ends
  // (widened by a rounding margin).
  const auto finite_size = [](double v) { return std::isfinite(v) ? std::abs(v) : 0.0; };
  const double margin =
      1e-9 * (1.0 + std::max(finite_size(previous.tile_lo), finite_size(previous.tile_hi)));
  const double u_lo = previous.tile_lo - margin;
  const double u_hi = previous.tile_hi + margin;
  if (std::abs(s.uw) > 1e-12 * alpha) {
    const auto w_of = [&](double u) {
      if (!std::isfinite(u)) {
        return (u > 0.0) == (s.uw > 0.0) ? -kInfinity : kInfinity;
      }
      return -(2.0 * alpha * u + beta0) / (2.0 * s.uw);
    };
    const double w1 = w_of(u_lo);
    const double w2 = w_of(u_hi);
    const double w_margin = 1e-9 * (1.0 + std::max(finite_size(w1), finite_size(w2)));
    next.needed_lo = std::min(w1, w2) - w_margin;
    next.needed_hi = std::max(w1, w2) + w_margin;
  } else {
    const double u_star = -beta0 / (2.0 * alpha);
    if (!(u_star >= u_lo && u_star <= u_hi)) {
      next.needed_lo = kInfinity;  // never needed
      next.needed_hi = -kInfinity;
    }
  }
  return next;
}

// The first w in (from + eps, hi] where q drops below p by more than
// `depth` somewhere before hi, or +inf. Ignoring shallower dips changes
// the envelope by at most `depth` (rounding-level), and keeps near-identical
// pieces from trading places at every step of the sweep.
double first_drop_below(const Piece& q, const Piece& p, double from, double hi, double eps,
                        double depth) noexcept {
  const double da = q.a - p.a;
  const double db = q.b - p.b;
  const double dc = q.c - p.c;
  const auto difference = [&](double w) { return (da * w + db) * w + dc; };
  const double after = from + eps;
  double entry = kInfinity;
  double deepest = hi;  // where q - p is lowest on [entry, hi]
  if (da == 0.0) {
    if (!(db < 0.0)) {
      return kInfinity;
    }
    entry = -dc / db;
  } else {
    const double discriminant = db * db - 4.0 * da * dc;
    if (!(discriminant > 0.0)) {
      return kInfinity;  // q - p keeps the sign of da (or only touches zero)
    }
    // Numerically stable roots.
    const double root_term = -0.5 * (db + std::copysign(std::sqrt(discriminant), db));
    double r1 = root_term / da;
    double r2 = root_term != 0.0 ? dc / root_term : r1;
    if (r1 > r2) {
      std::swap(r1, r2);
    }
    // da > 0: q < p between the roots (deepest at the vertex); da < 0: beyond r2.
    entry = da > 0.0 ? r1 : r2;
    if (da > 0.0) {
      deepest = std::min(-db / (2.0 * da), hi);
    }
  }
  if (!(entry > after) || !(entry <= hi)) {
    return kInfinity;
  }
  return difference(std::max(deepest, entry)) < -depth ? entry : kInfinity;
}

class EnvelopePruner {
 public:
  // Keeps the pieces of `candidates` that attain their lower envelope
  // somewhere on [lo, hi] and whose minimum there does not exceed `bound`.
  void prune(const std::vector<Piece>& candidates, double lo, double hi, double bound,
             std::vector<Piece>& out) {
    out.clear();
    // 1. Bins: on each of kBins sub-ranges the envelope is at most the
    //    smallest maximum of one piece there (a convex piece peaks at an end),
    //    so a piece whose minimum where it is needed exceeds that on every bin
    //    cannot attain it. (One bin measured fastest: the needed ranges do most
    //    of the work, finer bins cost more evaluations than they save.)
    constexpr std::size_t kBins = 1;
    const std::size_t m = candidates.size();
    const double width = (hi - lo) / static_cast<double>(kBins);
    edge_values_.resize(m * (kBins + 1));
    std::array<double, kBins> ceiling{};
    ceiling.fill(kInfinity);
    for (std::size_t r = 0; r < m; ++r) {
      double* values = &edge_values_[r * (kBins + 1)];
      for (std::size_t e = 0; e <= kBins; ++e) {
        values[e] = candidates[r](lo + width * static_cast<double>(e));
      }
      for (std::size_t g = 0; g < kBins; ++g) {
        ceiling[g] = std::min(ceiling[g], std::max(values[g], values[g + 1]));
      }
    }
    live_.clear();
    for (std::size_t r = 0; r < m; ++r) {
      const Piece& q = candidates[r];
      for (std::size_t g = 0; g < kBins; ++g) {
        const double from = std::max(lo + width * static_cast<double>(g), q.needed_lo);
        const double to = std::min(lo + width * static_cast<double>(g + 1), q.needed_hi);
        if (!(from <= to)) {
          continue;
        }
        const double lowest = q.min_over(from, to);
        const double limit = std::min(ceiling[g], bound);
        if (lowest <= limit + 1e-10 * (1.0 + std::abs(limit))) {
          live_.push_back(q);
          break;
        }
      }
    }
    if (live_.size() <= 1) {
      out = live_;
      for (Piece& q : out) {
        q.tile_lo = -kInfinity;
        q.tile_hi = kInfinity;
      }
      return;
    }
    // 2. Sweep the envelope from lo to hi.
    const std::size_t n_live = live_.size();
    keep_.assign(n_live, false);
    entry_.resize(n_live);
    const double eps = 1e-12 * (hi - lo) + 1e-15;
    tile_lo_.assign(n_live, kInfinity);
    tile_hi_.assign(n_live, -kInfinity);
    std::size_t current = lowest_at(lo, [](std::size_t) { return true; });
    keep_[current] = true;
    tile_lo_[current] = -kInfinity;
    double w = lo;
    for (std::size_t step = 0; step < 4 * n_live + 8; ++step) {
      const double depth = 1e-11 * (1.0 + std::abs(live_[current](w)));
      double next_w = kInfinity;
      for (std::size_t r = 0; r < n_live; ++r) {
        entry_[r] = r == current ? kInfinity
                                 : first_drop_below(live_[r], live_[current], w, hi, eps, depth);
        next_w = std::min(next_w, entry_[r]);
      }
      if (!(next_w <= hi)) {
        break;
      }
      tile_hi_[current] = std::max(tile_hi_[current], next_w);
      current = lowest_at(next_w, [&](std::size_t r) { return entry_[r] <= next_w + eps; });
      keep_[current] = true;
      tile_lo_[current] = std::min(tile_lo_[current], next_w);
      w = next_w;
    }
    tile_hi_[current] = kInfinity;
    for (std::size_t r = 0; r < n_live; ++r) {
      if (keep_[r]) {
        out.push_back(live_[r]);
        out.back().tile_lo = tile_lo_[r];
        out.back().tile_hi = tile_hi_[r];
      }
    }
  }

 private:
  // Among the live pieces passing `eligible`, the lowest at w, ties broken by
  // the smaller slope, then the smaller curvature (the lowest just after w).
  template <typename Eligible>
  std::size_t lowest_at(double w, Eligible eligible) const {
    std::size_t best = live_.size();
    for (std::size_t r = 0; r < live_.size(); ++r) {
      if (!eligible(r)) {
        continue;
      }
      if (best == live_.size()) {
        best = r;
        continue;
      }
      const double v = live_[r](w);
      const double vb = live_[best](w);
      const double tie = 1e-12 * (1.0 + std::abs(vb));
      if (v < vb - tie) {
        best = r;
      } else if (v <= vb + tie) {
        const double s = live_[r].slope(w);
        const double sb = live_[best].slope(w);
        if (s < sb || (s == sb && live_[r].a < live_[best].a)) {
          best = r;
        }
      }
    }
    return best;
  }

  std::vector<double> edge_values_;
  std::vector<double> tile_lo_;
  std::vector<double> tile_hi_;
  std::vector<Piece> live_;
  std::vector<bool> keep_;
  std::vector<double> entry_;
};

// Range of knot values v at candidate j with sum (y_p - v)^2 <= budget over
// the points p at c_j (eq. 3); false if no value is that close.
bool value_range(const Problem& p, std::size_t j, double budget, double& lo, double& hi) {
  const std::size_t first = p.candidate_first[j];
  const std::size_t last = p.candidate_last[j];
  const auto count = static_cast<double>(last - first);
  double mean = 0.0;
  for (std::size_t i = first; i < last; ++i) {
    mean += p.y[i];
  }
  mean /= count;
  double scatter = 0.0;
  for (std::size_t i = first; i < last; ++i) {
    scatter += (p.y[i] - mean) * (p.y[i] - mean);
  }
  const double slack = budget * (1.0 + 1e-9) + 1e-9 - scatter;  // margins for rounding only
  if (!(slack >= 0.0)) {
    return false;
  }
  const double half_width = std::sqrt(slack / count);
  const double margin = 1e-9 * (1.0 + half_width + std::abs(mean));
  lo = mean - half_width - margin;
  hi = mean + half_width + margin;
  return true;
}

// SSE of the unconstrained least-squares line through a segment's points
// (the segment term minimised over both end values), from centred moments in
// t, less a rounding margin: it serves as a lower bound.
double line_sse(const SegmentQuadratic& s) noexcept {
  // (1 - t)^2 + 2 t (1 - t) + t^2 = 1 and t (1 - t) + t^2 = t give the count and sum of t.
  const double count = s.uu + 2.0 * s.uw + s.ww;
  if (!(count > 0.0)) {
    return 0.0;
  }
  const double sum_y = s.yu + s.yw;
  const double sum_t = s.uw + s.ww;
  const double scatter_y = std::max(s.yy - sum_y * sum_y / count, 0.0);
  const double scatter_t = s.ww - sum_t * sum_t / count;
  const double covariance = s.yw - sum_t * sum_y / count;
  double sse = scatter_y;
  if (scatter_t > 1e-14 * count) {
    sse = std::clamp(scatter_y - covariance * covariance / scatter_t, 0.0, scatter_y);
  } else {
    sse = 0.0;  // (nearly) one abscissa: no useful bound
  }
  return std::max(sse - 1e-9 * (1.0 + scatter_y), 0.0);
}

// Bounds that let the programme discard partial fits which cannot lead to an
// optimum for any segment count (branch and bound; the programme stays exact):
//  - upper[K] >= the optimal SSE with K segments: the continuous fit through the
//    knots of the optimal DIScontinuous K-segment fit on the same candidates;
//  - suffix[s][j] <= the SSE of any continuous fit of the points from c_j on
//    with s segments: the optimal discontinuous fit of those points (a
//    continuous fit is a discontinuous one), by an ordinary segment DP;
//    suffix_after[s][j] the same for the points after c_j.
// A partial fit ending at knot j after k segments with cost V can only be
// part of an optimal K-segment fit if V + suffix[K - k][j] <= upper[K], and
// its value v at c_j only if (points at c_j: sum (y - v)^2) <= upper[K] -
// min V - suffix_after[K - k][j].
struct Bounds {
  std::vector<double> upper;                      // [K], +inf where infeasible
  std::vector<std::vector<double>> suffix;        // [s][j]
  std::vector<std::vector<double>> suffix_after;  // [s][j]
};

Bounds branch_bounds(const Problem& p, std::size_t segments_max, double min_length) {
  const std::size_t candidates = p.candidates();
  // line[i C + j]: the segment's points from c_i on; line_after: those after c_i.
  std::vector<double> line(candidates * candidates, kInfinity);
  std::vector<double> line_after(candidates * candidates, kInfinity);
  for (std::size_t i = 0; i + 1 < candidates; ++i) {
    for (std::size_t j = i + 1; j < candidates; ++j) {
      if (segment_allowed(p, i, j, min_length)) {
        line[i * candidates + j] = line_sse(segment_quadratic(
            p, p.candidate_first[i], p.segment_begin(j), p.candidate_x(i), p.candidate_x(j)));
        line_after[i * candidates + j] = line_sse(segment_quadratic(
            p, p.candidate_last[i], p.segment_begin(j), p.candidate_x(i), p.candidate_x(j)));
      }
    }
  }
  Bounds bounds;
  // Backward: suffix[s][j] = min over j' of line(j, j') + suffix[s - 1][j'].
  bounds.suffix.assign(segments_max + 1, std::vector<double>(candidates, kInfinity));
  bounds.suffix[0][candidates - 1] = 0.0;
  for (std::size_t s = 1; s <= segments_max; ++s) {
    for (std::size_t j = 0; j + 1 < candidates; ++j) {
      double best = kInfinity;
      for (std::size_t next = j + 1; next < candidates; ++next) {
        best = std::min(best, line[j * candidates + next] + bounds.suffix[s - 1][next]);
      }
      bounds.suffix[s][j] = best;
    }
  }
  bounds.suffix_after.assign(segments_max + 1, std::vector<double>(candidates, kInfinity));
  for (std::size_t s = 1; s <= segments_max; ++s) {
    for (std::size_t j = 0; j + 1 < candidates; ++j) {
      double best = kInfinity;
      for (std::size_t next = j + 1; next < candidates; ++next) {
        best = std::min(best, line_after[j * candidates + next] + bounds.suffix[s - 1][next]);
      }
      bounds.suffix_after[s][j] = best;
    }
  }
  // Forward with back-pointers for the knots of the discontinuous optimum.
  std::vector<std::vector<double>> prefix(segments_max + 1,
                                          std::vector<double>(candidates, kInfinity));
  std::vector<std::vector<std::size_t>> from(segments_max + 1,
                                             std::vector<std::size_t>(candidates, 0));
  prefix[0][0] = 0.0;
  for (std::size_t k = 1; k <= segments_max; ++k) {
    for (std::size_t j = 1; j < candidates; ++j) {
      for (std::size_t i = 0; i < j; ++i) {
        const double value = prefix[k - 1][i] + line[i * candidates + j];
        if (value < prefix[k][j]) {
          prefix[k][j] = value;
          from[k][j] = i;
        }
      }
    }
  }
  bounds.upper.assign(segments_max + 1, kInfinity);
  for (std::size_t k = 1; k <= segments_max; ++k) {
    if (!std::isfinite(prefix[k][candidates - 1])) {
      continue;
    }
    std::vector<double> knots(k + 1);
    std::size_t j = candidates - 1;
    for (std::size_t level = k; level > 0; --level) {
      knots[level] = p.candidate_x(j);
      j = from[level][j];
    }
    knots[0] = p.candidate_x(j);
    std::vector<double> values;
    if (!direct_knot_values(p, knots, values)) {
      continue;
    }
    double sse = 0.0;
    std::size_t s = 0;
    for (std::size_t i = 0; i < p.points(); ++i) {
      while (s + 2 < knots.size() && p.x[i] >= knots[s + 1]) {
        ++s;
      }
      const double t = (p.x[i] - knots[s]) / (knots[s + 1] - knots[s]);
      const double r = p.y[i] - (values[s] + t * (values[s + 1] - values[s]));
      sse += r * r;
    }
    // Margin for rounding between this direct sum and the programme's sums.
    bounds.upper[k] = sse * (1.0 + 1e-9) + 1e-12 * static_cast<double>(p.points());
  }
  return bounds;
}

// Optimal knot candidate indices for every segment count min..max_segments
// (empty where none is feasible; counts below min_segments are not optimal).
std::vector<std::vector<std::size_t>> optimal_knot_sets(const Problem& p, std::size_t min_segments,
                                                        std::size_t max_segments, double min_length,
                                                        const std::atomic<bool>* stop) {
  const std::size_t candidates = p.candidates();
  const std::size_t segments_max = std::min(max_segments, candidates - 1);
  const Bounds bounds = branch_bounds(p, segments_max, min_length);

  // table[k * candidates + j]: the pieces of V_k(j, .).
  std::vector<std::vector<Piece>> table((segments_max + 1) * candidates);
  table[0].push_back(Piece{});
  std::vector<std::vector<Piece>> pending(segments_max + 1);
  // Smallest value of each stored value function (its lowest piece minimum).
  std::vector<double> state_floor((segments_max + 1) * candidates, kInfinity);
  state_floor[0] = 0.0;
  std::vector<SegmentQuadratic> segments(candidates);
  std::vector<double> segment_floor(candidates);
  EnvelopePruner pruner;
  for (std::size_t j = 1; j < candidates; ++j) {
    throw_if_stopped(stop);
    const std::size_t k_max = std::min(j, segments_max);
    // Budget for the residuals of the points at c_j given a lower bound on
    // the partial fit's cost (eq. 3 with the bounds); never above the always
    // valid, loose budget of a whole optimal fit.
    const auto value_budget = [&](std::size_t k, double prefix_floor) {
      double loose_budget = -kInfinity;
      double budget = -kInfinity;
      for (std::size_t total = std::max(k, min_segments); total <= segments_max; ++total) {
        if (!std::isfinite(bounds.upper[total])) {
          continue;
        }
        loose_budget = std::max(loose_budget, bounds.upper[total]);
        if (j + 1 == candidates) {
          // The last knot's points belong to the last segment (prefix).
          if (total == k) {
            budget = std::max(budget, bounds.upper[total]);
          }
        } else if (total > k && std::isfinite(bounds.suffix_after[total - k][j])) {
          budget = std::max(budget,
                            bounds.upper[total] - prefix_floor - bounds.suffix_after[total - k][j]);
        }
      }
      return std::min(budget, loose_budget);
    };
    for (std::size_t i = 0; i < j; ++i) {
      if (segment_allowed(p, i, j, min_length)) {
        segments[i] = segment_quadratic(p, p.candidate_first[i], p.segment_begin(j),
                                        p.candidate_x(i), p.candidate_x(j));
        segment_floor[i] = line_sse(segments[i]);
      } else {
        segment_floor[i] = kInfinity;
      }
    }
    for (std::size_t k = 1; k <= k_max; ++k) {
      // threshold: the largest cost a partial fit (k, j) may have.
      double threshold = -kInfinity;
      for (std::size_t total = std::max(k, min_segments); total <= segments_max; ++total) {
        const double rest = bounds.suffix[total - k][j];
        if (std::isfinite(bounds.upper[total]) && std::isfinite(rest)) {
          threshold = std::max(threshold, bounds.upper[total] - rest);
        }
      }
      const double limit = threshold + 1e-9 * (1.0 + std::abs(threshold));
      // A first, wider value range from a lower bound on every candidate's cost.
      double floor_bound = kInfinity;
      for (std::size_t i = 0; i < j; ++i) {
        floor_bound =
            std::min(floor_bound, state_floor[(k - 1) * candidates + i] + segment_floor[i]);
      }
      double lo = 0.0;
      double hi = 0.0;
      if (floor_bound == kInfinity || !value_range(p, j, value_budget(k, floor_bound), lo, hi)) {
        continue;
      }
      std::vector<Piece>& candidates_k = pending[k];
      candidates_k.clear();
      for (std::size_t i = 0; i < j; ++i) {
        if (!std::isfinite(segment_floor[i])) {
          continue;
        }
        const std::vector<Piece>& previous = table[(k - 1) * candidates + i];
        for (std::size_t r = 0; r < previous.size(); ++r) {
          // The new piece is at least the old one's minimum plus the line's SSE.
          if (previous[r].floor() + segment_floor[i] > limit) {
            continue;
          }
          Piece next = compose(previous[r], segments[i]);
          if (!(next.needed_lo <= hi && next.needed_hi >= lo)) {
            continue;
          }
          next.from_candidate = static_cast<std::uint32_t>(i);
          next.from_piece = static_cast<std::uint32_t>(r);
          candidates_k.push_back(next);
        }
      }
      if (candidates_k.empty()) {
        continue;
      }
      double prefix_floor = kInfinity;
      for (const Piece& q : candidates_k) {
        prefix_floor = std::min(prefix_floor, q.floor());
      }
      if (!value_range(p, j, value_budget(k, prefix_floor), lo, hi)) {
        continue;
      }
      std::vector<Piece>& stored = table[k * candidates + j];
      pruner.prune(candidates_k, lo, hi, threshold, stored);
      for (const Piece& q : stored) {
        state_floor[k * candidates + j] = std::min(state_floor[k * candidates + j], q.floor());
      }
    }
  }
  std::vector<std::vector<std::size_t>> sets(segments_max + 1);
  for (std::size_t k = 1; k <= segments_max; ++k) {
    const std::vector<Piece>& final_pieces = table[k * candidates + candidates - 1];
    if (final_pieces.empty()) {
      continue;
    }
    // The optimum's last value lies in the range of eq. 3 (where the stored
    // pieces are exact).
    double lo = 0.0;
    double hi = 0.0;
    value_range(p, candidates - 1, bounds.upper[k], lo, hi);
    std::size_t best = 0;
    for (std::size_t r = 1; r < final_pieces.size(); ++r) {
      if (final_pieces[r].min_over(lo, hi) < final_pieces[best].min_over(lo, hi)) {
        best = r;
      }
    }
    std::vector<std::size_t> knots(k + 1);
    std::size_t j = candidates - 1;
    std::size_t r = best;
    for (std::size_t level = k; level > 0; --level) {
      knots[level] = j;
      const Piece& piece = table[level * candidates + j][r];
      j = piece.from_candidate;
      r = piece.from_piece;
    }
    knots[0] = j;
    sets[k] = std::move(knots);
  }
  return sets;
}

// ---- Polish ----------------------------------------------------------------

class Polisher {
 public:
  Polisher(const Problem& p, double min_length, const std::atomic<bool>* stop)
      : p_(p), min_length_(min_length), stop_(stop) {}

  // Moves interior knots (normalized `knots`, original-unit `knots_original`)
  // by golden-section searches, one knot at a time, keeping only improvements.
  void run(std::vector<double>& knots, std::vector<double>& knots_original) {
    knot_segments(p_, knots, segments_);
    double sse = solve_knot_values(segments_, values_, diagonal_, rhs_);
    if (!std::isfinite(sse)) {
      return;
    }
    constexpr int kMaxSweeps = 6;
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
      throw_if_stopped(stop_);
      const double sweep_start = sse;
      for (std::size_t k = 1; k + 1 < knots.size(); ++k) {
        sse = polish_knot(knots, knots_original, k, sse);
      }
      if (!(sse < sweep_start * (1.0 - 1e-9))) {
        break;
      }
    }
  }

 private:
  double sse_with_knot_at(const std::vector<double>& knots, std::size_t k, double position) {
    trial_ = segments_;
    const auto begin = p_.x.begin();
    const std::size_t left_first =
        static_cast<std::size_t>(std::lower_bound(begin, p_.x.end(), knots[k - 1]) - begin);
    const std::size_t middle =
        static_cast<std::size_t>(std::lower_bound(begin, p_.x.end(), position) - begin);
    const std::size_t right_last =
        k + 2 == knots.size()
            ? p_.points()
            : static_cast<std::size_t>(std::lower_bound(begin, p_.x.end(), knots[k + 1]) - begin);
    trial_[k - 1] = segment_quadratic(p_, k == 1 ? 0 : left_first, middle, knots[k - 1], position);
    trial_[k] = segment_quadratic(p_, middle, right_last, position, knots[k + 1]);
    return solve_knot_values(trial_, trial_values_, diagonal_, rhs_);
  }

  bool respects_min_length(const std::vector<double>& knots_original, std::size_t k,
                           double position_original) const {
    const double gap = std::max(min_length_, 0.0);
    return position_original - knots_original[k - 1] >= gap &&
           knots_original[k + 1] - position_original >= gap &&
           position_original > knots_original[k - 1] && position_original < knots_original[k + 1];
  }

  double polish_knot(std::vector<double>& knots, std::vector<double>& knots_original, std::size_t k,
                     double sse) {
    // Search between the neighbouring candidates (the programme already chose
    // the best candidate), inside the neighbours' minimum-length margins.
    const double position = knots[k];
    const double gap = min_length_ / p_.x_scale * (1.0 + 1e-9) + 1e-12;
    double lo = knots[k - 1] + gap;
    double hi = knots[k + 1] - gap;
    const std::size_t candidates = p_.candidates();
    std::size_t above = 0;
    while (above < candidates && !(p_.candidate_x(above) > position)) {
      ++above;
    }
    if (above < candidates) {
      hi = std::min(hi, p_.candidate_x(above));
    }
    std::size_t below = above;
    while (below > 0 && !(p_.candidate_x(below - 1) < position)) {
      --below;
    }
    if (below > 0) {
      lo = std::max(lo, p_.candidate_x(below - 1));
    }
    if (!(hi > lo)) {
      return sse;
    }
    double best_position = position;
    double best_sse = sse;
    auto consider = [&](double at) {
      const double value = sse_with_knot_at(knots, k, at);
      if (value < best_sse) {
        best_sse = value;
        best_position = at;
      }
      return value;
    };
    // Golden-section search on [lo, hi]: 40 steps shrink the bracket 1e-8-fold.
    constexpr double kGolden = 0.6180339887498949;
    constexpr int kSteps = 40;
    double a = lo;
    double b = hi;
    double c = b - kGolden * (b - a);
    double d = a + kGolden * (b - a);
    double fc = consider(c);
    double fd = consider(d);
    for (int step = 0; step < kSteps; ++step) {
      if (fc < fd) {
        b = d;
        d = c;
        fd = fc;
        c = b - kGolden * (b - a);
        fc = consider(c);
      } else {
        a = c;
        c = d;
        fc = fd;
        d = a + kGolden * (b - a);
        fd = consider(d);
      }
    }
    if (!(best_sse < sse)) {
      return sse;
    }
    const double best_original = p_.x_offset + p_.x_scale * best_position;
    if (!respects_min_length(knots_original, k, best_original)) {
      return sse;
    }
    knots[k] = best_position;
    knots_original[k] = best_original;
    knot_segments(p_, knots, segments_);
    return solve_knot_values(segments_, values_, diagonal_, rhs_);
  }

  const Problem& p_;
  double min_length_;
  const std::atomic<bool>* stop_;
  std::vector<SegmentQuadratic> segments_;
  std::vector<SegmentQuadratic> trial_;
  std::vector<double> values_;
  std::vector<double> trial_values_;
  std::vector<long double> diagonal_;
  std::vector<long double> rhs_;
};

PiecewiseLinearFit fit_from_candidates(const Problem& p, const std::vector<std::size_t>& set) {
  std::vector<double> knots;
  std::vector<double> knots_original;
  for (const std::size_t m : set) {
    knots.push_back(p.candidate_x(m));
    knots_original.push_back(p.candidate_x_original(m));
  }
  PiecewiseLinearFit fit;
  if (!make_fit(p, knots, knots_original, fit)) {
    throw InputError(kWhere, "internal: a knot value is undetermined");  // cannot happen
  }
  return fit;
}

// Polishes `knots` and replaces `fit` (the fit at those knots) if that lowers its SSE.
void polish_if_better(const Problem& p, Polisher& polisher, std::vector<double> knots,
                      std::vector<double> knots_original, PiecewiseLinearFit& fit) {
  polisher.run(knots, knots_original);
  PiecewiseLinearFit polished;
  if (make_fit(p, knots, knots_original, polished) && polished.sse <= fit.sse) {
    polished.sse_before_polish = fit.sse_before_polish;
    fit = std::move(polished);
  }
}

// A K-segment start from the (K-1)-segment fit `fewer` with a knot added at
// the middle of its most populated segment that leaves room for two minimum
// lengths (the same function, so no worse than `fewer`), polished; replaces
// `fit` if better.
void refit_from_fewer_segments(const Problem& p, Polisher& polisher, double min_length,
                               const PiecewiseLinearFit& fewer, PiecewiseLinearFit& fit) {
  std::size_t best_segment = fewer.segments;
  std::size_t most_points = 0;
  for (std::size_t s = 0; s < fewer.segments; ++s) {
    const double a = fewer.knots_x[s];
    const double b = fewer.knots_x[s + 1];
    if (!(b - a >= 2.0 * min_length * (1.0 + 1e-9))) {
      continue;
    }
    const auto begin = p.x_original.begin();
    const auto inside = static_cast<std::size_t>(std::lower_bound(begin, p.x_original.end(), b) -
                                                 std::lower_bound(begin, p.x_original.end(), a));
    if (inside > most_points) {
      most_points = inside;
      best_segment = s;
    }
  }
  if (best_segment == fewer.segments) {
    return;
  }
  std::vector<double> knots_original = fewer.knots_x;
  const double middle = 0.5 * (knots_original[best_segment] + knots_original[best_segment + 1]);
  knots_original.insert(knots_original.begin() + static_cast<std::ptrdiff_t>(best_segment) + 1,
                        middle);
  std::vector<double> knots;
  knots.reserve(knots_original.size());
  for (const double value : knots_original) {
    knots.push_back((value - p.x_offset) / p.x_scale);
  }
  knots.front() = 0.0;
  knots.back() = 1.0;
  PiecewiseLinearFit start;
  if (!make_fit(p, knots, knots_original, start)) {
    return;
  }
  polish_if_better(p, polisher, knots, knots_original, start);
  if (start.sse < fit.sse) {
    start.sse_before_polish = fit.sse_before_polish;
    fit = std::move(start);
  }
}

}  // namespace

double PiecewiseLinearFit::operator()(double x) const noexcept {
  if (knots_x.empty()) {
    return 0.0;
  }
  if (!(x > knots_x.front())) {
    return knots_y.front();
  }
  if (!(x < knots_x.back())) {
    return knots_y.back();
  }
  const auto after = std::upper_bound(knots_x.begin(), knots_x.end(), x);
  const auto k = static_cast<std::size_t>(after - knots_x.begin()) - 1;
  const double t = (x - knots_x[k]) / (knots_x[k + 1] - knots_x[k]);
  return knots_y[k] + t * (knots_y[k + 1] - knots_y[k]);
}

FitResult fit_piecewise_linear(const std::vector<double>& x, const std::vector<double>& y,
                               const FitOptions& options, const std::atomic<bool>* stop) {
  const Problem p = prepare(x, y, options);
  const std::vector<std::vector<std::size_t>> sets = optimal_knot_sets(
      p, options.min_segments, options.max_segments, options.min_segment_length, stop);
  FitResult result;
  result.noise_sigma = difference_noise_sigma(x, y);
  Polisher polisher(p, options.min_segment_length, stop);
  for (std::size_t k = options.min_segments; k < sets.size(); ++k) {
    if (sets[k].empty()) {
      continue;
    }
    PiecewiseLinearFit fit = fit_from_candidates(p, sets[k]);
    if (options.polish && k > 1) {
      std::vector<double> knots;
      for (const std::size_t m : sets[k]) {
        knots.push_back(p.candidate_x(m));
      }
      std::vector<double> knots_original = fit.knots_x;
      polish_if_better(p, polisher, knots, knots_original, fit);
      // Polish can lift the fit with one segment fewer below this one; then
      // start again from that fit with one knot more.
      if (!result.fits.empty() && result.fits.back().segments + 1 == k &&
          result.fits.back().sse < fit.sse) {
        refit_from_fewer_segments(p, polisher, options.min_segment_length, result.fits.back(), fit);
      }
    }
    result.fits.push_back(std::move(fit));
  }
  if (result.fits.empty()) {
    throw InputError(kWhere, fmt::format("no segment count in {}..{} can be fitted with segments "
                                         "of at least {} over an x range of {}",
                                         options.min_segments, options.max_segments,
                                         options.min_segment_length, p.x_scale));
  }
  std::vector<double> sse;
  std::vector<std::size_t> counts;
  for (const PiecewiseLinearFit& fit : result.fits) {
    sse.push_back(fit.sse);
    counts.push_back(fit.segments);
  }
  result.chosen = choose_segment_count(sse, counts, p.points(), result.noise_sigma, p.y_scale);
  return result;
}

PiecewiseLinearFit brute_force_piecewise_linear(const std::vector<double>& x,
                                                const std::vector<double>& y, std::size_t segments,
                                                const FitOptions& options) {
  FitOptions checked = options;
  checked.min_segments = segments;
  checked.max_segments = std::max(segments, options.max_segments);
  const Problem p = prepare(x, y, checked);
  const std::size_t candidates = p.candidates();
  PiecewiseLinearFit best;
  best.sse = kInfinity;
  if (segments + 1 > candidates) {
    return best;
  }
  // Every increasing choice of the interior knots among candidates 1..C-2.
  std::vector<std::size_t> set(segments + 1);
  set[0] = 0;
  set[segments] = candidates - 1;
  std::vector<std::size_t> interior(segments - 1);
  std::iota(interior.begin(), interior.end(), std::size_t{1});
  while (true) {
    std::copy(interior.begin(), interior.end(), set.begin() + 1);
    bool allowed = true;
    for (std::size_t s = 0; s < segments && allowed; ++s) {
      allowed = segment_allowed(p, set[s], set[s + 1], options.min_segment_length);
    }
    if (allowed) {
      PiecewiseLinearFit fit = fit_from_candidates(p, set);
      if (fit.sse < best.sse) {
        best = std::move(fit);
      }
    }
    // Next combination of segments - 1 out of 1..C-2 in lexicographic order.
    std::size_t r = interior.size();
    while (r > 0 && interior[r - 1] == candidates - 2 - (interior.size() - r)) {
      --r;
    }
    if (r == 0) {
      break;
    }
    ++interior[r - 1];
    for (std::size_t q = r; q < interior.size(); ++q) {
      interior[q] = interior[q - 1] + 1;
    }
  }
  return best;
}

double difference_noise_sigma(const std::vector<double>& x, const std::vector<double>& y) {
  check_data(x, y);
  if (x.size() < 2) {
    throw InputError(kWhere,
                     fmt::format("{} point(s): the noise estimate needs at least 2", x.size()));
  }
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&x](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  double sum = 0.0;
  for (std::size_t i = 1; i < order.size(); ++i) {
    const double d = y[order[i]] - y[order[i - 1]];
    sum += d * d;
  }
  return std::sqrt(sum / (2.0 * static_cast<double>(x.size() - 1)));
}

}  // namespace gearshift::fit
