#include "pathopt/robot.hpp"

#include <cmath>
#include <sstream>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include "pathopt/error.hpp"

namespace pathopt {

namespace {


Eigen::VectorXd deg(std::initializer_list<double> values) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
    Eigen::Index i = 0;
    for (double x : values) v[i++] = x * kRadPerDeg;
    return v;
}

//! The paper's Table 2 (a, alpha, d, theta offset per row), in metres and radians.
std::vector<DhJoint> irb140_table2() {
    const double alpha[] = {0, -90, 0, -90, 90, -90};
    const double a[] = {0, 0.070, 0.360, 0, 0, 0};
    const double d[] = {0.352, 0, 0, 0.380, 0, 0.065};
    const double theta[] = {0, -90, 0, 0, 0, 180};
    std::vector<DhJoint> rows;
    for (int i = 0; i < 6; ++i) rows.push_back({a[i], alpha[i] * kRadPerDeg, d[i], theta[i] * kRadPerDeg});
    return rows;
}

Eigen::VectorXd irb140_lower() { return deg({-180, -90, -230, -200, -115, -400}); }
Eigen::VectorXd irb140_upper() { return deg({180, 110, 50, 200, 115, 400}); }
Eigen::VectorXd irb140_speed() { return deg({200, 200, 260, 360, 360, 450}); }

bool finite(double x) { return std::isfinite(x); }

}  // namespace

DhConvention parse_dh_convention(const std::string& name) {
    if (name == "standard") return DhConvention::Standard;
    if (name == "modified") return DhConvention::Modified;
    throw Error("unknown DH convention '" + name + "' (expected 'standard' or 'modified')");
}

std::string to_string(DhConvention convention) {
    return convention == DhConvention::Standard ? "standard" : "modified";
}

Robot::Robot(std::string name, DhConvention convention, std::vector<DhJoint> joints,
             Eigen::VectorXd lower, Eigen::VectorXd upper, Eigen::VectorXd max_velocity,
             Eigen::VectorXd max_acceleration)
    : name_(std::move(name)),
      convention_(convention),
      joints_(std::move(joints)),
      lower_(std::move(lower)),
      upper_(std::move(upper)),
      max_velocity_(std::move(max_velocity)),
      max_acceleration_(std::move(max_acceleration)) {
    const int n = dof();
    if (n < 1) throw Error("robot '" + name_ + "': the DH table has no joints");
    if (n > kMaxDof)
        throw Error("robot '" + name_ + "': " + std::to_string(n) + " joints, at most " +
                    std::to_string(kMaxDof) + " are supported");
    if (lower_.size() != n || upper_.size() != n)
        throw Error("robot '" + name_ + "': " + std::to_string(n) + " joints but " +
                    std::to_string(lower_.size()) + " lower and " + std::to_string(upper_.size()) +
                    " upper limits");
    if (max_velocity_.size() != 0 && max_velocity_.size() != n)
        throw Error("robot '" + name_ + "': " + std::to_string(n) + " joints but " +
                    std::to_string(max_velocity_.size()) + " maximum velocities");
    if (max_acceleration_.size() != 0 && max_acceleration_.size() != n)
        throw Error("robot '" + name_ + "': " + std::to_string(n) + " joints but " +
                    std::to_string(max_acceleration_.size()) + " maximum accelerations");
    if (max_acceleration_.size() != 0 && max_velocity_.size() == 0)
        throw Error("robot '" + name_ + "': maximum accelerations given without maximum velocities");
    for (int i = 0; i < n; ++i) {
        const DhJoint& j = joints_[i];
        const std::string where = "robot '" + name_ + "', joint " + std::to_string(i + 1) + ": ";
        if (!finite(j.a) || !finite(j.alpha) || !finite(j.d) || !finite(j.theta))
            throw Error(where + "DH parameters must be finite");
        if (!finite(lower_[i]) || !finite(upper_[i]) || !(lower_[i] < upper_[i]))
            throw Error(where + "joint limits must be finite with lower < upper");
        if (max_velocity_.size() && !(max_velocity_[i] > 0.0 && finite(max_velocity_[i])))
            throw Error(where + "maximum velocity must be positive and finite");
        if (max_acceleration_.size() && !(max_acceleration_[i] > 0.0 && finite(max_acceleration_[i])))
            throw Error(where + "maximum acceleration must be positive and finite");
    }
    if (max_velocity_.size() != 0 && max_acceleration_.size() == 0) {
        max_acceleration_ = kAssumedAccelerationPerSpeed * max_velocity_;
        acceleration_assumed_ = true;
    }

    // Fast evaluator parameters: per joint, Tx(pre_a) Rx(pre_alpha) Rz(q + theta) Tz(d) Tx(post_a) Rx(post_alpha).
    pre_a_.assign(n, 0.0); pre_ca_.assign(n, 1.0); pre_sa_.assign(n, 0.0);
    post_a_.assign(n, 0.0); post_ca_.assign(n, 1.0); post_sa_.assign(n, 0.0);
    theta_.resize(n); d_.resize(n);
    for (int i = 0; i < n; ++i) {
        const DhJoint& j = joints_[i];
        theta_[i] = j.theta;
        d_[i] = j.d;
        // Quarter turns are snapped (cos(pi/2) is 6e-17 in double): the evaluator then swaps axes
        // instead of multiplying, and differs from KDL by a few 1e-17 m at most.
        double ca = std::cos(j.alpha), sa = std::sin(j.alpha);
        if (std::abs(ca) < 1e-15) { ca = 0.0; sa = sa > 0 ? 1.0 : -1.0; }
        if (std::abs(sa) < 1e-15) { sa = 0.0; ca = ca > 0 ? 1.0 : -1.0; }
        if (convention_ == DhConvention::Standard) {
            post_a_[i] = j.a; post_ca_[i] = ca; post_sa_[i] = sa;
        } else {
            pre_a_[i] = j.a; pre_ca_[i] = ca; pre_sa_[i] = sa;
        }
    }
    // A trailing joint whose following transform has no x offset cannot move the TCP.
    rot_joints_ = n;
    if (post_a_[n - 1] == 0.0) rot_joints_ = n - 1;

    // The KDL chain.
    using KDL::Frame;
    using KDL::Joint;
    using KDL::Segment;
    if (convention_ == DhConvention::Standard) {
        for (const DhJoint& j : joints_)
            chain_.addSegment(Segment(Joint(Joint::RotZ), Frame::DH(j.a, j.alpha, j.d, j.theta)));
    } else {
        // KDL applies a segment's joint before its tip frame, so modified DH is a fixed base
        // segment carrying row 1, then one RotZ joint per row whose tip carries the next row.
        const DhJoint& j0 = joints_[0];
        chain_.addSegment(Segment(Joint(Joint::Fixed), Frame::DH_Craig1989(j0.a, j0.alpha, j0.d, j0.theta)));
        for (int i = 0; i < n; ++i) {
            Frame tip = Frame::Identity();
            if (i + 1 < n) {
                const DhJoint& jn = joints_[i + 1];
                tip = Frame::DH_Craig1989(jn.a, jn.alpha, jn.d, jn.theta);
            }
            chain_.addSegment(Segment(Joint(Joint::RotZ), tip));
        }
    }
}

Robot Robot::irb140() {
    return Robot("irb140", DhConvention::Modified, irb140_table2(), irb140_lower(), irb140_upper(),
                 irb140_speed());
}

Robot Robot::irb140_paper() {
    return Robot("irb140-paper", DhConvention::Standard, irb140_table2(), irb140_lower(),
                 irb140_upper(), irb140_speed());
}

std::vector<std::string> Robot::preset_names() { return {"irb140", "irb140-paper"}; }

Robot Robot::preset(const std::string& name) {
    if (name == "irb140") return irb140();
    if (name == "irb140-paper") return irb140_paper();
    std::string known;
    for (const auto& p : preset_names()) known += (known.empty() ? "" : ", ") + p;
    throw Error("unknown robot '" + name + "' (presets: " + known + ")");
}

void Robot::check_dof(Eigen::Index cols, const char* what) const {
    if (cols != dof()) {
        std::ostringstream os;
        os << what << ": " << cols << " joint values given, robot '" << name_ << "' has " << dof();
        throw Error(os.str());
    }
}

double Robot::limit_violation(const Eigen::Ref<const Eigen::VectorXd>& q) const {
    check_dof(q.size(), "limit_violation");
    double worst = 0.0;
    for (int i = 0; i < dof(); ++i)
        worst = std::max({worst, lower_[i] - q[i], q[i] - upper_[i]});
    return worst;
}

Eigen::Vector3d Robot::tcp_position(const Eigen::Ref<const Eigen::VectorXd>& q) const {
    check_dof(q.size(), "tcp_position");
    RowMatrixXd Q = q.transpose();
    RowMatrixX3d P(1, 3);
    tcp_positions(Q, P);
    return P.row(0).transpose();
}

RowMatrixX3d Robot::tcp_positions(const Eigen::Ref<const RowMatrixXd>& Q) const {
    RowMatrixX3d P(Q.rows(), 3);
    tcp_positions(Q, P);
    return P;
}

Matrix3Xd Robot::position_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const {
    check_dof(q.size(), "position_jacobian");
    RowMatrixXd Q = q.transpose();
    RowMatrixX3d P(1, 3);
    RowMatrixXd J(1, 3 * dof());
    position_jacobians(Q, P, J);
    Matrix3Xd out(3, dof());
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < dof(); ++c) out(r, c) = J(0, r * dof() + c);
    return out;
}

Eigen::Vector3d Robot::tcp_position_kdl(const Eigen::Ref<const Eigen::VectorXd>& q) const {
    check_dof(q.size(), "tcp_position_kdl");
    KDL::ChainFkSolverPos_recursive solver(chain_);
    KDL::JntArray jq(dof());
    jq.data = q;
    KDL::Frame f;
    if (solver.JntToCart(jq, f) < 0) throw Error("KDL forward kinematics failed");
    return {f.p.x(), f.p.y(), f.p.z()};
}

void Robot::tcp_positions_kdl(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P) const {
    check_dof(Q.cols(), "tcp_positions_kdl");
    if (P.rows() != Q.rows()) throw Error("tcp_positions_kdl: output has the wrong number of rows");
    KDL::ChainFkSolverPos_recursive solver(chain_);
    KDL::JntArray jq(dof());
    KDL::Frame f;
    for (Eigen::Index i = 0; i < Q.rows(); ++i) {
        jq.data = Q.row(i).transpose();
        solver.JntToCart(jq, f);
        P(i, 0) = f.p.x(); P(i, 1) = f.p.y(); P(i, 2) = f.p.z();
    }
}

Matrix3Xd Robot::position_jacobian_kdl(const Eigen::Ref<const Eigen::VectorXd>& q) const {
    check_dof(q.size(), "position_jacobian_kdl");
    KDL::ChainJntToJacSolver solver(chain_);
    KDL::JntArray jq(dof());
    jq.data = q;
    KDL::Jacobian jac(dof());
    if (solver.JntToJac(jq, jac) < 0) throw Error("KDL Jacobian failed");
    return jac.data.topRows(3);
}

}  // namespace pathopt
