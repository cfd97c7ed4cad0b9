#pragma once
//! \file types.hpp Matrix aliases and angle constants shared by every header.

#include <Eigen/Core>

namespace pathopt {

//! Row-major dynamic matrix: one configuration (or one sample) per row, as numpy lays it out.
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
//! N x 3 row-major matrix of positions [m].
using RowMatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
//! 3 x n position Jacobian [m/rad].
using Matrix3Xd = Eigen::Matrix<double, 3, Eigen::Dynamic>;

inline constexpr double kPi = 3.141592653589793;    //!< [rad]
inline constexpr double kRadPerDeg = kPi / 180.0;   //!< degrees -> radians [rad/deg]

}  // namespace pathopt
