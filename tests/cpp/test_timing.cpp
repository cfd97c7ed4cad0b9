// Time under axis limits: MoveJ's closed-form profile, the trapezoidal timing law, the limits.
#include <gtest/gtest.h>

#include <cmath>

#include "pathopt/pathopt.hpp"
#include "support.hpp"

using namespace pathopt;
using pathopt::test::set1_targets_rad;

namespace {
AxisLimits limits2(double v0, double v1, double a0, double a1) {
    AxisLimits l;
    l.velocity = Eigen::Vector2d(v0, v1);
    l.acceleration = Eigen::Vector2d(a0, a1);
    return l;
}
}  // namespace

TEST(MoveJ, TrapezoidWhenTheSlowestJointReachesFullSpeed) {
    // joint 0: 2 rad at 1 rad/s, 4 rad/s^2: 2/1 + 1/4 = 2.25 s; joint 1: 1 rad at 2 rad/s, 8 rad/s^2: 0.75 s.
    const MoveJProfile p = movej_profile(Eigen::Vector2d(-2.0, 1.0), limits2(1, 2, 4, 8));
    EXPECT_DOUBLE_EQ(p.duration, 2.25);
    EXPECT_DOUBLE_EQ(p.ramp, 0.25);
    EXPECT_EQ(p.bottleneck, 0);
}

TEST(MoveJ, TriangleWhenTheMoveIsTooShortForFullSpeed) {
    // joint 1: 0.1 rad, v^2/a = 0.5 rad > 0.1: 2 sqrt(0.1 / 8) s; joint 0 does not move.
    const MoveJProfile p = movej_profile(Eigen::Vector2d(0.0, 0.1), limits2(1, 2, 4, 8));
    EXPECT_DOUBLE_EQ(p.duration, 2.0 * std::sqrt(0.1 / 8.0));
    EXPECT_DOUBLE_EQ(p.ramp, p.duration / 2);
    EXPECT_EQ(p.bottleneck, 1);
}

TEST(MoveJ, NoMotionTakesNoTime) {
    const MoveJProfile p = movej_profile(Eigen::Vector2d(0.0, 0.0), limits2(1, 2, 4, 8));
    EXPECT_EQ(p.duration, 0.0);
    EXPECT_EQ(p.bottleneck, -1);
}

TEST(MoveJ, Set1OnTheIrb140TakesTheMeasuredTime) {
    // CYCLE_TIME.md: MoveJ 9.776 s on set 1 (speeds 200/200/260/360/360/450 deg/s, accelerations 5 x speed).
    const Eigen::VectorXd t = movej_times(set1_targets_rad(), axis_limits(Robot::irb140()));
    ASSERT_EQ(t.size(), 9);
    EXPECT_NEAR(t.sum(), 9.7757, 5e-5);
    EXPECT_NEAR(t[0], 0.7057231, 1e-6);
}

TEST(MoveJ, ScalingSpeedByKAndAccelerationByKSquaredScalesTimeByOneOverK) {
    const RowMatrixXd q = set1_targets_rad();
    const Eigen::VectorXd t1 = movej_times(q, axis_limits(Robot::irb140()));
    const Eigen::VectorXd t2 = movej_times(q, axis_limits(Robot::irb140(), 0.5, 0.25));
    EXPECT_LT((t2 - 2.0 * t1).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(AxisLimits, ScalesTheRobotsLimitsAndRefusesBadScales) {
    const Robot r = Robot::irb140();
    const AxisLimits l = axis_limits(r, 0.5, 0.2);
    EXPECT_LT((l.velocity - 0.5 * r.max_velocity()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((l.acceleration - 0.2 * r.max_acceleration()).cwiseAbs().maxCoeff(), 1e-12);
    for (double bad : {0.0, -0.5, 1.5, std::nan("")}) {
        try {
            axis_limits(r, bad, 1.0);
            ADD_FAILURE() << bad;
        } catch (const Error& e) {
            EXPECT_EQ(e.option(), "vel_scale");
        }
        try {
            axis_limits(r, 1.0, bad);
            ADD_FAILURE() << bad;
        } catch (const Error& e) {
            EXPECT_EQ(e.option(), "acc_scale");
        }
    }
}

TEST(AxisLimits, ARobotWithoutSpeedsCannotBeTimed) {
    const Robot r = pathopt::test::planar_2r();
    try {
        axis_limits(r);
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.option(), "max_velocity");
        EXPECT_NE(std::string(e.what()).find("max_velocity"), std::string::npos);
    }
}

TEST(TrapezoidLaw, InverseUndoesPositionAndTheEndsAreAtRest) {
    for (double r : {0.05, 0.2, 0.5}) {
        const TrapezoidLaw law(r);
        EXPECT_DOUBLE_EQ(law.position(0.0), 0.0);
        EXPECT_DOUBLE_EQ(law.position(1.0), 1.0);
        EXPECT_DOUBLE_EQ(law.rate(0.0), 0.0);
        EXPECT_DOUBLE_EQ(law.rate(1.0), 0.0);
        for (int i = 0; i <= 100; ++i) {
            const double f = i / 100.0;
            EXPECT_NEAR(law.position(law.inverse(f)), f, 1e-14) << r << " " << f;
        }
    }
}

TEST(TrapezoidLaw, RateIsTheDerivativeOfPositionAndCurvatureOfRate) {
    const TrapezoidLaw law(0.2);
    const double h = 1e-6;
    for (double tau : {0.05, 0.15, 0.3, 0.5, 0.7, 0.85, 0.95}) {
        EXPECT_NEAR((law.position(tau + h) - law.position(tau - h)) / (2 * h), law.rate(tau), 1e-8) << tau;
        EXPECT_NEAR((law.rate(tau + h) - law.rate(tau - h)) / (2 * h), law.curvature(tau), 1e-6) << tau;
    }
    EXPECT_DOUBLE_EQ(law.rate(0.5), 1.0 / 0.8);  // cruise: the area under the rate is 1
    EXPECT_THROW(TrapezoidLaw(0.0), Error);
    EXPECT_THROW(TrapezoidLaw(0.6), Error);
}
