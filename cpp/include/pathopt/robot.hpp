#pragma once
//! \file robot.hpp Serial arms from DH tables: KDL chain, fast TCP positions and position Jacobians.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <kdl/chain.hpp>

#include "pathopt/types.hpp"

namespace pathopt {

//! How a DH table is read.
enum class DhConvention {
    //! Standard (distal) DH: T_i = Rz(q_i + theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
    Standard,
    //! Modified (proximal, Craig 1989) DH: T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i + theta_i) Tz(d_i);
    //! row i holds alpha_{i-1}, a_{i-1}, d_i, theta_i.
    Modified,
};

//! "standard" / "modified"; throws Error for anything else.
DhConvention parse_dh_convention(const std::string& name);
std::string to_string(DhConvention convention);

//! One row of a DH table (all revolute joints).
struct DhJoint {
    double a = 0.0;      //!< Link length [m]
    double alpha = 0.0;  //!< Link twist [rad]
    double d = 0.0;      //!< Link offset [m]
    double theta = 0.0;  //!< Joint angle offset added to q [rad]
};

//! Axis acceleration assumed where the maker publishes none: this many times the axis speed, per
//! second (the IRB140's axes reach full speed in 0.2 s). ABB does not publish the IRB140's [1/s].
inline constexpr double kAssumedAccelerationPerSpeed = 5.0;

//! Largest number of joints the fast evaluator handles.
inline constexpr int kMaxDof = 16;

//! An immutable serial arm of revolute joints. Thread-safe: every method is const and
//! allocation-free scratch lives on the stack, so threads may share one Robot.
//! Joint angles are radians, lengths metres. The TCP is the origin of the last DH frame.
class Robot {
public:
    //! \param lower, upper  joint limits [rad], each of size dof
    //! \param max_velocity  maximum axis speeds [rad/s]; empty means unknown (infinite)
    //! \param max_acceleration  maximum axis accelerations [rad/s^2]; empty with speeds given means
    //!        the assumed default, kAssumedAccelerationPerSpeed times each speed (acceleration_assumed())
    Robot(std::string name, DhConvention convention, std::vector<DhJoint> joints,
          Eigen::VectorXd lower, Eigen::VectorXd upper, Eigen::VectorXd max_velocity = {},
          Eigen::VectorXd max_acceleration = {});

    //! The real ABB IRB140: the paper's Table 2 read as modified DH, ABB's axis ranges and speeds.
    static Robot irb140();
    //! The paper's kinematics: Table 2 read as standard DH (not the real arm), same limits.
    static Robot irb140_paper();
    //! A preset by name ("irb140", "irb140-paper"); throws Error naming the known presets.
    static Robot preset(const std::string& name);
    static std::vector<std::string> preset_names();

    const std::string& name() const { return name_; }
    DhConvention convention() const { return convention_; }
    const std::vector<DhJoint>& joints() const { return joints_; }
    int dof() const { return static_cast<int>(joints_.size()); }
    const Eigen::VectorXd& lower() const { return lower_; }                 //!< [rad]
    const Eigen::VectorXd& upper() const { return upper_; }                 //!< [rad]
    const Eigen::VectorXd& max_velocity() const { return max_velocity_; }   //!< [rad/s], may be empty
    //! [rad/s^2]; empty only when the speeds are unknown too
    const Eigen::VectorXd& max_acceleration() const { return max_acceleration_; }
    //! The accelerations are the assumed default (kAssumedAccelerationPerSpeed x speed), not the maker's.
    bool acceleration_assumed() const { return acceleration_assumed_; }
    //! The KDL chain built from the DH table (Frame::DH or Frame::DH_Craig1989).
    const KDL::Chain& chain() const { return chain_; }

    //! Largest amount by which q leaves the joint limits [rad]; 0 when inside.
    double limit_violation(const Eigen::Ref<const Eigen::VectorXd>& q) const;

    //! TCP position [m] of one configuration (fast evaluator).
    Eigen::Vector3d tcp_position(const Eigen::Ref<const Eigen::VectorXd>& q) const;
    //! TCP positions [m] of a batch: Q is N x dof [rad], P is N x 3, written in place.
    void tcp_positions(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P) const;
    RowMatrixX3d tcp_positions(const Eigen::Ref<const RowMatrixXd>& Q) const;

    //! 3 x dof position Jacobian dp/dq [m/rad] (fast evaluator).
    Matrix3Xd position_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const;
    //! Batch: J is N x (3*dof), row i holding J_i row-major (dx/dq..., dy/dq..., dz/dq...).
    //! P (N x 3) receives the TCP positions at the same time.
    void position_jacobians(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P,
                            Eigen::Ref<RowMatrixXd> J) const;

    //! Reference implementations through KDL's ChainFkSolverPos_recursive / ChainJntToJacSolver.
    Eigen::Vector3d tcp_position_kdl(const Eigen::Ref<const Eigen::VectorXd>& q) const;
    void tcp_positions_kdl(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P) const;
    Matrix3Xd position_jacobian_kdl(const Eigen::Ref<const Eigen::VectorXd>& q) const;

private:
    void check_dof(Eigen::Index cols, const char* what) const;

    std::string name_;
    DhConvention convention_;
    std::vector<DhJoint> joints_;
    Eigen::VectorXd lower_, upper_, max_velocity_, max_acceleration_;
    bool acceleration_assumed_ = false;
    KDL::Chain chain_;
    //! Per joint: the fixed transform before the joint, Tx(pre_a) Rx(pre_alpha), and after it,
    //! Tz(d) Tx(post_a) Rx(post_alpha). Standard DH has pre = 0; modified DH shifts a/alpha forward.
    std::vector<double> pre_a_, pre_ca_, pre_sa_, theta_, d_, post_a_, post_ca_, post_sa_;
    int rot_joints_ = 0;  //!< joints whose rotation moves the TCP (a trailing joint with no x offset does not)
};

namespace detail {
//! sin and cos of n angles, vectorised and accurate to about 1 ulp for |x| < 1e5.
void sincos_batch(const double* x, double* s, double* c, int n);
}  // namespace detail

}  // namespace pathopt
