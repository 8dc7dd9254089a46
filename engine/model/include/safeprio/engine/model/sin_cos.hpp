// sin x and cos x together for the joint angles of forward kinematics.
//
// The argument is reduced to r = x − k π/2, |r| ≤ π/4, by subtracting k π/2
// in three parts (Cody and Waite's method: the first two parts carry 31 and
// 32 significant bits of π/2, so k × part is exact for |k| < 2²¹, the third
// is the double nearest the rest, and the three sum to π/2 within 10⁻³⁷),
// then sin r and cos r are the Taylor polynomials of degree 15 and 16 in
// Horner form: on |r| ≤ π/4 the first omitted terms, r¹⁷/17! and r¹⁸/18!,
// are below 6 × 10⁻¹⁷ relative. Against glibc (tests/engine/model/
// sin_cos_test.cpp): within 1 ulp for |x| ≤ 20, within 2 ulp up to 10⁵,
// where the rounding of the reduced argument adds one. |x| > 10⁵ (no joint turns that far) and NaN go to std::sin/cos.
//
// Two reasons to have it: it costs about a fifth of glibc's sincos in the
// forward-kinematics pass that runs every control step (docs/BENCHMARKS.md,
// "iCub E1/E2"), and it is plain IEEE arithmetic, so it rounds the same on
// every x86-64 CPU, where glibc picks an FMA or an SSE2 variant at run time.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace safeprio::engine {

namespace sin_cos_detail {
constexpr double kTwoOverPi = 0.636619772367581343075535053490057448;
constexpr double kPio2Part1 = 1.57079632673412561417e+00;
constexpr double kPio2Part2 = 6.07710050630396597660e-11;
constexpr double kPio2Part3 = 2.02226624879595063154e-21;
constexpr double kRoundShift = 6755399441055744.0;  // 1.5 × 2⁵²: adding it rounds to an integer
}  // namespace sin_cos_detail

/// The reduction and the polynomials, for a double or, lane by lane, for a
/// GCC vector of doubles (the same operations, so the same bits): `shifted`
/// = x 2/π + 1.5 × 2⁵², an integer-valued double whose lowest mantissa bits
/// are the quadrant k mod 4, and sin r, cos r of r = x − k π/2.
template <class T>
[[gnu::always_inline]] inline void sin_cos_reduced(const T& x, T& shifted, T& sin_r, T& cos_r) {
  using namespace sin_cos_detail;
  shifted = x * kTwoOverPi + kRoundShift;
  const T k = shifted - kRoundShift;
  const T r = ((x - k * kPio2Part1) - k * kPio2Part2) - k * kPio2Part3;
  const T r2 = r * r;
  // sin r = r + r³ Σ (−1)ⁱ r²⁽ⁱ⁻¹⁾ / (2i + 1)!,  cos r = 1 + r² Σ (−1)ⁱ r²⁽ⁱ⁻¹⁾ / (2i)!
  sin_r =
      r + r * r2 *
              (-1.0 / 6.0 +
               r2 * (1.0 / 120.0 +
                     r2 * (-1.0 / 5040.0 +
                           r2 * (1.0 / 362880.0 +
                                 r2 * (-1.0 / 39916800.0 + r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0)))))));
  cos_r =
      1.0 + r2 * (-0.5 +
                  r2 * (1.0 / 24.0 +
                        r2 * (-1.0 / 720.0 +
                              r2 * (1.0 / 40320.0 +
                                    r2 * (-1.0 / 3628800.0 +
                                          r2 * (1.0 / 479001600.0 +
                                                r2 * (-1.0 / 87178291200.0 + r2 * (1.0 / 20922789888000.0))))))));
}

inline void sin_cos(double x, double& sin_x, double& cos_x) {
  if (!(std::abs(x) <= 1e5)) {
    sin_x = std::sin(x);
    cos_x = std::cos(x);
    return;
  }
  double shifted, s, c;
  sin_cos_reduced(x, shifted, s, c);
  switch (static_cast<std::int64_t>(shifted - sin_cos_detail::kRoundShift) & 3) {
    case 0: sin_x = s; cos_x = c; break;
    case 1: sin_x = c; cos_x = -s; break;
    case 2: sin_x = -s; cos_x = -c; break;
    default: sin_x = -c; cos_x = s; break;
  }
}

/// sin_cos of x[0..n) one at a time, out of line: the rare paths of
/// sin_cos_4 and of fewer than four angles, kept out of the hot code.
[[gnu::noinline, gnu::cold]] inline void sin_cos_each(const double* x, double* sin_x, double* cos_x, int n) {
  for (int l = 0; l < n; ++l) sin_cos(x[l], sin_x[l], cos_x[l]);
}

/// sin_cos of x[0..4) into sin_x[0..4), cos_x[0..4): the same operations
/// lane by lane in one vector of four doubles (GCC's vector extension), so
/// the same bits. The quadrant is in the lowest bits of the shifted
/// argument; one angle beyond sin_cos's range sends all four to it.
[[gnu::always_inline]] inline void sin_cos_4(const double* x, double* sin_x, double* cos_x) {
  using Double4 = double __attribute__((vector_size(32)));
  using Int4 = long long __attribute__((vector_size(32)));
  if (!(std::abs(x[0]) <= 1e5 && std::abs(x[1]) <= 1e5 && std::abs(x[2]) <= 1e5 && std::abs(x[3]) <= 1e5)) {
    sin_cos_each(x, sin_x, cos_x, 4);
    return;
  }
  Double4 v, shifted, s, c;
  std::memcpy(&v, x, sizeof v);
  sin_cos_reduced(v, shifted, s, c);
  Int4 quadrant;
  std::memcpy(&quadrant, &shifted, sizeof quadrant);
  quadrant &= 3;
  const Int4 swap = (quadrant & 1) != 0;
  const Double4 sin_base = swap ? c : s, cos_base = swap ? s : c;
  const Double4 sin_v = (quadrant & 2) != 0 ? -sin_base : sin_base;
  const Double4 cos_v = ((quadrant + 1) & 2) != 0 ? -cos_base : cos_base;
  std::memcpy(sin_x, &sin_v, sizeof sin_v);
  std::memcpy(cos_x, &cos_v, sizeof cos_v);
}

}  // namespace safeprio::engine
