// JointSpline: interpolation, end conditions, continuity, an independent dense solve;
// detail::solve_banded against a dense LU; the error paths.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "pathopt/pathopt.hpp"
#include "support.hpp"

namespace pathopt {
namespace {

const Interpolation kAllKinds[] = {Interpolation::Linear, Interpolation::Cubic, Interpolation::Quintic,
                                   Interpolation::Clamped};

RowMatrixXd random_targets(int n, int dof, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    RowMatrixXd T(n, dof);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < dof; ++j) T(i, j) = u(rng);
    return T;
}

// k! / (k - d)!: the factor of t^(k-d) in the d-th derivative of t^k.
double falling(int k, int d) {
    double f = 1.0;
    for (int m = 0; m < d; ++m) f *= k - m;
    return f;
}

// d-th derivative at t of the polynomial with coefficients c (lowest power first).
double poly_derivative(const Eigen::VectorXd& c, int d, double t) {
    double acc = 0.0;
    for (int k = static_cast<int>(c.size()) - 1; k >= d; --k) acc = acc * t + falling(k, d) * c[k];
    return acc;
}

using test::max_abs;

// Largest coefficient magnitude: the scale for rounding tolerances.
double coeff_scale(const JointSpline& s) {
    double m = 1.0;
    for (int seg = 0; seg < s.num_segments(); ++seg)
        for (int j = 0; j < s.dof(); ++j) m = std::max(m, s.coefficients(seg, j).cwiseAbs().maxCoeff());
    return m;
}

// An independent reference: the spline of `degree` through y on unit knots with every coefficient an
// unknown: values at both ends of each segment, derivatives 1..degree-1 continuous at interior knots,
// the derivatives listed in `end_orders` zero at both ends. One dense system, Eigen's full-pivot LU.
// Returns segments*(degree+1) coefficients, segment-major, lowest power first.
Eigen::VectorXd dense_spline(const Eigen::VectorXd& y, int degree, const std::vector<int>& end_orders) {
    const int N = static_cast<int>(y.size()), S = N - 1, p1 = degree + 1, M = S * p1;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(M, M);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(M);
    int r = 0;
    auto at = [&](int s, int d, double t, int row, double sign) {
        for (int k = d; k <= degree; ++k) A(row, s * p1 + k) += sign * falling(k, d) * std::pow(t, k - d);
    };
    for (int s = 0; s < S; ++s) {
        at(s, 0, 0.0, r, 1.0); b[r++] = y[s];
        at(s, 0, 1.0, r, 1.0); b[r++] = y[s + 1];
    }
    for (int k = 1; k < N - 1; ++k)
        for (int d = 1; d < degree; ++d) { at(k - 1, d, 1.0, r, 1.0); at(k, d, 0.0, r, -1.0); ++r; }
    for (int d : end_orders) { at(0, d, 0.0, r++, 1.0); at(S - 1, d, 1.0, r++, 1.0); }
    EXPECT_EQ(r, M);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
    EXPECT_EQ(lu.rank(), M);
    return lu.solve(b);
}

std::vector<int> end_orders(Interpolation kind) {
    switch (kind) {
        case Interpolation::Cubic: return {2};
        case Interpolation::Clamped: return {1};
        case Interpolation::Quintic: return {3, 4};
        default: return {};
    }
}

// ---------------------------------------------------------------------------------------------

TEST(Spline, PassesThroughTargetsEveryKind) {
    const RowMatrixXd T = random_targets(10, 6, 1);
    for (auto kind : kAllKinds) {
        const JointSpline s(kind, T);
        for (int k = 0; k < T.rows(); ++k)
            EXPECT_LT(max_abs(s.evaluate(k).transpose() - T.row(k)), 1e-13) << to_string(kind) << " knot " << k;
        const RowMatrixXd first = s.sample_segment(0, 7), last = s.sample_segment(s.num_segments() - 1, 7);
        EXPECT_EQ(first.row(0), T.row(0)) << to_string(kind);
        EXPECT_EQ(last.row(7), T.row(T.rows() - 1)) << to_string(kind);
    }
}

TEST(Spline, ReportsShapeAndDegree) {
    const RowMatrixXd T = random_targets(5, 3, 2);
    const int degrees[] = {1, 3, 5, 3};
    for (int i = 0; i < 4; ++i) {
        const JointSpline s(kAllKinds[i], T);
        EXPECT_EQ(s.kind(), kAllKinds[i]);
        EXPECT_EQ(s.degree(), degrees[i]);
        EXPECT_EQ(s.dof(), 3);
        EXPECT_EQ(s.num_targets(), 5);
        EXPECT_EQ(s.num_segments(), 4);
        EXPECT_EQ(s.targets(), T);
        EXPECT_EQ(s.coefficients(0, 0).size(), degrees[i] + 1);
    }
}

// The spline's derivative `order` is zero at both ends (within 1e-12 of its coefficients' scale).
void expect_zero_at_the_ends(const JointSpline& s, int order) {
    const double tol = 1e-12 * coeff_scale(s);
    const double end = s.num_segments();
    EXPECT_LT(max_abs(s.evaluate(0.0, order)), tol) << to_string(s.kind()) << " derivative " << order;
    EXPECT_LT(max_abs(s.evaluate(end, order)), tol) << to_string(s.kind()) << " derivative " << order;
}

TEST(Spline, NaturalCubicHasZeroSecondDerivativeAtEnds) {
    const JointSpline s(Interpolation::Cubic, random_targets(10, 6, 3));
    expect_zero_at_the_ends(s, 2);
    EXPECT_GT(max_abs(s.evaluate(0.0, 1)), 0.1);  // and it is not a clamped spline
}

TEST(Spline, ClampedCubicHasZeroVelocityAtEnds) {
    const JointSpline s(Interpolation::Clamped, random_targets(10, 6, 4));
    expect_zero_at_the_ends(s, 1);
    EXPECT_GT(max_abs(s.evaluate(0.0, 2)), 0.1);
}

TEST(Spline, QuinticHasZeroThirdAndFourthDerivativeAtEnds) {
    const JointSpline s(Interpolation::Quintic, random_targets(10, 6, 5));
    expect_zero_at_the_ends(s, 3);
    const double tol = 1e-12 * coeff_scale(s);
    const int last = s.num_segments() - 1;
    for (int j = 0; j < 6; ++j) {
        EXPECT_LT(std::abs(poly_derivative(s.coefficients(0, j), 4, 0.0)), tol) << "joint " << j;
        EXPECT_LT(std::abs(poly_derivative(s.coefficients(last, j), 4, 1.0)), tol) << "joint " << j;
    }
}

// Derivatives 0..order of consecutive segments agree at every interior knot.
void expect_continuity(const JointSpline& s, int order) {
    const double tol = 1e-11 * coeff_scale(s);
    for (int k = 1; k < s.num_targets() - 1; ++k)
        for (int j = 0; j < s.dof(); ++j) {
            const Eigen::VectorXd left = s.coefficients(k - 1, j), right = s.coefficients(k, j);
            for (int d = 0; d <= order; ++d)
                EXPECT_NEAR(poly_derivative(left, d, 1.0), poly_derivative(right, d, 0.0), tol)
                    << to_string(s.kind()) << " knot " << k << " joint " << j << " derivative " << d;
        }
}

TEST(Spline, CubicIsC2AtInteriorKnots) { expect_continuity(JointSpline(Interpolation::Cubic, random_targets(10, 6, 6)), 2); }
TEST(Spline, ClampedIsC2AtInteriorKnots) {
    expect_continuity(JointSpline(Interpolation::Clamped, random_targets(10, 6, 7)), 2);
}
TEST(Spline, QuinticIsC4AtInteriorKnots) {
    expect_continuity(JointSpline(Interpolation::Quintic, random_targets(10, 6, 8)), 4);
}

TEST(Spline, LinearIsTheStraightLineBetweenTargets) {
    const RowMatrixXd T = random_targets(6, 4, 9);
    const JointSpline s(Interpolation::Linear, T);
    std::mt19937_64 rng(10);
    std::uniform_real_distribution<double> uu(0.0, 5.0);
    for (int i = 0; i < 500; ++i) {
        const double u = uu(rng);
        const int seg = std::min(static_cast<int>(u), 4);
        const double t = u - seg;
        const Eigen::RowVectorXd expected = (1 - t) * T.row(seg) + t * T.row(seg + 1);
        EXPECT_LT(max_abs(s.evaluate(u).transpose() - expected), 1e-14) << u;
        EXPECT_LT(max_abs(s.evaluate(u, 1).transpose() - (T.row(seg + 1) - T.row(seg))), 1e-14) << u;
        EXPECT_EQ(max_abs(s.evaluate(u, 2)), 0.0);
    }
}

TEST(Spline, TargetsOnALineAreReproducedByCubicAndQuintic) {
    // q_j(u) = a_j + b_j u through every target: the natural cubic and the natural quintic are that line.
    const int N = 9;
    const Eigen::RowVectorXd a = Eigen::RowVector3d(0.3, -1.2, 2.0), b = Eigen::RowVector3d(0.25, 0.7, -0.4);
    RowMatrixXd T(N, 3);
    for (int k = 0; k < N; ++k) T.row(k) = a + k * b;
    for (auto kind : {Interpolation::Cubic, Interpolation::Quintic, Interpolation::Linear}) {
        const JointSpline s(kind, T);
        for (int i = 0; i <= 800; ++i) {
            const double u = (N - 1) * i / 800.0;
            ASSERT_LT(max_abs(s.evaluate(u).transpose() - (a + u * b)), 1e-12) << to_string(kind) << " u " << u;
            ASSERT_LT(max_abs(s.evaluate(u, 1).transpose() - b), 1e-12) << to_string(kind) << " u " << u;
        }
    }
}

TEST(Spline, NaturalCubicThroughTwoTargetsIsLinear) {
    const RowMatrixXd T = random_targets(2, 5, 11);
    const JointSpline cubic(Interpolation::Cubic, T), linear(Interpolation::Linear, T);
    for (int i = 0; i <= 100; ++i) {
        const double u = i / 100.0;
        EXPECT_LT(max_abs(cubic.evaluate(u) - linear.evaluate(u)), 1e-14) << u;
    }
    for (int j = 0; j < 5; ++j) {
        const Eigen::VectorXd c = cubic.coefficients(0, j);
        EXPECT_LT(std::abs(c[2]) + std::abs(c[3]), 1e-14);
    }
}

TEST(Spline, NaturalQuinticThroughThreeTargetsIsTheirParabola) {
    // A quadratic has q''' = q'''' = 0 everywhere, so it is the natural quintic through 3 points.
    const RowMatrixXd T = random_targets(3, 4, 24);
    const JointSpline s(Interpolation::Quintic, T);
    for (int i = 0; i <= 200; ++i) {
        const double u = i / 100.0;
        const Eigen::RowVectorXd parabola =
            T.row(0) + u * (T.row(1) - T.row(0)) + 0.5 * u * (u - 1) * (T.row(2) - 2 * T.row(1) + T.row(0));
        EXPECT_LT(max_abs(s.evaluate(u).transpose() - parabola), 1e-13) << u;
    }
}

TEST(SplineErrors, NaturalQuinticThroughTwoTargetsIsRejected) {
    // With one segment, q''' = q'''' = 0 at both ends only say c3 = c4 = c5 = 0: c1, c2 are free.
    // The library refuses it up front, saying why, instead of returning an arbitrary curve.
    try {
        JointSpline(Interpolation::Quintic, random_targets(2, 3, 25));
        FAIL() << "expected pathopt::Error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("at least three targets"), std::string::npos) << e.what();
    }
}

class DenseReference : public ::testing::TestWithParam<std::tuple<Interpolation, int>> {};

TEST_P(DenseReference, CoefficientsMatchDenseSolve) {
    const auto [kind, N] = GetParam();
    const RowMatrixXd T = random_targets(N, 6, 12 + N);
    const JointSpline s(kind, T);
    const int p1 = s.degree() + 1;
    for (int j = 0; j < 6; ++j) {
        const Eigen::VectorXd ref = dense_spline(T.col(j), s.degree(), end_orders(kind));
        const double tol = 1e-12 * std::max(1.0, ref.cwiseAbs().maxCoeff());
        for (int seg = 0; seg < s.num_segments(); ++seg)
            EXPECT_LT(max_abs(s.coefficients(seg, j) - ref.segment(seg * p1, p1)), tol)
                << to_string(kind) << " N " << N << " segment " << seg << " joint " << j;
    }
}

INSTANTIATE_TEST_SUITE_P(Kinds, DenseReference,
                         ::testing::Combine(::testing::Values(Interpolation::Cubic, Interpolation::Clamped,
                                                              Interpolation::Quintic),
                                            ::testing::Values(3, 4, 10, 40)),
                         [](const auto& info) {
                             return to_string(std::get<0>(info.param)) + "_N" + std::to_string(std::get<1>(info.param));
                         });

TEST(Spline, NaturalCubicThroughSet1MatchesDenseSolve) {
    const RowMatrixXd T = test::set1_targets_rad();
    const JointSpline s(Interpolation::Cubic, T);
    for (int j = 0; j < T.cols(); ++j) {
        const Eigen::VectorXd ref = dense_spline(T.col(j), 3, {2});
        for (int seg = 0; seg < s.num_segments(); ++seg)
            EXPECT_LT(max_abs(s.coefficients(seg, j) - ref.segment(seg * 4, 4)), 1e-12) << seg << " " << j;
    }
}

TEST(Spline, EvaluateDerivativesMatchCoefficients) {
    const RowMatrixXd T = random_targets(7, 3, 13);
    std::mt19937_64 rng(14);
    std::uniform_real_distribution<double> uu(0.0, 6.0);
    for (auto kind : kAllKinds) {
        const JointSpline s(kind, T);
        const double tol = 1e-12 * coeff_scale(s);
        for (int i = 0; i < 200; ++i) {
            const double u = uu(rng);
            const int seg = std::min(static_cast<int>(u), 5);
            for (int d = 0; d <= 3; ++d) {
                const Eigen::VectorXd v = s.evaluate(u, d);
                for (int j = 0; j < 3; ++j)
                    EXPECT_NEAR(v[j], poly_derivative(s.coefficients(seg, j), d, u - seg), tol)
                        << to_string(kind) << " u " << u << " d " << d;
            }
        }
    }
}

TEST(Spline, BatchEvaluateEqualsSingleEvaluate) {
    const RowMatrixXd T = random_targets(7, 3, 15);
    const JointSpline s(Interpolation::Quintic, T);
    Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(61, 0.0, 6.0);
    for (int d = 0; d <= 3; ++d) {
        const RowMatrixXd batch = s.evaluate(u, d);
        ASSERT_EQ(batch.rows(), 61);
        for (int i = 0; i < 61; ++i) EXPECT_EQ(batch.row(i), s.evaluate(u[i], d).transpose()) << u[i];
    }
}

TEST(Spline, SampleSegmentIsEvenlySpacedEvaluation) {
    const RowMatrixXd T = random_targets(5, 4, 16);
    for (auto kind : kAllKinds) {
        const JointSpline s(kind, T);
        for (int seg = 0; seg < 4; ++seg) {
            const RowMatrixXd Q = s.sample_segment(seg, 13);
            ASSERT_EQ(Q.rows(), 14);
            EXPECT_EQ(Q.row(0), T.row(seg));
            EXPECT_EQ(Q.row(13), T.row(seg + 1));
            for (int i = 0; i <= 13; ++i)
                EXPECT_LT(max_abs(Q.row(i) - s.evaluate(seg + i / 13.0).transpose()), 1e-13) << seg << " " << i;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Errors

TEST(SplineErrors, FewerThanTwoTargetsThrows) {
    for (auto kind : kAllKinds) {
        EXPECT_THROW(JointSpline(kind, RowMatrixXd(0, 3)), Error);
        EXPECT_THROW(JointSpline(kind, RowMatrixXd::Zero(1, 3)), Error);
    }
}

TEST(SplineErrors, NoJointColumnsThrows) {
    EXPECT_THROW(JointSpline(Interpolation::Cubic, RowMatrixXd(4, 0)), Error);
}

TEST(SplineErrors, NonFiniteTargetsThrow) {
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                       -std::numeric_limits<double>::infinity()}) {
        RowMatrixXd T = random_targets(4, 3, 17);
        T(2, 1) = bad;
        for (auto kind : kAllKinds) EXPECT_THROW(JointSpline(kind, T), Error) << to_string(kind) << " " << bad;
    }
}

TEST(SplineErrors, ParameterOutsideRangeThrows) {
    const JointSpline s(Interpolation::Cubic, random_targets(4, 2, 18));
    EXPECT_NO_THROW(s.evaluate(0.0));
    EXPECT_NO_THROW(s.evaluate(3.0));
    for (double u : {-1e-12, std::nextafter(3.0, 4.0), 3.5, -2.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()})
        EXPECT_THROW(s.evaluate(u), Error) << u;
    Eigen::VectorXd uu(3);
    uu << 0.5, 4.0, 1.0;
    EXPECT_THROW(s.evaluate(uu, 0), Error);
}

TEST(SplineErrors, DerivativeOrderOutsideZeroToThreeThrows) {
    const JointSpline s(Interpolation::Quintic, random_targets(4, 2, 19));
    EXPECT_NO_THROW(s.evaluate(1.0, 3));
    EXPECT_THROW(s.evaluate(1.0, 4), Error);
    EXPECT_THROW(s.evaluate(1.0, -1), Error);
}

TEST(SplineErrors, BatchOutputShapeIsChecked) {
    const JointSpline s(Interpolation::Linear, random_targets(4, 2, 20));
    const Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(5, 0, 3);
    RowMatrixXd wrong_rows(4, 2), wrong_cols(5, 3);
    EXPECT_THROW(s.evaluate(u, 0, wrong_rows), Error);
    EXPECT_THROW(s.evaluate(u, 0, wrong_cols), Error);
}

TEST(SplineErrors, SegmentAndDensityAreChecked) {
    const JointSpline s(Interpolation::Cubic, random_targets(4, 2, 21));
    EXPECT_THROW(s.sample_segment(-1, 10), Error);
    EXPECT_THROW(s.sample_segment(3, 10), Error);
    EXPECT_THROW(s.sample_segment(0, 0), Error);
    EXPECT_EQ(s.sample_segment(0, 1).rows(), 2);
    EXPECT_THROW(s.coefficients(3, 0), Error);
    EXPECT_THROW(s.coefficients(0, 2), Error);
    EXPECT_THROW(s.coefficients(-1, 0), Error);
}

TEST(InterpolationNames, ParseAndPrintRoundTrip) {
    const auto names = interpolation_names();
    ASSERT_EQ(names, (std::vector<std::string>{"linear", "cubic", "quintic", "clamped"}));
    for (const auto& n : names) EXPECT_EQ(to_string(parse_interpolation(n)), n);
    for (auto kind : kAllKinds) EXPECT_EQ(parse_interpolation(to_string(kind)), kind);
}

TEST(InterpolationNames, UnknownNameThrows) {
    for (const char* bad : {"", "Cubic", "spline", "quintic ", "natural"})
        EXPECT_THROW(parse_interpolation(bad), Error) << "'" << bad << "'";
}

// ---------------------------------------------------------------------------------------------
// detail::solve_banded

// A random n x n band matrix, stored dense and in solve_banded's layout.
struct Banded {
    Eigen::MatrixXd dense, ab;
};
Banded random_banded(int n, int kl, int ku, bool zero_diagonal, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Banded B{Eigen::MatrixXd::Zero(n, n), Eigen::MatrixXd::Zero(2 * kl + ku + 1, n)};
    for (int i = 0; i < n; ++i)
        for (int j = std::max(0, i - kl); j <= std::min(n - 1, i + ku); ++j) {
            const double v = (zero_diagonal && i == j) ? 0.0 : u(rng);
            B.dense(i, j) = v;
            B.ab(kl + ku + i - j, j) = v;
        }
    return B;
}

//! solve_banded on a random banded system with `rhs` random right-hand sides against Eigen's dense LU;
//! false (nothing checked) when the system is singular or ill-conditioned.
bool matches_dense_lu(int n, int kl, int ku, bool zero_diagonal, int rhs, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Banded B = random_banded(n, kl, ku, zero_diagonal, rng);  // solve_banded factorises B.ab in place
    Eigen::FullPivLU<Eigen::MatrixXd> lu(B.dense);
    if (lu.rank() < n || lu.rcond() < 1e-8) return false;
    Eigen::MatrixXd b = Eigen::MatrixXd::NullaryExpr(n, rhs, [&]() { return u(rng); });
    const Eigen::MatrixXd ref = lu.solve(b);
    detail::solve_banded(kl, ku, B.ab, b);
    EXPECT_LT(max_abs(b - ref), 1e-9 * std::max(1.0, max_abs(ref))) << "kl " << kl << " ku " << ku << " n " << n;
    return true;
}

TEST(SolveBanded, MatchesDenseLuOnRandomSystems) {
    std::mt19937_64 rng(22);
    int solved = 0;
    for (int kl = 0; kl <= 3; ++kl)
        for (int ku = 0; ku <= 3; ++ku)
            for (int n : {1, 2, 3, 5, 8, 17, 40})
                for (int rep = 0; rep < 3; ++rep) solved += matches_dense_lu(n, kl, ku, false, 3, rng);
    EXPECT_GT(solved, 300);
}

TEST(SolveBanded, PivotsPastZerosOnTheDiagonal) {
    std::mt19937_64 rng(23);
    int solved = 0;
    for (int kl = 1; kl <= 3; ++kl)
        for (int ku = 0; ku <= 3; ++ku)
            for (int n : {2, 3, 6, 20, 50}) solved += matches_dense_lu(n, kl, ku, true, 2, rng);
    EXPECT_GT(solved, 40);
}

TEST(SolveBanded, SwapsAPermutationExactly) {
    // [[0, 2], [3, 1]] x = [4, 5]  ->  x = (1, 2); needs a row swap at the first step.
    Eigen::MatrixXd ab = Eigen::MatrixXd::Zero(4, 2);  // kl = ku = 1
    auto A = [&](int i, int j) -> double& { return ab(2 + i - j, j); };
    A(0, 0) = 0; A(0, 1) = 2; A(1, 0) = 3; A(1, 1) = 1;
    Eigen::MatrixXd b(2, 1);
    b << 4, 5;
    detail::solve_banded(1, 1, ab, b);
    EXPECT_DOUBLE_EQ(b(0), 1.0);
    EXPECT_DOUBLE_EQ(b(1), 2.0);
}

TEST(SolveBanded, SingularSystemThrows) {
    {  // all zero
        Eigen::MatrixXd ab = Eigen::MatrixXd::Zero(4, 3), b = Eigen::MatrixXd::Ones(3, 1);
        EXPECT_THROW(detail::solve_banded(1, 1, ab, b), Error);
    }
    {  // rank deficient: second row twice the first
        Eigen::MatrixXd ab = Eigen::MatrixXd::Zero(4, 2), b = Eigen::MatrixXd::Ones(2, 1);
        auto A = [&](int i, int j) -> double& { return ab(2 + i - j, j); };
        A(0, 0) = 1; A(0, 1) = 2; A(1, 0) = 2; A(1, 1) = 4;
        EXPECT_THROW(detail::solve_banded(1, 1, ab, b), Error);
    }
    {  // diagonal with a zero and no sub-diagonal to pivot from
        Eigen::MatrixXd ab = Eigen::MatrixXd::Ones(1, 3), b = Eigen::MatrixXd::Ones(3, 1);
        ab(0, 1) = 0.0;
        EXPECT_THROW(detail::solve_banded(0, 0, ab, b), Error);
    }
}

TEST(SolveBanded, InconsistentSizesThrow) {
    Eigen::MatrixXd ab = Eigen::MatrixXd::Ones(3, 4), b = Eigen::MatrixXd::Ones(4, 1);
    EXPECT_THROW(detail::solve_banded(1, 1, ab, b), Error);  // needs 4 rows
    Eigen::MatrixXd ab4 = Eigen::MatrixXd::Ones(4, 4), b3 = Eigen::MatrixXd::Ones(3, 1);
    EXPECT_THROW(detail::solve_banded(1, 1, ab4, b3), Error);
}

}  // namespace
}  // namespace pathopt
