#pragma once
//! \file spline.hpp Joint-space interpolation through ordered targets on uniform knots.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "pathopt/types.hpp"

namespace pathopt {

//! How the joints move between targets. Target k sits at parameter u = k.
enum class Interpolation {
    Linear,   //!< piecewise linear (MoveJ)
    Cubic,    //!< natural cubic spline: q'' = 0 at both ends
    Quintic,  //!< quintic spline, C4, q''' = q'''' = 0 at both ends (the paper's)
    Clamped,  //!< cubic spline with q' = 0 at both ends
};

//! "linear", "cubic", "quintic", "clamped"; throws Error naming the valid ones.
Interpolation parse_interpolation(const std::string& name);
std::string to_string(Interpolation kind);
std::vector<std::string> interpolation_names();

//! A piecewise polynomial per joint through N >= 2 targets. Immutable after construction.
//! Segment s covers u in [s, s+1]; the systems are solved in O(N) by a banded solver.
class JointSpline {
public:
    //! \param targets N x dof [rad], one target per row
    JointSpline(Interpolation kind, const Eigen::Ref<const RowMatrixXd>& targets);

    Interpolation kind() const { return kind_; }
    int dof() const { return dof_; }
    int num_targets() const { return num_targets_; }
    int num_segments() const { return num_targets_ - 1; }
    int degree() const { return degree_; }
    const RowMatrixXd& targets() const { return targets_; }

    //! Value (derivative 0) or derivative 1..3 with respect to u at u in [0, N-1] [rad/u^k].
    Eigen::VectorXd evaluate(double u, int derivative = 0) const;
    //! Batch: out is len(u) x dof.
    void evaluate(const Eigen::Ref<const Eigen::VectorXd>& u, int derivative,
                  Eigen::Ref<RowMatrixXd> out) const;
    RowMatrixXd evaluate(const Eigen::Ref<const Eigen::VectorXd>& u, int derivative = 0) const;

    //! Segment s sampled at `density` equal steps: density + 1 rows, first and last are its targets.
    RowMatrixXd sample_segment(int segment, int density) const;

    //! Polynomial coefficients of segment s, joint j, in t = u - s, lowest power first.
    Eigen::VectorXd coefficients(int segment, int joint) const;

private:
    Interpolation kind_;
    int dof_ = 0, num_targets_ = 0, degree_ = 0;
    RowMatrixXd targets_;
    //! (segments * (degree+1)) x dof: row s*(degree+1)+k holds the t^k coefficient of segment s.
    RowMatrixXd coeffs_;
};

namespace detail {
//! Solves A x = b in place for a banded A with kl sub- and ku super-diagonals, by Gaussian
//! elimination with partial pivoting, O(n (kl+ku) kl). band(r, c) is stored as in LAPACK's
//! dgbsv with room for fill-in: ab has 2*kl+ku+1 rows, element A(i,j) at ab(kl+ku+i-j, j).
//! b holds one right-hand side per column. Throws Error when A is singular.
void solve_banded(int kl, int ku, Eigen::Ref<Eigen::MatrixXd> ab, Eigen::Ref<Eigen::MatrixXd> b);
}  // namespace detail

}  // namespace pathopt
