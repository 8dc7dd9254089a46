#include "safeprio/optimize/box_transform.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace safeprio::optimize {

BoxTransform::BoxTransform(const Bounds& bounds) : lower_(bounds.lower), upper_(bounds.upper) {
  const auto n = lower_.size();
  if (upper_.size() != n) throw std::invalid_argument("BoxTransform: lower and upper bounds differ in size");
  margin_lower_.resize(n);
  margin_upper_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(lower_[i] < upper_[i]) || !std::isfinite(lower_[i]) || !std::isfinite(upper_[i]))
      throw std::invalid_argument("BoxTransform: bounds[" + std::to_string(i) + "] must be finite with lower < upper");
    const double half = 0.5 * (upper_[i] - lower_[i]);
    margin_lower_[i] = std::min(half, (1.0 + std::abs(lower_[i])) / 20.0);
    margin_upper_[i] = std::min(half, (1.0 + std::abs(upper_[i])) / 20.0);
  }
}

void BoxTransform::to_box(const Eigen::Ref<const Eigen::VectorXd>& genotype, Eigen::Ref<Eigen::VectorXd> out) const {
  for (Eigen::Index i = 0; i < genotype.size(); ++i) {
    const double l = lower_[i], u = upper_[i], al = margin_lower_[i], au = margin_upper_[i];
    double x = genotype[i];
    if (x >= l + al && x <= u - au) {  // interior: exactly the identity
      out[i] = x;
      continue;
    }
    const double start = l - al;  // one half period [l − a_l, u + a_u] maps monotonically onto [l, u]
    const double half_period = u + au - start;
    if (x < start || x > u + au) {
      double y = std::fmod(x - start, 2.0 * half_period);
      if (y < 0.0) y += 2.0 * half_period;
      if (y > half_period) y = 2.0 * half_period - y;
      x = start + y;
    }
    if (x < l + al) {
      x = l + (x - start) * (x - start) / (4.0 * al);
    } else if (x > u - au) {
      x = u - (x - (u + au)) * (x - (u + au)) / (4.0 * au);
    }
    out[i] = std::clamp(x, l, u);  // guards the last ulp of the parabolas
  }
}

Eigen::VectorXd BoxTransform::to_box(const Eigen::VectorXd& genotype) const {
  Eigen::VectorXd out(genotype.size());
  to_box(genotype, out);
  return out;
}

Eigen::VectorXd BoxTransform::from_box(const Eigen::VectorXd& x) const {
  Eigen::VectorXd g(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double l = lower_[i], u = upper_[i], al = margin_lower_[i], au = margin_upper_[i];
    const double xi = std::clamp(x[i], l, u);
    if (xi < l + al) {
      g[i] = l - al + 2.0 * std::sqrt(al * (xi - l));
    } else if (xi > u - au) {
      g[i] = u + au - 2.0 * std::sqrt(au * (u - xi));
    } else {
      g[i] = xi;
    }
  }
  return g;
}

}  // namespace safeprio::optimize
