#pragma once
//! \file tool_path.hpp Cartesian TCP path length of sampled joint-space paths.

#include <Eigen/Core>

#include "pathopt/robot.hpp"
#include "pathopt/spline.hpp"
#include "pathopt/types.hpp"

namespace pathopt {

//! Lengths per segment and in total [m].
struct PathLength {
    Eigen::VectorXd segments;  //!< one entry per segment [m]
    double total = 0.0;        //!< sum of the segments [m]
};

//! Sum of the chord lengths between the TCP positions of consecutive rows of Q (N x dof, rad) [m].
double polyline_length(const Robot& robot, const Eigen::Ref<const RowMatrixXd>& Q);

//! Each segment sampled at `density` equal parameter steps (density + 1 points), chords summed.
PathLength path_length(const Robot& robot, const JointSpline& path, int density);

//! Straight-line lower bound: distances between consecutive target TCP positions [m].
PathLength straight_line_bound(const Robot& robot, const Eigen::Ref<const RowMatrixXd>& targets);

//! Joint travel per joint: sum of |dq_j| over the samples of every segment [rad].
Eigen::VectorXd joint_travel(const JointSpline& path, int density);

//! Largest joint-limit violation over the samples of every segment [rad]; 0 when inside.
double max_limit_violation(const Robot& robot, const JointSpline& path, int density);

}  // namespace pathopt
