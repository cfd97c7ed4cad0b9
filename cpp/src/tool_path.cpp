#include "pathopt/tool_path.hpp"

#include <cmath>

#include "pathopt/error.hpp"

namespace pathopt {

namespace {
double chord_sum(const RowMatrixX3d& P) {
    double total = 0.0;
    for (Eigen::Index i = 1; i < P.rows(); ++i) total += (P.row(i) - P.row(i - 1)).norm();
    return total;
}
void check_density(int density) {
    if (density < 1) throw Error("density must be at least 1, got " + std::to_string(density));
}
}  // namespace

double polyline_length(const Robot& robot, const Eigen::Ref<const RowMatrixXd>& Q) {
    return chord_sum(robot.tcp_positions(Q));
}

PathLength path_length(const Robot& robot, const JointSpline& path, int density) {
    check_density(density);
    if (path.dof() != robot.dof())
        throw Error("path has " + std::to_string(path.dof()) + " joints, robot '" + robot.name() + "' has " +
                    std::to_string(robot.dof()));
    PathLength out;
    out.segments.resize(path.num_segments());
    RowMatrixX3d P(density + 1, 3);
    for (int s = 0; s < path.num_segments(); ++s) {
        const RowMatrixXd Q = path.sample_segment(s, density);
        robot.tcp_positions(Q, P);
        out.segments[s] = chord_sum(P);
    }
    out.total = out.segments.sum();
    return out;
}

PathLength straight_line_bound(const Robot& robot, const Eigen::Ref<const RowMatrixXd>& targets) {
    if (targets.rows() < 2) throw Error("a path needs at least two targets");
    const RowMatrixX3d P = robot.tcp_positions(targets);
    PathLength out;
    out.segments.resize(targets.rows() - 1);
    for (Eigen::Index s = 0; s + 1 < targets.rows(); ++s) out.segments[s] = (P.row(s + 1) - P.row(s)).norm();
    out.total = out.segments.sum();
    return out;
}

Eigen::VectorXd joint_travel(const JointSpline& path, int density) {
    check_density(density);
    Eigen::VectorXd travel = Eigen::VectorXd::Zero(path.dof());
    for (int s = 0; s < path.num_segments(); ++s) {
        const RowMatrixXd Q = path.sample_segment(s, density);
        for (Eigen::Index i = 1; i < Q.rows(); ++i) travel += (Q.row(i) - Q.row(i - 1)).cwiseAbs().transpose();
    }
    return travel;
}

double max_limit_violation(const Robot& robot, const JointSpline& path, int density) {
    check_density(density);
    double worst = 0.0;
    for (int s = 0; s < path.num_segments(); ++s) {
        const RowMatrixXd Q = path.sample_segment(s, density);
        for (Eigen::Index i = 0; i < Q.rows(); ++i) worst = std::max(worst, robot.limit_violation(Q.row(i).transpose()));
    }
    return worst;
}

}  // namespace pathopt
