// Inverse kinematics: every closed-form branch against forward kinematics and KDL's LMA, on random
// poses of every preset and the shipped URDF; singularities; limits and turns; refusals.
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>

#include "pathopt/error.hpp"
#include "pathopt/ik.hpp"
#include "support.hpp"

using namespace pathopt;
using namespace pathopt::test;

namespace {

//! ``p``'s lengths a1, a2, b, c1, c2, c3, c4 are ``mm`` (millimetres, a data sheet's) to 1e-12 m.
void expect_opw_lengths(const OpwParameters& p, const std::array<double, 7>& mm) {
    const std::array<double, 7> m = {p.a1, p.a2, p.b, p.c1, p.c2, p.c3, p.c4};
    const char* names[7] = {"a1", "a2", "b", "c1", "c2", "c3", "c4"};
    for (int i = 0; i < 7; ++i) EXPECT_NEAR(m[i], mm[i] / 1000, 1e-12) << names[i];
}

Robot urdf_irb140() { return Robot::from_urdf_file(std::string(PATHOPT_DATA_DIR) + "/irb140.urdf"); }

std::vector<Robot> closed_form_robots() {
    return {Robot::irb140(), Robot::irb120(), Robot::ur5e(), Robot::kr6_r900(), urdf_irb140()};
}

Eigen::VectorXd random_q(const Robot& r, std::mt19937_64& rng) {
    Eigen::VectorXd q(r.dof());
    for (int j = 0; j < r.dof(); ++j) {
        // one turn at most per joint: the limits of ur5e (+-360) and irb140's axis 6 (+-400) are wider
        const double lo = std::max(r.lower()[j], -pathopt::kPi), hi = std::min(r.upper()[j], pathopt::kPi);
        q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    return q;
}

double position_error(const Robot& r, const Eigen::Matrix4d& T, const Eigen::VectorXd& q) {
    return (r.tcp_frame(q).block<3, 1>(0, 3) - T.block<3, 1>(0, 3)).norm();
}

double orientation_error(const Robot& r, const Eigen::Matrix4d& T, const Eigen::VectorXd& q) {
    const Eigen::Matrix3d E = T.block<3, 3>(0, 0).transpose() * r.tcp_frame(q).block<3, 3>(0, 0);
    return Eigen::AngleAxisd(E).angle();
}

double wrapped_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    double d = 0.0;
    for (int j = 0; j < a.size(); ++j) d = std::max(d, std::abs(std::remainder(a[j] - b[j], 2 * pathopt::kPi)));
    return d;
}

bool contains(const std::vector<Eigen::VectorXd>& sols, const Eigen::VectorXd& q, double tol) {
    for (const auto& s : sols)
        if ((s - q).cwiseAbs().maxCoeff() < tol) return true;
    return false;
}

}  // namespace

TEST(IkSolverKind, EachPresetGetsItsSolver) {
    EXPECT_EQ(ik_solver(Robot::irb140()), IkKind::Opw);
    EXPECT_EQ(ik_solver(Robot::irb120()), IkKind::Opw);
    EXPECT_EQ(ik_solver(Robot::kr6_r900()), IkKind::Opw);
    EXPECT_EQ(ik_solver(urdf_irb140()), IkKind::Opw);
    EXPECT_EQ(ik_solver(Robot::ur5e()), IkKind::Ur);
    // Table 2 read as standard DH has axes 1 and 2 on one line: five independent axes, no closed form
    const IkSolver paper(Robot::irb140_paper());
    EXPECT_EQ(paper.kind(), IkKind::Numeric);
    EXPECT_NE(paper.reason().find("axes 1 and 2 are parallel"), std::string::npos) << paper.reason();
    EXPECT_EQ(to_string(IkKind::Opw), "opw");
    EXPECT_EQ(to_string(IkKind::Ur), "ur");
    EXPECT_EQ(to_string(IkKind::Numeric), "numeric");
}

TEST(IkSolverKind, OpwParametersAreTheDataSheetLengths) {
    // IRB140 (Table 2): a1 70, c1 352, c2 360, c3 380, c4 65 mm; no elbow offset, no lateral offset
    const OpwParameters p = IkSolver(Robot::irb140()).opw_parameters();
    expect_opw_lengths(p, {70, 0, 0, 352, 360, 380, 65});
    // KR 6 R900: a1 25, a2 35, c1 400, c2 455, c3 420, c4 80 mm
    const OpwParameters k = IkSolver(Robot::kr6_r900()).opw_parameters();
    expect_opw_lengths(k, {25, 35, 0, 400, 455, 420, 80});
    // opw_kinematics' model reproduces both flanges; its offsets and signs are those its own KUKA
    // KR 6 sixx and ABB IRB 2400 configurations use (KUKA: A1, A4, A6 negated, A2 offset by -90 deg,
    // a2 = -35 mm; ABB: axis 3 offset by -90 deg)
    ASSERT_TRUE(p.canonical);
    EXPECT_EQ(p.signs, (std::array<int, 6>{1, 1, 1, 1, 1, 1}));
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(p.offsets[j], j == 2 ? -pathopt::kPi / 2 : 0.0, 1e-12) << j;
    ASSERT_TRUE(k.canonical);
    EXPECT_EQ(k.signs, (std::array<int, 6>{-1, 1, 1, -1, 1, -1}));
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(k.offsets[j], j == 1 ? -pathopt::kPi / 2 : 0.0, 1e-12) << j;
    EXPECT_NEAR(k.signed_a2, -0.035, 1e-12);
    EXPECT_NEAR(IkSolver(Robot::irb120()).opw_parameters().signed_a2, -0.070, 1e-12);
    // the URDF with joint 4's origin 0.2 m along its axis: the same arm
    const OpwParameters u = IkSolver(urdf_irb140()).opw_parameters();
    EXPECT_NEAR(u.c3, 0.380, 1e-12);
    EXPECT_NEAR(u.a1, 0.070, 1e-12);
}

TEST(IkClosedForm, EveryRandomPoseIsSolvedAndEverySolutionIsOnThePose) {
    std::mt19937_64 rng(19);
    for (const Robot& r : closed_form_robots()) {
        const IkSolver ik(r);
        for (int i = 0; i < 60; ++i) {
            const Eigen::VectorXd q = random_q(r, rng);
            const Eigen::Matrix4d T = r.tcp_frame(q);
            const auto sols = ik.all(T);
            ASSERT_TRUE(contains(sols, q, 1e-7)) << r.name() << " sample " << i << ": q not among " << sols.size();
            for (const auto& s : sols) {
                EXPECT_LT(position_error(r, T, s), 1e-9) << r.name();
                EXPECT_LT(orientation_error(r, T, s), 1e-9) << r.name();
                EXPECT_EQ(r.limit_violation(s), 0.0) << r.name();
            }
            const auto br = ik.branches(T);
            EXPECT_LE(br.size(), 8u);
            for (const auto& b : br) EXPECT_LE(b.cwiseAbs().maxCoeff(), pathopt::kPi + 1e-12);
        }
    }
}

TEST(IkClosedForm, AGenericPoseHasEightDistinctBranches) {
    // a pose well inside the workspace, off every singularity: all 8 branches exist (limits ignored)
    for (const Robot& r : {Robot::irb140(), Robot::kr6_r900(), Robot::ur5e()}) {
        Eigen::VectorXd q(6);
        if (r.name() == "ur5e")
            q << 0.3, -1.2, 1.1, -0.7, 1.3, 0.4;
        else if (r.name() == "kr6-r900")
            q << 0.3, -1.2, 1.5, 0.5, 0.8, 0.6;  // KUKA's zero stretches the arm forward
        else
            q << 0.3, 0.2, -0.4, 0.5, 0.8, 0.6;
        const auto br = IkSolver(r).branches(r.tcp_frame(q));
        ASSERT_EQ(br.size(), 8u) << r.name();
        for (std::size_t a = 0; a < br.size(); ++a)
            for (std::size_t b = a + 1; b < br.size(); ++b) EXPECT_GT(wrapped_distance(br[a], br[b]), 1e-3) << r.name();
    }
}

TEST(IkClosedForm, AgreesWithKdlLma) {
    // KDL's ChainIkSolverPos_LMA from random seeds: whatever it converges to is one of the closed-form
    // branches (LMA stops near 1e-6 rad: KDL::diff rounds smaller rotations to zero).
    std::mt19937_64 rng(7);
    Eigen::Matrix<double, 6, 1> L;
    L << 1, 1, 1, 0.1, 0.1, 0.1;
    for (const Robot& r : closed_form_robots()) {
        const IkSolver ik(r);
        KDL::ChainIkSolverPos_LMA lma(r.chain(), L, 1e-12, 1000, 1e-15);
        int converged = 0;
        for (int i = 0; i < 25; ++i) {
            const Eigen::VectorXd q = random_q(r, rng);
            const Eigen::Matrix4d T = r.tcp_frame(q);
            KDL::Frame target;
            for (int a = 0; a < 3; ++a) {
                for (int b = 0; b < 3; ++b) target.M(a, b) = T(a, b);
                target.p(a) = T(a, 3);
            }
            KDL::JntArray seed(6), out(6);
            seed.data = random_q(r, rng);
            lma.CartToJnt(seed, target, out);
            if (position_error(r, T, out.data) > 1e-5 || orientation_error(r, T, out.data) > 1e-5) continue;
            ++converged;
            const auto br = ik.branches(T);
            double best = 1e9;
            for (const auto& b : br) best = std::min(best, wrapped_distance(b, out.data));
            EXPECT_LT(best, 1e-4) << r.name() << " sample " << i;
        }
        EXPECT_GE(converged, 10) << r.name();
    }
}

TEST(IkClosedForm, ToolIsPartOfThePose) {
    const Robot r = Robot::irb140().with_tool(KDL::Frame(KDL::Rotation::RPY(0.2, -0.4, 1.0), KDL::Vector(0.01, -0.02, 0.15)));
    ASSERT_EQ(ik_solver(r), IkKind::Opw);
    std::mt19937_64 rng(3);
    for (int i = 0; i < 20; ++i) {
        const Eigen::VectorXd q = random_q(r, rng);
        EXPECT_TRUE(contains(ik_all(r, r.tcp_frame(q)), q, 1e-7));
    }
}

TEST(IkClosedForm, UrdfAndPresetGiveTheSameSolutions) {
    const Robot a = Robot::irb140(), b = urdf_irb140();
    std::mt19937_64 rng(5);
    for (int i = 0; i < 20; ++i) {
        const Eigen::VectorXd q = random_q(a, rng);
        const Eigen::Matrix4d T = a.tcp_frame(q);
        ASSERT_LT((b.tcp_frame(q) - T).cwiseAbs().maxCoeff(), 1e-12);
        const auto sa = ik_all(a, T), sb = ik_all(b, T);
        ASSERT_EQ(sa.size(), sb.size());
        for (const auto& s : sa) EXPECT_TRUE(contains(sb, s, 1e-9));
    }
}

TEST(IkClosedForm, MirroredJointsAndAShiftedBaseAreSolvedToo) {
    // The old mirrored KR 6 table (A1, A4, A6 about z up) on a base turned and lifted: signs and frames
    // come from the chain, so the closed form needs no DH reading.
    KDL::Chain chain;
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::Fixed),
                                  KDL::Frame(KDL::Rotation::RPY(0.1, -0.2, 0.7), KDL::Vector(0.3, -0.1, 0.5))));
    const double rows[6][4] = {{0, 0, 0.400, 0}, {0.025, -90, 0, 0}, {0.455, 0, 0, -90}, {0.035, -90, 0.420, 0},
                               {0, 90, 0, 0}, {0, -90, 0.080, 0}};
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::Fixed), KDL::Frame::DH_Craig1989(0, 0, 0.4, 0)));
    for (int i = 0; i < 6; ++i) {
        KDL::Frame tip = KDL::Frame::Identity();
        if (i < 5) tip = KDL::Frame::DH_Craig1989(rows[i + 1][0], rows[i + 1][1] * pathopt::kRadPerDeg, rows[i + 1][2], rows[i + 1][3] * pathopt::kRadPerDeg);
        chain.addSegment(KDL::Segment(KDL::Joint(i == 3 ? KDL::Joint::RotZ : KDL::Joint::RotZ), tip));
    }
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(6, -pathopt::kPi), hi = Eigen::VectorXd::Constant(6, pathopt::kPi);
    const Robot r("mirrored", chain, lo, hi);
    ASSERT_EQ(ik_solver(r), IkKind::Opw) << IkSolver(r).reason();
    std::mt19937_64 rng(11);
    for (int i = 0; i < 30; ++i) {
        const Eigen::VectorXd q = random_q(r, rng);
        EXPECT_TRUE(contains(ik_all(r, r.tcp_frame(q)), q, 1e-7));
    }
}

TEST(IkClosedForm, TurnsOfEachJointInsideTheLimitsAreEnumerated) {
    // IRB140 axis 6 has +-400 deg: q6 = 10 deg is also reached at -350 and +370 deg
    const Robot r = Robot::irb140();
    Eigen::VectorXd q(6);
    q << 0.2, 0.1, -0.3, 0.4, 0.9, 10 * pathopt::kRadPerDeg;
    const auto sols = ik_all(r, r.tcp_frame(q));
    for (double q6 : {10.0, -350.0, 370.0}) {
        Eigen::VectorXd t = q;
        t[5] = q6 * pathopt::kRadPerDeg;
        EXPECT_TRUE(contains(sols, t, 1e-7)) << q6;
    }
    Eigen::VectorXd out = q;
    out[5] = 730 * pathopt::kRadPerDeg;
    EXPECT_FALSE(contains(sols, out, 1e-7));
}

TEST(IkSingularity, WristStraightGivesTheSeedsQ4AndNoNan) {
    for (const Robot& r : {Robot::irb140(), Robot::kr6_r900(), Robot::ur5e()}) {
        Eigen::VectorXd q(6);
        if (r.name() == "ur5e")
            q << 0.4, -1.0, 1.2, -0.6, 0.0, 0.7;  // UR: q5 = 0 puts axis 6 parallel to axes 2-4
        else
            q << 0.4, 0.3, -0.2, 0.5, 0.0, 0.7;  // q5 = 0: axes 4 and 6 on one line
        const Eigen::Matrix4d T = r.tcp_frame(q);
        const IkSolver ik(r);
        const auto sols = ik.all(T);
        ASSERT_FALSE(sols.empty()) << r.name();
        for (const auto& s : sols) {
            ASSERT_TRUE(s.allFinite()) << r.name();
            EXPECT_LT(position_error(r, T, s), 1e-9) << r.name();
            EXPECT_LT(orientation_error(r, T, s), 1e-9) << r.name();
        }
        // the seed chooses the split between the two wrist axes that line up
        Eigen::VectorXd seed = q;
        const int free_joint = r.name() == "ur5e" ? 5 : 3;
        seed[free_joint] += 0.3;
        const Eigen::VectorXd n = ik.near(T, seed);
        EXPECT_NEAR(n[free_joint], seed[free_joint], 1e-6) << r.name();
        EXPECT_LT(position_error(r, T, n), 1e-9);
        EXPECT_LT(orientation_error(r, T, n), 1e-9);
    }
}

TEST(IkSingularity, WristCentreOnAxisOneGivesTheSeedsQ1AndNoNan) {
    // IRB140: q2 = 0 (upper arm up), q3 chosen so that the wrist centre lies on axis 1 (x = y = 0)
    const Robot r = Robot::irb140();
    const IkSolver ik(r);
    Eigen::VectorXd q(6);
    q << 0.0, 0.0, -100 * pathopt::kRadPerDeg, 0.3, 0.8, 0.2;
    double lo = -170 * pathopt::kRadPerDeg, hi = -95 * pathopt::kRadPerDeg;  // bisection on the wrist centre's x
    auto wx = [&](double q3) { Eigen::VectorXd t = q; t[2] = q3; return ik.wrist_centre(t).x(); };
    ASSERT_LT(wx(lo) * wx(hi), 0.0);
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (wx(mid) * wx(lo) > 0 ? lo : hi) = mid;
    }
    q[2] = 0.5 * (lo + hi);
    ASSERT_LT(ik.wrist_centre(q).head<2>().norm(), 1e-12);
    const Eigen::Matrix4d T = r.tcp_frame(q);
    const auto sols = ik.all(T);
    ASSERT_FALSE(sols.empty());
    for (const auto& s : sols) {
        ASSERT_TRUE(s.allFinite());
        EXPECT_LT(position_error(r, T, s), 1e-9);
        EXPECT_LT(orientation_error(r, T, s), 1e-9);
    }
    Eigen::VectorXd seed = q;
    seed[0] = 0.5;
    const Eigen::VectorXd n = ik.near(T, seed);
    EXPECT_NEAR(n[0], 0.5, 1e-6);
    EXPECT_LT(position_error(r, T, n), 1e-9);
}

TEST(IkNear, ReturnsTheSolutionNearestTheSeed) {
    const Robot r = Robot::kr6_r900();
    std::mt19937_64 rng(23);
    for (int i = 0; i < 30; ++i) {
        const Eigen::VectorXd q = random_q(r, rng);
        const Eigen::VectorXd n = ik_near(r, r.tcp_frame(q), q + Eigen::VectorXd::Constant(6, 0.01));
        EXPECT_LT((n - q).cwiseAbs().maxCoeff(), 1e-7);
    }
}

TEST(IkNear, OutOfReachAndOutOfLimitsAreErrorsThatSaySo) {
    const Robot r = Robot::irb140();
    Eigen::Matrix4d far = r.tcp_frame(Eigen::VectorXd::Zero(6));
    far(0, 3) = 2.0;
    EXPECT_TRUE(ik_all(r, far).empty());
    try {
        ik_near(r, far, Eigen::VectorXd::Zero(6));
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("out of the arm's reach"), std::string::npos) << e.what();
    }
    // reachable with axis 5 at 130 deg only (range +-115): every configuration leaves the limits
    Eigen::VectorXd q(6);
    q << 0, 0.2, -0.3, 0, 130 * pathopt::kRadPerDeg, 0;
    const Robot wide("wide", r.convention(), r.joints(), Eigen::VectorXd::Constant(6, -2 * pathopt::kPi),
                     Eigen::VectorXd::Constant(6, 2 * pathopt::kPi));
    const Eigen::Matrix4d T = wide.tcp_frame(q);
    const auto inside = ik_all(r, T);
    for (const auto& s : inside) EXPECT_EQ(r.limit_violation(s), 0.0);
    if (inside.empty()) {
        try {
            ik_near(r, T, Eigen::VectorXd::Zero(6));
            FAIL() << "no error";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("leave the joint limits"), std::string::npos) << e.what();
        }
    }
    EXPECT_THROW(ik_near(r, T, Eigen::VectorXd::Zero(5)), Error);
    Eigen::Matrix4d nan = T;
    nan(0, 3) = std::nan("");
    EXPECT_THROW(ik_all(r, nan), Error);
}

TEST(IkNumeric, PaperKinematicsAreSolvedByLmaFromTheSeed) {
    // irb140-paper has five independent axes (1 and 2 coaxial): only poses on its 5-D set are reachable;
    // FK poses are, and LMA seeded nearby finds a joint position on them within the limits.
    const Robot r = Robot::irb140_paper();
    const IkSolver ik(r);
    std::mt19937_64 rng(29);
    int solved = 0;
    for (int i = 0; i < 10; ++i) {
        const Eigen::VectorXd q = random_q(r, rng);
        const Eigen::Matrix4d T = r.tcp_frame(q);
        try {
            const Eigen::VectorXd n = ik.near(T, q + Eigen::VectorXd::Constant(6, 0.05));
            EXPECT_LT(position_error(r, T, n), 1e-9);
            EXPECT_LT(orientation_error(r, T, n), 1e-9);
            EXPECT_EQ(r.limit_violation(n), 0.0);
            ++solved;
        } catch (const Error&) {
        }
    }
    EXPECT_GE(solved, 8);
    EXPECT_THROW(ik.branches(r.tcp_frame(Eigen::VectorXd::Zero(6))), Error);
}

TEST(IkNumeric, OtherChainsFallBackToLmaWithAReason) {
    // A 6-axis chain with an offset wrist (axes 4, 5, 6 do not meet; axes 2-4 not parallel)
    const Robot r = make_robot(DhConvention::Standard,
                               {{0.05, pathopt::kPi / 2, 0.3, 0}, {0.4, 0, 0, 0}, {0.05, pathopt::kPi / 2, 0, 0}, {0.02, -pathopt::kPi / 2, 0.35, 0},
                                {0.03, pathopt::kPi / 2, 0, 0}, {0, 0, 0.08, 0}});
    const IkSolver ik(r);
    ASSERT_EQ(ik.kind(), IkKind::Numeric);
    EXPECT_NE(ik.reason().find("no closed form"), std::string::npos);
    std::mt19937_64 rng(31);
    for (int i = 0; i < 5; ++i) {
        const Eigen::VectorXd q = random_q(r, rng);
        const Eigen::Matrix4d T = r.tcp_frame(q);
        const Eigen::VectorXd n = ik.near(T, q + Eigen::VectorXd::Constant(6, 0.02));
        EXPECT_LT(position_error(r, T, n), 1e-9);
        EXPECT_LT(orientation_error(r, T, n), 1e-9);
    }
}

TEST(IkArm, ConfigurationFlagsFollowTheGeometry) {
    const IkSolver abb(Robot::irb140());
    Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
    auto arm = abb.arm_configuration(q);
    EXPECT_TRUE(arm.front);
    EXPECT_TRUE(arm.elbow_up);
    q[1] = -pathopt::kPi / 2 + 0.3;  // lower arm leaned far back: the wrist centre behind axis 1
    q[2] = 0.0;
    EXPECT_LT(abb.wrist_centre(q).x(), 0.0);
    EXPECT_FALSE(abb.arm_configuration(q).front);
    q << 0, 0.3, -200 * pathopt::kRadPerDeg, 0, 0, 0;  // forearm folded over: the wrist centre behind the lower arm
    EXPECT_FALSE(abb.arm_configuration(q).elbow_up);
    // KUKA: home is the basic area with the elbow up; A3 = 0 (the arm stretched, the 35 mm offset
    // bent the other way) is below phi
    const IkSolver kuka(Robot::kr6_r900());
    Eigen::VectorXd home(6);
    home << 0, -pathopt::kPi / 2, pathopt::kPi / 2, 0, 0, 0;
    EXPECT_TRUE(kuka.arm_configuration(home).front);
    EXPECT_TRUE(kuka.arm_configuration(home).elbow_up);
    home[2] = 0.0;
    EXPECT_FALSE(kuka.arm_configuration(home).elbow_up);
    EXPECT_THROW(IkSolver(Robot::ur5e()).arm_configuration(Eigen::VectorXd::Zero(6)), Error);
}
