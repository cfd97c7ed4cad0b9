// TCP path length, straight-line bound, joint travel and limit checks on closed-form fixtures.
#include <cmath>

#include <gtest/gtest.h>

#include "pathopt/pathopt.hpp"
#include "support.hpp"

namespace pathopt {
namespace {

using test::planar_2r;

constexpr double kA1 = test::kPlanarA1, kA2 = test::kPlanarA2, kQ2 = 0.8;

// Distance of the 2R TCP from the base axis with the elbow at q2.
double radius(double q2) { return std::sqrt(kA1 * kA1 + kA2 * kA2 + 2 * kA1 * kA2 * std::cos(q2)); }

// Targets moving joint 1 only, the elbow held at kQ2: the TCP moves on a circle of radius(kQ2).
RowMatrixXd joint1_targets() {
    const double q1[] = {0.2, 1.5, -0.7, 2.9, 2.6};
    RowMatrixXd T(5, 2);
    for (int k = 0; k < 5; ++k) T.row(k) << q1[k], kQ2;
    return T;
}

TEST(PathLength, Planar2rJointOneLinearIsChordSumOfArc) {
    const Robot r = planar_2r();
    const RowMatrixXd T = joint1_targets();
    const JointSpline path(Interpolation::Linear, T);
    const double rho = radius(kQ2);
    for (int density : {1, 2, 7, 80, 640}) {
        const PathLength L = path_length(r, path, density);
        ASSERT_EQ(L.segments.size(), 4);
        double total = 0.0;
        for (int s = 0; s < 4; ++s) {
            const double dq = std::abs(T(s + 1, 0) - T(s, 0));
            const double expected = density * 2.0 * rho * std::sin(dq / (2.0 * density));
            EXPECT_NEAR(L.segments[s], expected, 1e-12) << "density " << density << " segment " << s;
            total += expected;
        }
        EXPECT_NEAR(L.total, total, 1e-12) << "density " << density;
        // ...which tends to the arc length rho * |dq| from below.
        double arc = 0.0;
        for (int s = 0; s < 4; ++s) arc += rho * std::abs(T(s + 1, 0) - T(s, 0));
        EXPECT_LE(L.total, arc + 1e-12);
    }
}

TEST(PathLength, TotalIsSumOfSegments) {
    const Robot r = Robot::irb140();
    const RowMatrixXd T = test::random_configurations(r, 6, 0.0, 1);
    for (auto kind : {Interpolation::Linear, Interpolation::Cubic, Interpolation::Quintic, Interpolation::Clamped}) {
        const PathLength L = path_length(r, JointSpline(kind, T), 50);
        EXPECT_EQ(L.segments.size(), 5);
        EXPECT_NEAR(L.total, L.segments.sum(), 1e-15);
        EXPECT_GT(L.segments.minCoeff(), 0.0);
    }
}

TEST(PathLength, SegmentIsPolylineOfItsSamples) {
    const Robot r = Robot::irb140_paper();
    const JointSpline path(Interpolation::Quintic, test::random_configurations(r, 5, 0.0, 2));
    const PathLength L = path_length(r, path, 33);
    for (int s = 0; s < 4; ++s)
        EXPECT_DOUBLE_EQ(L.segments[s], polyline_length(r, path.sample_segment(s, 33))) << s;
}

TEST(PathLength, RefiningTheSamplingNeverShortensThePath) {
    // Doubling the density keeps every sample, so by the triangle inequality the chord sum grows.
    const Robot r = Robot::irb140();
    const JointSpline path(Interpolation::Cubic, test::random_configurations(r, 6, 0.0, 3));
    double previous = 0.0;
    for (int density = 5; density <= 640; density *= 2) {
        const double L = path_length(r, path, density).total;
        EXPECT_GE(L, previous - 1e-12) << density;
        previous = L;
    }
}

TEST(PathLength, BadDensityOrDofThrows) {
    const Robot r = planar_2r();
    const JointSpline path(Interpolation::Linear, joint1_targets());
    EXPECT_THROW(path_length(r, path, 0), Error);
    EXPECT_THROW(path_length(r, path, -3), Error);
    EXPECT_THROW(path_length(Robot::irb140(), path, 10), Error);
}

TEST(PolylineLength, Planar2rChordsOnTheCircle) {
    const Robot r = planar_2r();
    const RowMatrixXd T = joint1_targets();
    double expected = 0.0;
    for (int s = 0; s < 4; ++s) expected += 2.0 * radius(kQ2) * std::sin(std::abs(T(s + 1, 0) - T(s, 0)) / 2.0);
    EXPECT_NEAR(polyline_length(r, T), expected, 1e-14);
    EXPECT_EQ(polyline_length(r, T.topRows(1)), 0.0);
}

TEST(StraightLineBound, Planar2rChordsBetweenTargets) {
    const Robot r = planar_2r();
    const RowMatrixXd T = joint1_targets();
    const PathLength B = straight_line_bound(r, T);
    ASSERT_EQ(B.segments.size(), 4);
    for (int s = 0; s < 4; ++s)
        EXPECT_NEAR(B.segments[s], 2.0 * radius(kQ2) * std::sin(std::abs(T(s + 1, 0) - T(s, 0)) / 2.0), 1e-14) << s;
    EXPECT_NEAR(B.total, B.segments.sum(), 1e-15);
}

TEST(StraightLineBound, IsBelowEveryInterpolatedPath) {
    const Robot r = Robot::irb140();
    const RowMatrixXd T = test::random_configurations(r, 7, 0.0, 4);
    const PathLength B = straight_line_bound(r, T);
    for (auto kind : {Interpolation::Linear, Interpolation::Cubic, Interpolation::Quintic, Interpolation::Clamped}) {
        const PathLength L = path_length(r, JointSpline(kind, T), 40);
        for (int s = 0; s < 6; ++s) EXPECT_LE(B.segments[s], L.segments[s] + 1e-12) << to_string(kind) << " " << s;
    }
}

TEST(StraightLineBound, FewerThanTwoTargetsThrows) {
    EXPECT_THROW(straight_line_bound(planar_2r(), RowMatrixXd::Zero(1, 2)), Error);
}

TEST(JointTravel, LinearIsSumOfAbsoluteSteps) {
    RowMatrixXd T(4, 2);
    T << 0.0, 1.0,
         0.5, -1.0,
        -0.25, -1.0,
         1.0, 2.0;
    const JointSpline path(Interpolation::Linear, T);
    for (int density : {1, 3, 100}) {
        const Eigen::VectorXd travel = joint_travel(path, density);
        EXPECT_NEAR(travel[0], 0.5 + 0.75 + 1.25, 1e-13) << density;
        EXPECT_NEAR(travel[1], 2.0 + 0.0 + 3.0, 1e-13) << density;
    }
    EXPECT_THROW(joint_travel(path, 0), Error);
}

TEST(JointTravel, CountsOvershootOfASpline) {
    // The natural cubic through 0, 1, 1 rises to 1 + 1/(6 sqrt 3) in segment 1 and comes back.
    RowMatrixXd T(3, 1);
    T << 0.0, 1.0, 1.0;
    const double peak = 1.0 / (6.0 * std::sqrt(3.0));
    EXPECT_NEAR(joint_travel(JointSpline(Interpolation::Cubic, T), 3000)[0], 1.0 + 2.0 * peak, 1e-6);
}

TEST(MaxLimitViolation, ZeroWhenInside) {
    const Robot r = planar_2r();  // limits +-pi
    EXPECT_EQ(max_limit_violation(r, JointSpline(Interpolation::Linear, joint1_targets()), 50), 0.0);
}

TEST(MaxLimitViolation, TargetOutsideLimitsIsCounted) {
    const Robot r = planar_2r();
    RowMatrixXd T = joint1_targets();
    T(2, 1) = -test::kPi - 0.3;
    EXPECT_NEAR(max_limit_violation(r, JointSpline(Interpolation::Linear, T), 10), 0.3, 1e-15);
}

TEST(MaxLimitViolation, FindsSplineOvershootBetweenTargets) {
    // One joint with limits [-1, 1]; the natural cubic through 0, 1, 1 peaks at 1 + 1/(6 sqrt 3)
    // (u = 2 - 1/sqrt 3), although every target is inside.
    const Robot r("one", DhConvention::Standard, {{0.5, 0, 0, 0}}, Eigen::VectorXd::Constant(1, -1.0),
                  Eigen::VectorXd::Constant(1, 1.0));
    RowMatrixXd T(3, 1);
    T << 0.0, 1.0, 1.0;
    const JointSpline path(Interpolation::Cubic, T);
    const double peak = 1.0 / (6.0 * std::sqrt(3.0));
    const double v = max_limit_violation(r, path, 1000);
    EXPECT_LE(v, peak + 1e-15);
    EXPECT_GT(v, peak - 2e-7);
    EXPECT_EQ(max_limit_violation(r, JointSpline(Interpolation::Linear, T), 1000), 0.0);
    EXPECT_THROW(max_limit_violation(r, path, 0), Error);
}

}  // namespace
}  // namespace pathopt
