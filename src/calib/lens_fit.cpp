#include "divcam/calib/lens_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "divcam/core/autocorrelation.hpp"
#include "divcam/core/error.hpp"
#include "divcam/core/median.hpp"
#include "divcam/model/arc_fit.hpp"

namespace divcam::calib {
namespace {

constexpr int kMaxGlobals = 4;  // alpha, alpha2, center u, center v

// Eq. 1 with the distortion center moved by `center_px`.
struct Sensor {
  Vec2 size;
  double diagonal;
  double pixels_per_unit;

  Sensor(int width, int height)
      : size(width, height), diagonal(size.norm()), pixels_per_unit(0.5 * diagonal) {}

  Vec2 normalized(const Vec2& pixel, const Vec2& center_px) const {
    return (2.0 * (pixel - center_px) + Vec2::Ones() - size) / diagonal;
  }
};

struct Globals {
  double alpha, alpha2, cu, cv;

  explicit Globals(const LensParams& p)
      : alpha(p.alpha), alpha2(p.alpha2), cu(p.center_px.x()), cv(p.center_px.y()) {}
  double& operator[](int i) { return i == 0 ? alpha : i == 1 ? alpha2 : i == 2 ? cu : cv; }
  LensParams lens() const { return {alpha, alpha2, {cu, cv}}; }
};

// The first Eq. 34 step x1 = x / (1 + alpha x^2); a plain Eq. 3.
Vec2 first_step(const Vec2& x, double alpha) { return x / (1.0 + alpha * x.squaredNorm()); }

// Signed distance in pixels of `pixel` to the arc of the line (theta, e) under the lens:
// f / |grad_x f| with f = <u, x1> + e (1 + alpha2 x1^2) (see the header).
double arc_residual(const Sensor& sensor, const Vec2& pixel, double theta, double e,
                    const Globals& g) {
  const Vec2 x = sensor.normalized(pixel, {g.cu, g.cv});
  const double q1 = 1.0 + g.alpha * x.squaredNorm();
  const Vec2 x1 = x / q1;
  const Vec2 u(std::cos(theta), std::sin(theta));
  const double f = u.dot(x1) + e * (1.0 + g.alpha2 * x1.squaredNorm());
  // grad_x f = J1^T (u + 2 e alpha2 x1), J1 = dx1/dx = (q1 I - 2 alpha x x^T) / q1^2.
  const Vec2 grad_xi = u + 2.0 * e * g.alpha2 * x1;
  const Vec2 grad = (q1 * grad_xi - 2.0 * g.alpha * x * x.dot(grad_xi)) / (q1 * q1);
  return sensor.pixels_per_unit * f / grad.norm();
}

// Huber loss: quadratic within delta, linear outside.
double huber(double r, double delta) {
  const double a = std::abs(r);
  return a <= delta ? 0.5 * r * r : delta * (a - 0.5 * delta);
}
double huber_weight(double r, double delta) {
  const double a = std::abs(r);
  return a <= delta ? 1.0 : delta / a;
}

double median_abs(std::vector<double> values) {
  if (values.empty()) return 0.0;
  for (double& v : values) v = std::abs(v);
  return upper_median(values);
}

// The start for one line with the lens held: the constrained arc fit (Eq. 29) of the
// model library on the points after the first Eq. 34 step, with the second step's alpha.
// Where it finds no arc (degenerate points), the chord through the end points.
void fit_line_for_lens(const Sensor& sensor, const EdgeLine& line, const Globals& g,
                       LineFit& out) {
  std::vector<Vec2> x1;
  x1.reserve(line.points.size());
  for (const Vec2& p : line.points) x1.push_back(first_step(sensor.normalized(p, {g.cu, g.cv}), g.alpha));
  model::Vec3 l;
  if (const auto arc = model::fit_arc(x1, g.alpha2)) {
    l = arc->line;
  } else {
    const Vec2 chord = x1.back() - x1.front();
    l << -chord.y(), chord.x(), chord.y() * x1.front().x() - chord.x() * x1.front().y();
  }
  const double norm = l.head<2>().norm();
  out.theta = std::atan2(l.y(), l.x());
  out.e = l.z() / norm;
}

// The normal equations' matrix is block-arrow shaped: the g free globals couple with
// every line, each line's (theta, e) only with the globals and itself. Eliminating the
// 2x2 line blocks (Schur complement) solves it in O(lines) instead of O(lines^3).
struct BlockArrow {
  Eigen::MatrixXd schur;  // g x g: the globals' block of H^-1 is its inverse

  // x = H^-1 b, H given densely with the globals first; false when a block is singular.
  bool solve(const Eigen::MatrixXd& h, const Eigen::VectorXd& b, int g, Eigen::VectorXd& x) {
    const int lines = (static_cast<int>(b.size()) - g) / 2;
    schur = h.topLeftCorner(g, g);
    Eigen::VectorXd reduced = b.head(g);
    for (int l = 0; l < lines; ++l) {
      const int o = g + 2 * l;
      const Eigen::Matrix2d d = h.block<2, 2>(o, o);
      if (!(std::abs(d.determinant()) > 0.0)) return false;
      const Eigen::Matrix2d d_inv = d.inverse();
      const Eigen::MatrixXd coupling = h.block(0, o, g, 2);
      schur -= coupling * d_inv * coupling.transpose();
      reduced -= coupling * (d_inv * b.segment<2>(o));
    }
    x.resize(b.size());
    if (g > 0) x.head(g) = schur.ldlt().solve(reduced);
    for (int l = 0; l < lines; ++l) {
      const int o = g + 2 * l;
      x.segment<2>(o) = h.block<2, 2>(o, o).inverse() * (b.segment<2>(o) - h.block(0, o, g, 2).transpose() * x.head(g));
    }
    return x.allFinite();
  }
};

class JointFit {
 public:
  JointFit(std::span<const EdgeLine> lines, const Sensor& sensor, const LensParams& start,
           const FreeParams& free)
      : lines_(lines), sensor_(sensor), globals_(start) {
    if (free.alpha) free_globals_.push_back(0);
    if (free.alpha2) free_globals_.push_back(1);
    if (free.center) {
      free_globals_.push_back(2);
      free_globals_.push_back(3);
    }
    fits_.resize(lines.size());
    for (std::size_t l = 0; l < lines.size(); ++l) {
      fit_line_for_lens(sensor_, lines[l], globals_, fits_[l]);
      fits_[l].residuals_px.resize(lines[l].points.size());
      fits_[l].inlier.assign(lines[l].points.size(), 1);
    }
    parameters_ = static_cast<int>(free_globals_.size() + 2 * lines.size());
  }

  LensFit run() {
    update_residuals();
    int iterations = 0;
    // Outer loop: re-estimate the noise scale, reject outliers, re-weight (IRLS), until
    // the inliers stay and the scale moves by less than 1 %.
    for (int round = 0; round < 4; ++round) {
      const double sigma = robust_sigma();
      const double previous_delta = delta_;
      delta_ = std::max(1.345 * sigma, 1e-3);
      const double outlier = std::max(6.0 * sigma, 0.05);
      bool changed = false;
      for (auto& fit : fits_) {
        for (std::size_t i = 0; i < fit.inlier.size(); ++i) {
          const std::uint8_t inlier = std::abs(fit.residuals_px[i]) <= outlier;
          changed = changed || inlier != fit.inlier[i];
          fit.inlier[i] = inlier;
        }
      }
      if (round > 0 && !changed && std::abs(delta_ - previous_delta) < 0.01 * previous_delta) break;
      iterations += levenberg_marquardt();
    }
    return finish(iterations);
  }

 private:
  struct Row {
    std::array<int, 2 + kMaxGlobals> index;
    std::array<double, 2 + kMaxGlobals> value;
    int size;
  };

  double residual(std::size_t l, std::size_t i, double theta, double e, const Globals& g) const {
    return arc_residual(sensor_, lines_[l].points[i], theta, e, g);
  }

  void update_residuals() {
    for (std::size_t l = 0; l < lines_.size(); ++l) {
      for (std::size_t i = 0; i < lines_[l].points.size(); ++i) {
        fits_[l].residuals_px[i] = residual(l, i, fits_[l].theta, fits_[l].e, globals_);
      }
    }
  }

  double robust_sigma() const {
    std::vector<double> all;
    for (const auto& fit : fits_) all.insert(all.end(), fit.residuals_px.begin(), fit.residuals_px.end());
    return 1.4826 * median_abs(std::move(all));
  }

  double cost() const {
    double total = 0.0;
    for (const auto& fit : fits_) {
      for (std::size_t i = 0; i < fit.residuals_px.size(); ++i) {
        if (fit.inlier[i]) total += huber(fit.residuals_px[i], delta_);
      }
    }
    return total;
  }

  // The Jacobian row of one residual by central differences: one code path for both lens
  // models; 1e-8 relative accuracy is far more than Gauss-Newton needs.
  Row jacobian_row(std::size_t l, std::size_t i) const {
    Row row{};
    const LineFit& fit = fits_[l];
    const auto central = [&](auto&& evaluate, double h) {
      return (evaluate(h) - evaluate(-h)) / (2.0 * h);
    };
    int k = 0;
    for (int gi : free_globals_) {
      const double h = gi < 2 ? 1e-7 : 1e-5;
      row.index[k] = k;
      row.value[k] = central(
          [&](double d) {
            Globals g = globals_;
            g[gi] += d;
            return residual(l, i, fit.theta, fit.e, g);
          },
          h);
      ++k;
    }
    const int base = static_cast<int>(free_globals_.size() + 2 * l);
    row.index[k] = base;
    row.value[k++] = central([&](double d) { return residual(l, i, fit.theta + d, fit.e, globals_); }, 1e-7);
    row.index[k] = base + 1;
    row.value[k++] = central([&](double d) { return residual(l, i, fit.theta, fit.e + d, globals_); }, 1e-7);
    row.size = k;
    return row;
  }

  // Normal equations of the weighted (IRLS) problem at the current parameters, each line's
  // rows further weighted by `line_weights` when given.
  void normal_equations(Eigen::MatrixXd& hessian, Eigen::VectorXd& gradient,
                        std::span<const double> line_weights = {}) const {
    hessian.setZero(parameters_, parameters_);
    gradient.setZero(parameters_);
    for (std::size_t l = 0; l < lines_.size(); ++l) {
      for (std::size_t i = 0; i < lines_[l].points.size(); ++i) {
        if (!fits_[l].inlier[i]) continue;
        const double r = fits_[l].residuals_px[i];
        const double w = huber_weight(r, delta_) * (line_weights.empty() ? 1.0 : line_weights[l]);
        const Row row = jacobian_row(l, i);
        for (int a = 0; a < row.size; ++a) {
          gradient(row.index[a]) += w * row.value[a] * r;
          for (int b = 0; b < row.size; ++b) {
            hessian(row.index[a], row.index[b]) += w * row.value[a] * row.value[b];
          }
        }
      }
    }
  }

  void apply(const Eigen::VectorXd& step) {
    int k = 0;
    for (int gi : free_globals_) globals_[gi] += step(k++);
    for (auto& fit : fits_) {
      fit.theta += step(k++);
      fit.e += step(k++);
    }
  }

  int levenberg_marquardt() {
    double lambda = 1e-4;
    double current = cost();
    Eigen::MatrixXd hessian;
    Eigen::VectorXd gradient;
    int iteration = 0;
    for (; iteration < 50; ++iteration) {
      normal_equations(hessian, gradient);
      bool improved = false;
      while (lambda < 1e12) {
        Eigen::MatrixXd damped = hessian;
        damped.diagonal() += lambda * (hessian.diagonal().array() + 1e-12).matrix();
        Eigen::VectorXd step;
        if (!BlockArrow().solve(damped, -gradient, globals_count(), step)) {
          lambda *= 10.0;
          continue;
        }
        const Globals saved_globals = globals_;
        const std::vector<LineFit> saved_fits = fits_;
        apply(step);
        update_residuals();
        const double trial = cost();
        if (trial <= current) {
          const double gain = current - trial;
          current = trial;
          lambda = std::max(lambda / 10.0, 1e-12);
          improved = true;
          if (gain <= 1e-12 * std::max(current, 1e-30)) return iteration + 1;
          break;
        }
        globals_ = saved_globals;
        fits_ = saved_fits;
        lambda *= 10.0;
      }
      if (!improved) break;
    }
    return iteration;
  }

  LensFit finish(int iterations) {
    LensFit out;
    out.lens = globals_.lens();
    out.iterations = iterations;
    std::vector<double> inlier_abs;
    for (const auto& fit : fits_) {
      out.points += static_cast<int>(fit.residuals_px.size());
      for (std::size_t i = 0; i < fit.residuals_px.size(); ++i) {
        if (fit.inlier[i]) inlier_abs.push_back(std::abs(fit.residuals_px[i]));
      }
    }
    out.inliers = static_cast<int>(inlier_abs.size());
    double sum_sq = 0.0;
    for (double a : inlier_abs) sum_sq += a * a;
    out.rms_px = inlier_abs.empty() ? 0.0 : std::sqrt(sum_sq / static_cast<double>(inlier_abs.size()));
    if (!inlier_abs.empty()) {
      const auto p95 = inlier_abs.begin() + static_cast<std::ptrdiff_t>(0.95 * static_cast<double>(inlier_abs.size() - 1));
      std::nth_element(inlier_abs.begin(), p95, inlier_abs.end());
      out.p95_px = *p95;
    }

    // Covariance sigma^2 (J^T W J)^-1 of the free globals, sigma^2 from the weighted
    // residuals with the degrees of freedom removed, and each line's points counted as
    // n / tau independent ones (their residuals' integrated autocorrelation time along it).
    std::vector<double> effective;
    std::vector<double> ordered;
    for (const auto& fit : fits_) {
      ordered.clear();
      for (std::size_t i = 0; i < fit.residuals_px.size(); ++i)
        if (fit.inlier[i]) ordered.push_back(fit.residuals_px[i]);
      effective.push_back(1.0 / integrated_autocorrelation_time(ordered));
    }
    Eigen::MatrixXd hessian;
    Eigen::VectorXd gradient;
    normal_equations(hessian, gradient, effective);
    double weighted = 0.0;
    double weight_sum = 0.0;
    for (const auto& fit : fits_) {
      for (std::size_t i = 0; i < fit.residuals_px.size(); ++i) {
        if (!fit.inlier[i]) continue;
        const double w = huber_weight(fit.residuals_px[i], delta_);
        weighted += w * fit.residuals_px[i] * fit.residuals_px[i];
        weight_sum += w;
      }
    }
    const double dof = std::max(weight_sum - parameters_, 1.0);
    const double variance = weighted / dof;
    BlockArrow blocks;
    Eigen::VectorXd unused;
    const bool solved = blocks.solve(hessian, gradient, globals_count(), unused);
    const Eigen::MatrixXd globals_covariance =
        solved ? Eigen::MatrixXd(blocks.schur.inverse()) : Eigen::MatrixXd(blocks.schur.rows(), blocks.schur.cols());
    const auto sigma_of = [&](int k) {
      const double v = solved ? globals_covariance(k, k) * variance : std::numeric_limits<double>::quiet_NaN();
      return std::isfinite(v) && v >= 0.0 ? std::sqrt(v) : std::numeric_limits<double>::infinity();
    };
    int k = 0;
    for (int gi : free_globals_) {
      const double s = sigma_of(k++);
      if (gi == 0) out.alpha_sigma = s;
      if (gi == 1) out.alpha2_sigma = s;
      if (gi == 2) out.center_sigma_px.x() = s;
      if (gi == 3) out.center_sigma_px.y() = s;
    }
    out.lines = std::move(fits_);
    return out;
  }

  int globals_count() const { return static_cast<int>(free_globals_.size()); }

  std::span<const EdgeLine> lines_;
  const Sensor& sensor_;
  Globals globals_;
  std::vector<int> free_globals_;
  std::vector<LineFit> fits_;
  int parameters_ = 0;
  double delta_ = 1.0;
};

}  // namespace

double vote_alpha(std::span<const EdgeLine> lines, int width, int height, const Vec2& center_px) {
  const Sensor sensor(width, height);
  std::vector<double> votes;
  for (const auto& line : lines) {
    if (line.points.size() < 3) continue;
    // Free circle A x^2 + <B, x> + C = 0 (algebraic fit, smallest singular vector); with
    // m = -B / 2A and r^2 = m^2 - C/A, the vote 1 / (m^2 - r^2) is A / C.
    Eigen::Matrix4d scatter = Eigen::Matrix4d::Zero();
    for (const Vec2& p : line.points) {
      const Vec2 x = sensor.normalized(p, center_px);
      const Eigen::Vector4d row(x.squaredNorm(), x.x(), x.y(), 1.0);
      scatter += row * row.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(scatter);
    const Eigen::Vector4d circle = eigen.eigenvectors().col(0);
    if (std::abs(circle(3)) < 1e-9) continue;  // a line through the center: no vote
    votes.push_back(circle(0) / circle(3));
  }
  if (votes.empty()) return 0.0;
  return std::clamp(upper_median(votes), -1.0, 1.0);
}

LensFit fit_lens(std::span<const EdgeLine> lines, int width, int height, const LensParams& start,
                 const FreeParams& free) {
  if (lines.empty()) throw Error("no board lines to fit the lens to");
  for (const auto& line : lines) {
    if (line.points.size() < 3) {
      throw Error("board line " + std::to_string(line.board_line) + " has " +
                  std::to_string(line.points.size()) + " edge points; at least 3 are needed");
    }
  }
  const Sensor sensor(width, height);
  return JointFit(lines, sensor, start, free).run();
}

}  // namespace divcam::calib
