// Forward kinematics and position Jacobians: closed-form fixtures, the fast evaluator against KDL,
// the batch kernels, and the vectorised sincos.
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "pathopt/pathopt.hpp"
#include "support.hpp"

namespace pathopt {
namespace {

using test::kPi;
using test::max_abs;

constexpr double kA1 = test::kPlanarA1, kA2 = test::kPlanarA2;

// Planar 2R: standard DH rows (a1, 0, 0, 0), (a2, 0, 0, 0).
Robot planar_2r_standard() { return test::planar_2r(); }
// The same arm in modified DH: row i holds a_{i-1}, so link a2 needs a third row, whose joint then
// sits at the TCP and cannot move it.
Robot planar_2r_modified() {
    return test::make_robot(DhConvention::Modified, {{0, 0, 0, 0}, {kA1, 0, 0, 0}, {kA2, 0, 0, 0}});
}

Eigen::Vector3d planar_2r_tcp(double q1, double q2) {
    return {kA1 * std::cos(q1) + kA2 * std::cos(q1 + q2), kA1 * std::sin(q1) + kA2 * std::sin(q1 + q2), 0.0};
}
Eigen::Matrix<double, 3, 2> planar_2r_jacobian(double q1, double q2) {
    const double s1 = std::sin(q1), c1 = std::cos(q1), s12 = std::sin(q1 + q2), c12 = std::cos(q1 + q2);
    Eigen::Matrix<double, 3, 2> J;
    J << -kA1 * s1 - kA2 * s12, -kA2 * s12,
          kA1 * c1 + kA2 * c12,  kA2 * c12,
          0.0, 0.0;
    return J;
}

std::vector<Eigen::Vector2d> planar_angles() {
    std::vector<Eigen::Vector2d> out{{0, 0}, {kPi / 2, 0}, {0, kPi / 2}, {kPi, -kPi}, {-0.3, 2.1}};
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> angle(-7.0, 7.0);
    for (int i = 0; i < 50; ++i) out.emplace_back(angle(rng), angle(rng));
    return out;
}

TEST(ClosedForm, Planar2rStandardTcp) {
    const Robot r = planar_2r_standard();
    for (const auto& q : planar_angles()) {
        EXPECT_LT(max_abs(r.tcp_position(q) - planar_2r_tcp(q[0], q[1])), 1e-14) << q.transpose();
        EXPECT_LT(max_abs(r.tcp_position_kdl(q) - planar_2r_tcp(q[0], q[1])), 1e-14) << q.transpose();
    }
}

TEST(ClosedForm, Planar2rStandardJacobian) {
    const Robot r = planar_2r_standard();
    for (const auto& q : planar_angles()) {
        EXPECT_LT(max_abs(r.position_jacobian(q) - planar_2r_jacobian(q[0], q[1])), 1e-14) << q.transpose();
        EXPECT_LT(max_abs(r.position_jacobian_kdl(q) - planar_2r_jacobian(q[0], q[1])), 1e-14) << q.transpose();
    }
}

TEST(ClosedForm, Planar2rModifiedTcpIgnoresTrailingJoint) {
    const Robot r = planar_2r_modified();
    for (const auto& q : planar_angles()) {
        for (double q3 : {0.0, 1.0, -2.5}) {
            const Eigen::Vector3d qq(q[0], q[1], q3);
            EXPECT_LT(max_abs(r.tcp_position(qq) - planar_2r_tcp(q[0], q[1])), 1e-14) << qq.transpose();
            EXPECT_LT(max_abs(r.tcp_position_kdl(qq) - planar_2r_tcp(q[0], q[1])), 1e-14) << qq.transpose();
        }
    }
}

TEST(ClosedForm, Planar2rModifiedJacobian) {
    const Robot r = planar_2r_modified();
    for (const auto& q : planar_angles()) {
        const Eigen::Vector3d qq(q[0], q[1], 0.4);
        Eigen::Matrix3d expected;
        expected << planar_2r_jacobian(q[0], q[1]), Eigen::Vector3d::Zero();
        EXPECT_LT(max_abs(r.position_jacobian(qq) - expected), 1e-14) << qq.transpose();
        EXPECT_LT(max_abs(r.position_jacobian_kdl(qq) - expected), 1e-14) << qq.transpose();
    }
}

// Offsets d and theta: TCP = (a1 cos(q1+t1) + a2 cos(q1+t1+q2+t2), ..., d1 + d2).
TEST(ClosedForm, Planar2rWithOffsets) {
    const double t1 = 0.3, t2 = -1.1, d1 = 0.25, d2 = -0.1;
    const Robot r = test::make_robot(DhConvention::Standard, {{kA1, 0, d1, t1}, {kA2, 0, d2, t2}});
    for (const auto& q : planar_angles()) {
        Eigen::Vector3d expected = planar_2r_tcp(q[0] + t1, q[1] + t2);
        expected.z() = d1 + d2;
        EXPECT_LT(max_abs(r.tcp_position(q) - expected), 1e-14) << q.transpose();
        EXPECT_LT(max_abs(r.position_jacobian(q) - planar_2r_jacobian(q[0] + t1, q[1] + t2)), 1e-14);
    }
}

// An elbow with a quarter twist: standard rows (a1, 90 deg, d1, 0), (a2, 0, 0, 0), or in modified DH
// (0, 0, d1, 0), (90 deg, a1, 0, 0), (0, a2, 0, 0). TCP = ((a1 + a2 c2) c1, (a1 + a2 c2) s1, d1 + a2 s2).
TEST(ClosedForm, TwistedElbowBothConventions) {
    const double d1 = 0.33;
    const Robot std_r = test::make_robot(DhConvention::Standard, {{kA1, kPi / 2, d1, 0}, {kA2, 0, 0, 0}});
    const Robot mod_r =
        test::make_robot(DhConvention::Modified, {{0, 0, d1, 0}, {kA1, kPi / 2, 0, 0}, {kA2, 0, 0, 0}});
    for (const auto& q : planar_angles()) {
        const double c1 = std::cos(q[0]), s1 = std::sin(q[0]), c2 = std::cos(q[1]), s2 = std::sin(q[1]);
        const double rho = kA1 + kA2 * c2;
        const Eigen::Vector3d p(rho * c1, rho * s1, d1 + kA2 * s2);
        Eigen::Matrix3d J;
        J << -rho * s1, -kA2 * s2 * c1, 0,
              rho * c1, -kA2 * s2 * s1, 0,
              0,         kA2 * c2,      0;
        EXPECT_LT(max_abs(std_r.tcp_position(q) - p), 1e-14) << q.transpose();
        EXPECT_LT(max_abs(std_r.position_jacobian(q) - J.leftCols(2)), 1e-14) << q.transpose();
        const Eigen::Vector3d q3(q[0], q[1], -0.7);
        EXPECT_LT(max_abs(mod_r.tcp_position(q3) - p), 1e-14) << q.transpose();
        EXPECT_LT(max_abs(mod_r.position_jacobian(q3) - J), 1e-14) << q.transpose();
    }
}

// ---------------------------------------------------------------------------------------------
// The fast evaluator against KDL.

constexpr double kTol = 1e-12;

void expect_fk_matches_kdl(const Robot& r, int n, std::uint64_t seed) {
    const RowMatrixXd Q = test::random_configurations(r, n, 0.25, seed);
    const RowMatrixX3d fast = r.tcp_positions(Q);
    RowMatrixX3d kdl(n, 3);
    r.tcp_positions_kdl(Q, kdl);
    EXPECT_LT(max_abs(fast - kdl), kTol) << r.name() << " " << to_string(r.convention()) << " dof " << r.dof();
}

void expect_jacobian_matches_kdl(const Robot& r, int n, std::uint64_t seed) {
    const RowMatrixXd Q = test::random_configurations(r, n, 0.25, seed);
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd q = Q.row(i).transpose();
        worst = std::max(worst, max_abs(r.position_jacobian(q) - r.position_jacobian_kdl(q)));
    }
    EXPECT_LT(worst, kTol) << r.name() << " " << to_string(r.convention()) << " dof " << r.dof();
}

TEST(FkVsKdl, Irb140Modified) { expect_fk_matches_kdl(Robot::irb140(), 5000, 1); }
TEST(FkVsKdl, Irb140PaperStandard) { expect_fk_matches_kdl(Robot::irb140_paper(), 5000, 2); }

TEST(FkVsKdl, RandomTablesStandard) {
    std::mt19937_64 rng(3);
    for (int t = 0; t < 40; ++t) expect_fk_matches_kdl(test::random_robot(rng, DhConvention::Standard), 5000, 100 + t);
}

TEST(FkVsKdl, RandomTablesModified) {
    std::mt19937_64 rng(4);
    for (int t = 0; t < 40; ++t) expect_fk_matches_kdl(test::random_robot(rng, DhConvention::Modified), 5000, 200 + t);
}

TEST(FkVsKdl, SingleMatchesKdlFarOutsideLimits) {
    // Angles of tens of radians exercise the argument reduction of the vectorised sincos.
    const Robot r = Robot::irb140_paper();
    const RowMatrixXd Q = test::random_configurations(r, 2000, 3.0, 5);
    for (Eigen::Index i = 0; i < Q.rows(); ++i) {
        const Eigen::VectorXd q = Q.row(i).transpose();
        ASSERT_LT(max_abs(r.tcp_position(q) - r.tcp_position_kdl(q)), kTol) << q.transpose();
    }
}

TEST(JacobianVsKdl, Irb140Modified) { expect_jacobian_matches_kdl(Robot::irb140(), 5000, 6); }
TEST(JacobianVsKdl, Irb140PaperStandard) { expect_jacobian_matches_kdl(Robot::irb140_paper(), 5000, 7); }

TEST(JacobianVsKdl, RandomTablesStandard) {
    std::mt19937_64 rng(8);
    for (int t = 0; t < 40; ++t)
        expect_jacobian_matches_kdl(test::random_robot(rng, DhConvention::Standard), 1000, 300 + t);
}

TEST(JacobianVsKdl, RandomTablesModified) {
    std::mt19937_64 rng(9);
    for (int t = 0; t < 40; ++t)
        expect_jacobian_matches_kdl(test::random_robot(rng, DhConvention::Modified), 1000, 400 + t);
}

// The batch kernel works in blocks of 64: sizes around the block edge.
class BatchJacobian : public ::testing::TestWithParam<int> {};

TEST_P(BatchJacobian, RowsMatchKdlAndPositionsEqualTcpPositionsBitForBit) {
    const int n = GetParam();
    std::mt19937_64 rng(10 + n);
    std::vector<Robot> robots{Robot::irb140(), Robot::irb140_paper(), test::random_robot(rng, DhConvention::Standard),
                              test::random_robot(rng, DhConvention::Modified)};
    for (const Robot& r : robots) {
        const int dof = r.dof();
        const RowMatrixXd Q = test::random_configurations(r, n, 0.25, 20 + n);
        RowMatrixX3d P(n, 3);
        RowMatrixXd J(n, 3 * dof);
        r.position_jacobians(Q, P, J);
        const RowMatrixX3d P_fk = r.tcp_positions(Q);
        EXPECT_EQ(std::memcmp(P.data(), P_fk.data(), sizeof(double) * 3 * n), 0) << r.name() << " n " << n;
        double worst = 0.0;
        for (int i = 0; i < n; ++i) {
            const Eigen::VectorXd q = Q.row(i).transpose();
            const Matrix3Xd Jk = r.position_jacobian_kdl(q);
            for (int a = 0; a < 3; ++a)
                for (int c = 0; c < dof; ++c) worst = std::max(worst, std::abs(J(i, a * dof + c) - Jk(a, c)));
        }
        EXPECT_LT(worst, kTol) << r.name() << " n " << n;
    }
}

TEST_P(BatchJacobian, BatchRowsEqualSingleCallsBitForBit) {
    const int n = GetParam();
    const Robot r = Robot::irb140();
    const RowMatrixXd Q = test::random_configurations(r, n, 0.25, 30 + n);
    const RowMatrixX3d P = r.tcp_positions(Q);
    RowMatrixX3d PJ(n, 3);
    RowMatrixXd J(n, 18);
    r.position_jacobians(Q, PJ, J);
    for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd q = Q.row(i).transpose();
        const Eigen::Vector3d p = r.tcp_position(q);
        const Matrix3Xd Ji = r.position_jacobian(q);
        for (int a = 0; a < 3; ++a) {
            ASSERT_EQ(P(i, a), p[a]) << "row " << i;
            for (int c = 0; c < 6; ++c) ASSERT_EQ(J(i, a * 6 + c), Ji(a, c)) << "row " << i;
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Sizes, BatchJacobian, ::testing::Values(1, 63, 64, 65, 1000));

TEST(BatchFk, EmptyBatchIsFine) {
    const Robot r = Robot::irb140();
    const RowMatrixXd Q(0, 6);
    EXPECT_EQ(r.tcp_positions(Q).rows(), 0);
}

TEST(BatchFk, StridedInputEqualsContiguousInput) {
    const Robot r = Robot::irb140();
    const RowMatrixXd wide = test::random_configurations(Robot::preset("irb140"), 130, 0.1, 40)
                                 .replicate(1, 2);  // 130 x 12: the first 6 columns are a strided view
    const RowMatrixXd Q = wide.leftCols(6);
    RowMatrixX3d P_view(130, 3);
    r.tcp_positions(wide.leftCols(6), P_view);
    const RowMatrixX3d P = r.tcp_positions(Q);
    EXPECT_EQ(max_abs(P_view - P), 0.0);

    RowMatrixXd Jwide = RowMatrixXd::Zero(130, 40);
    RowMatrixXd J(130, 18);
    RowMatrixX3d PJ(130, 3);
    r.position_jacobians(wide.leftCols(6), PJ, Jwide.leftCols(18));
    r.position_jacobians(Q, PJ, J);
    EXPECT_EQ(max_abs(Jwide.leftCols(18) - J), 0.0);
    EXPECT_EQ(max_abs(Jwide.rightCols(22)), 0.0);  // nothing written beyond the view
}

// ---------------------------------------------------------------------------------------------
// The kernels' instruction sets: the same bits from each set this CPU runs.

//! Runs a scope with one kernel set, back to the automatic choice after it.
struct KernelSet {
    explicit KernelSet(const std::string& name) { detail::use_fk_kernels(name); }
    ~KernelSet() { detail::use_fk_kernels(""); }
};

struct KernelOutputs {
    RowMatrixX3d P, PJ;
    RowMatrixXd J;
    std::vector<double> s, c;
};

KernelOutputs run_kernels(const std::string& set, const Robot& r, const RowMatrixXd& Q, const std::vector<double>& x) {
    const KernelSet use(set);
    EXPECT_EQ(detail::fk_kernel_set(), set);
    KernelOutputs out{RowMatrixX3d(Q.rows(), 3), RowMatrixX3d(Q.rows(), 3), RowMatrixXd(Q.rows(), 3 * r.dof()),
                      std::vector<double>(x.size()), std::vector<double>(x.size())};
    r.tcp_positions(Q, out.P);
    r.position_jacobians(Q, out.PJ, out.J);
    detail::sincos_batch(x.data(), out.s.data(), out.c.data(), static_cast<int>(x.size()));
    return out;
}

bool same_bits(const double* a, const double* b, Eigen::Index n) { return std::memcmp(a, b, sizeof(double) * n) == 0; }

TEST(KernelSets, BaselineFirstAndUnknownSetRefused) {
    const std::vector<std::string> sets = detail::fk_kernel_sets();
    ASSERT_FALSE(sets.empty());
    EXPECT_EQ(sets.front(), "baseline");
    EXPECT_EQ(detail::fk_kernel_set(), sets.back());
    EXPECT_THROW(detail::use_fk_kernels("avx9000"), Error);
    EXPECT_EQ(detail::fk_kernel_set(), sets.back());
}

TEST(KernelSets, EverySetOfThisCpuGivesTheSameBits) {
    const std::vector<std::string> sets = detail::fk_kernel_sets();
    if (sets.size() < 2) GTEST_SKIP() << "this CPU runs only the baseline kernels";
    std::mt19937_64 rng(50);
    std::vector<Robot> robots{Robot::irb140(), Robot::irb140_paper(), Robot::ur5e(), planar_2r_modified()};
    for (int t = 0; t < 6; ++t) robots.push_back(test::random_robot(rng, t % 2 ? DhConvention::Modified : DhConvention::Standard));
    std::uniform_real_distribution<double> u(-50.0, 50.0);
    std::vector<double> x(1003);
    for (double& v : x) v = u(rng);
    for (const Robot& r : robots) {
        const RowMatrixXd Q = test::random_configurations(r, 1001, 3.0, 51);  // a tail block of 41
        const KernelOutputs base = run_kernels(sets.front(), r, Q, x);
        for (std::size_t k = 1; k < sets.size(); ++k) {
            const KernelOutputs o = run_kernels(sets[k], r, Q, x);
            EXPECT_TRUE(same_bits(o.P.data(), base.P.data(), base.P.size())) << sets[k] << " " << r.name();
            EXPECT_TRUE(same_bits(o.PJ.data(), base.PJ.data(), base.PJ.size())) << sets[k] << " " << r.name();
            EXPECT_TRUE(same_bits(o.J.data(), base.J.data(), base.J.size())) << sets[k] << " " << r.name();
            EXPECT_TRUE(same_bits(o.s.data(), base.s.data(), base.s.size())) << sets[k];
            EXPECT_TRUE(same_bits(o.c.data(), base.c.data(), base.c.size())) << sets[k];
        }
        EXPECT_LT(max_abs(base.P - [&] { RowMatrixX3d K(Q.rows(), 3); r.tcp_positions_kdl(Q, K); return K; }()), kTol)
            << r.name();
    }
}

// ---------------------------------------------------------------------------------------------
// detail::sincos_batch

void expect_sincos_accurate(const std::vector<double>& x) {
    const int n = static_cast<int>(x.size());
    std::vector<double> s(n), c(n);
    detail::sincos_batch(x.data(), s.data(), c.data(), n);
    double ws = 0.0, wc = 0.0;
    int is = 0, ic = 0;
    for (int i = 0; i < n; ++i) {
        const double es = std::abs(s[i] - std::sin(x[i])), ec = std::abs(c[i] - std::cos(x[i]));
        if (es > ws) { ws = es; is = i; }
        if (ec > wc) { wc = ec; ic = i; }
    }
    EXPECT_LE(ws, 2e-16) << "sin worst at x = " << x[is];
    EXPECT_LE(wc, 2e-16) << "cos worst at x = " << x[ic];
}

TEST(SincosBatch, RandomValuesInPlusMinus50) {
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> u(-50.0, 50.0);
    std::vector<double> x(200001);
    for (double& v : x) v = u(rng);
    expect_sincos_accurate(x);
}

TEST(SincosBatch, WithinOneUlpOfLongDoubleReference) {
    // Relative accuracy away from the zeros (random arguments): under 1 ulp of the true value,
    // taken from sinl/cosl. glibc's std::sin stays under 0.52 ulp by the same measure.
    std::mt19937_64 rng(14);
    std::uniform_real_distribution<double> u(-50.0, 50.0);
    const int n = 200000;
    std::vector<double> x(n), s(n), c(n);
    for (double& v : x) v = u(rng);
    detail::sincos_batch(x.data(), s.data(), c.data(), n);
    double worst = 0.0, at = 0.0;
    for (int i = 0; i < n; ++i) {
        const long double xl = x[i];
        for (const auto& [got, truth] : {std::pair<double, long double>{s[i], std::sin(xl)}, {c[i], std::cos(xl)}}) {
            const double t = std::abs(static_cast<double>(truth));
            const double ulp = std::nextafter(t, 2.0) - t;
            const double err = static_cast<double>(std::abs(static_cast<long double>(got) - truth)) / ulp;
            if (err > worst) { worst = err; at = x[i]; }
        }
    }
    EXPECT_LT(worst, 1.0) << "worst at x = " << at;
}

TEST(SincosBatch, MultiplesOfQuarterPi) {
    std::vector<double> x;
    for (int k = -64; k <= 64; ++k) {
        x.push_back(k * (kPi / 4));
        x.push_back(std::nextafter(k * (kPi / 4), 100.0));
        x.push_back(std::nextafter(k * (kPi / 4), -100.0));
    }
    expect_sincos_accurate(x);
}

TEST(SincosBatch, ZeroTinyAndSignedValues) {
    std::vector<double> x{0.0, -0.0, 1e-300, -1e-300, 4.9e-324, 1e-8, -1e-8, 0.5, -0.5, 1.0, -1.0, 50.0, -50.0};
    expect_sincos_accurate(x);
    std::vector<double> s(x.size()), c(x.size());
    detail::sincos_batch(x.data(), s.data(), c.data(), static_cast<int>(x.size()));
    EXPECT_EQ(s[0], 0.0);
    EXPECT_EQ(c[0], 1.0);
    EXPECT_EQ(s[2], 1e-300);
}

TEST(SincosBatch, EveryLengthAndOddSign) {
    // Lengths that are not multiples of the vector width; sin is odd, cos even, sample by sample.
    std::mt19937_64 rng(13);
    std::uniform_real_distribution<double> u(-50.0, 50.0);
    for (int n = 1; n <= 19; ++n) {
        std::vector<double> x(n), xm(n), s(n), c(n), sm(n), cm(n);
        for (int i = 0; i < n; ++i) { x[i] = u(rng); xm[i] = -x[i]; }
        detail::sincos_batch(x.data(), s.data(), c.data(), n);
        detail::sincos_batch(xm.data(), sm.data(), cm.data(), n);
        for (int i = 0; i < n; ++i) {
            EXPECT_LE(std::abs(s[i] - std::sin(x[i])), 2e-16) << n << " " << x[i];
            EXPECT_LE(std::abs(c[i] - std::cos(x[i])), 2e-16) << n << " " << x[i];
            EXPECT_EQ(sm[i], -s[i]) << x[i];
            EXPECT_EQ(cm[i], c[i]) << x[i];
        }
    }
}

}  // namespace
}  // namespace pathopt
