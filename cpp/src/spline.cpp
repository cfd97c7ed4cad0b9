#include "pathopt/spline.hpp"

#include <cmath>
#include <sstream>

#include "pathopt/error.hpp"

namespace pathopt {

Interpolation parse_interpolation(const std::string& name) {
    if (name == "linear") return Interpolation::Linear;
    if (name == "cubic") return Interpolation::Cubic;
    if (name == "quintic") return Interpolation::Quintic;
    if (name == "clamped") return Interpolation::Clamped;
    throw Error("unknown interpolation '" + name + "' (expected linear, cubic, quintic or clamped)");
}

std::string to_string(Interpolation kind) {
    switch (kind) {
        case Interpolation::Linear: return "linear";
        case Interpolation::Cubic: return "cubic";
        case Interpolation::Quintic: return "quintic";
        case Interpolation::Clamped: return "clamped";
    }
    return "?";
}

std::vector<std::string> interpolation_names() { return {"linear", "cubic", "quintic", "clamped"}; }

void detail::solve_banded(int kl, int ku, Eigen::Ref<Eigen::MatrixXd> ab, Eigen::Ref<Eigen::MatrixXd> b) {
    const int n = static_cast<int>(ab.cols());
    const int w = kl + ku;  // upper bandwidth after fill-in
    if (ab.rows() != 2 * kl + ku + 1 || b.rows() != n) throw Error("solve_banded: inconsistent sizes");
    auto A = [&](int i, int j) -> double& { return ab(w + i - j, j); };
    double scale = 0.0;
    for (int j = 0; j < n; ++j)
        for (int r = 0; r < ab.rows(); ++r) scale = std::max(scale, std::abs(ab(r, j)));
    for (int j = 0; j < n; ++j) {
        const int last = std::min(n - 1, j + kl);
        int piv = j;
        for (int i = j + 1; i <= last; ++i)
            if (std::abs(A(i, j)) > std::abs(A(piv, j))) piv = i;
        if (!(std::abs(A(piv, j)) > 1e-14 * scale)) throw Error("solve_banded: singular system");
        const int cend = std::min(n - 1, j + w);
        if (piv != j) {
            for (int c = j; c <= cend; ++c) std::swap(A(j, c), A(piv, c));
            b.row(j).swap(b.row(piv));
        }
        const double inv = 1.0 / A(j, j);
        for (int i = j + 1; i <= last; ++i) {
            const double f = A(i, j) * inv;
            if (f == 0.0) continue;
            A(i, j) = 0.0;
            for (int c = j + 1; c <= cend; ++c) A(i, c) -= f * A(j, c);
            b.row(i) -= f * b.row(j);
        }
    }
    for (int j = n - 1; j >= 0; --j) {
        const int cend = std::min(n - 1, j + w);
        for (int c = j + 1; c <= cend; ++c) b.row(j) -= A(j, c) * b.row(c);
        b.row(j) /= A(j, j);
    }
}

namespace {

// Cubic Hermite on a unit interval from y0, y1, v0, v1: coefficients of t^0..t^3.
void cubic_hermite(const Eigen::RowVectorXd& y0, const Eigen::RowVectorXd& y1, const Eigen::RowVectorXd& v0,
                   const Eigen::RowVectorXd& v1, RowMatrixXd& out, int row) {
    const Eigen::RowVectorXd D = y1 - y0;
    out.row(row + 0) = y0;
    out.row(row + 1) = v0;
    out.row(row + 2) = 3.0 * D - 2.0 * v0 - v1;
    out.row(row + 3) = -2.0 * D + v0 + v1;
}

// Quintic Hermite on a unit interval from y, y', y'' at both ends: coefficients of t^0..t^5.
void quintic_hermite(const Eigen::RowVectorXd& y0, const Eigen::RowVectorXd& y1, const Eigen::RowVectorXd& v0,
                     const Eigen::RowVectorXd& v1, const Eigen::RowVectorXd& a0, const Eigen::RowVectorXd& a1,
                     RowMatrixXd& out, int row) {
    const Eigen::RowVectorXd D = y1 - y0;
    out.row(row + 0) = y0;
    out.row(row + 1) = v0;
    out.row(row + 2) = 0.5 * a0;
    out.row(row + 3) = 10.0 * D - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1;
    out.row(row + 4) = -15.0 * D + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1;
    out.row(row + 5) = 6.0 * D - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1;
}

}  // namespace

JointSpline::JointSpline(Interpolation kind, const Eigen::Ref<const RowMatrixXd>& targets)
    : kind_(kind), dof_(static_cast<int>(targets.cols())), num_targets_(static_cast<int>(targets.rows())),
      targets_(targets) {
    const int N = num_targets_;
    if (N < 2) throw Error("a path needs at least two targets, got " + std::to_string(N));
    if (dof_ < 1) throw Error("targets have no joint columns");
    if (!targets_.allFinite()) throw Error("targets must be finite");
    const int S = N - 1;
    switch (kind_) {
        case Interpolation::Linear: {
            degree_ = 1;
            coeffs_.resize(2 * S, dof_);
            for (int s = 0; s < S; ++s) {
                coeffs_.row(2 * s) = targets_.row(s);
                coeffs_.row(2 * s + 1) = targets_.row(s + 1) - targets_.row(s);
            }
            break;
        }
        case Interpolation::Cubic:
        case Interpolation::Clamped: {
            degree_ = 3;
            // Unknowns: the knot velocities v_k. Interior: v_{k-1} + 4 v_k + v_{k+1} = 3 (y_{k+1} - y_{k-1}).
            Eigen::MatrixXd ab = Eigen::MatrixXd::Zero(4, N);  // kl = ku = 1
            Eigen::MatrixXd rhs(N, dof_);
            auto A = [&](int i, int j) -> double& { return ab(2 + i - j, j); };
            if (kind_ == Interpolation::Cubic) {
                A(0, 0) = 2; A(0, 1) = 1;
                rhs.row(0) = 3.0 * (targets_.row(1) - targets_.row(0));
                A(N - 1, N - 2) = 1; A(N - 1, N - 1) = 2;
                rhs.row(N - 1) = 3.0 * (targets_.row(N - 1) - targets_.row(N - 2));
            } else {
                A(0, 0) = 1; A(0, 1) = 0;
                rhs.row(0).setZero();
                A(N - 1, N - 2) = 0; A(N - 1, N - 1) = 1;
                rhs.row(N - 1).setZero();
            }
            for (int k = 1; k < N - 1; ++k) {
                A(k, k - 1) = 1; A(k, k) = 4; A(k, k + 1) = 1;
                rhs.row(k) = 3.0 * (targets_.row(k + 1) - targets_.row(k - 1));
            }
            detail::solve_banded(1, 1, ab, rhs);
            coeffs_.resize(4 * S, dof_);
            for (int s = 0; s < S; ++s)
                cubic_hermite(targets_.row(s), targets_.row(s + 1), rhs.row(s), rhs.row(s + 1), coeffs_, 4 * s);
            break;
        }
        case Interpolation::Quintic: {
            // With one segment, the third and fourth derivatives zero at both ends leave two
            // coefficients free.
            if (N < 3) throw Error("a quintic spline needs at least three targets, got " + std::to_string(N));
            degree_ = 5;
            // Unknowns x = (v_0, a_0, v_1, a_1, ...): knot first and second derivatives. Each Hermite
            // segment gives its third and fourth end derivatives as linear forms in (D, v0, a0, v1, a1).
            // Rows: q''' and q'''' zero at u = 0; continuity of both at each interior knot; zero at u = N-1.
            struct Form { double D, v0, a0, v1, a1; };
            // from c3..c5 of quintic_hermite: q'''(0) = 6 c3, q''''(0) = 24 c4,
            // q'''(1) = 6 c3 + 24 c4 + 60 c5, q''''(1) = 24 c4 + 120 c5
            const Form d3_0{60, -36, -9, -24, 3}, d4_0{-360, 192, 36, 168, -24};
            const Form d3_1{60, -24, -3, -36, 9}, d4_1{360, -168, -24, -192, 36};
            const int M = 2 * N;
            const int kl = 3, ku = 3;
            Eigen::MatrixXd ab = Eigen::MatrixXd::Zero(2 * kl + ku + 1, M);
            Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(M, dof_);
            auto A = [&](int i, int j) -> double& { return ab(kl + ku + i - j, j); };
            // add sign * form of segment s (knots s, s+1) to row r
            auto add = [&](int r, int s, const Form& f, double sign) {
                A(r, 2 * s) += sign * f.v0; A(r, 2 * s + 1) += sign * f.a0;
                A(r, 2 * s + 2) += sign * f.v1; A(r, 2 * s + 3) += sign * f.a1;
                rhs.row(r) -= sign * f.D * (targets_.row(s + 1) - targets_.row(s));
            };
            add(0, 0, d3_0, 1.0);
            add(1, 0, d4_0, 1.0);
            for (int k = 1; k < N - 1; ++k) {
                add(2 * k, k - 1, d3_1, 1.0); add(2 * k, k, d3_0, -1.0);
                add(2 * k + 1, k - 1, d4_1, 1.0); add(2 * k + 1, k, d4_0, -1.0);
            }
            add(M - 2, S - 1, d3_1, 1.0);
            add(M - 1, S - 1, d4_1, 1.0);
            detail::solve_banded(kl, ku, ab, rhs);
            coeffs_.resize(6 * S, dof_);
            for (int s = 0; s < S; ++s)
                quintic_hermite(targets_.row(s), targets_.row(s + 1), rhs.row(2 * s), rhs.row(2 * s + 2),
                                rhs.row(2 * s + 1), rhs.row(2 * s + 3), coeffs_, 6 * s);
            break;
        }
    }
}

namespace {
// d-th derivative of sum_k c_k t^k at t, c being rows [row, row + degree] of coeffs, joint j.
inline double horner(const RowMatrixXd& coeffs, int row, int degree, int j, double t, int d) {
    double acc = 0.0;
    for (int k = degree; k >= d; --k) {
        double f = 1.0;
        for (int m = 0; m < d; ++m) f *= static_cast<double>(k - m);
        acc = acc * t + f * coeffs(row + k, j);
    }
    return acc;
}
}  // namespace

Eigen::VectorXd JointSpline::evaluate(double u, int derivative) const {
    Eigen::VectorXd uu(1);
    uu[0] = u;
    RowMatrixXd out(1, dof_);
    evaluate(uu, derivative, out);
    return out.row(0).transpose();
}

RowMatrixXd JointSpline::evaluate(const Eigen::Ref<const Eigen::VectorXd>& u, int derivative) const {
    RowMatrixXd out(u.size(), dof_);
    evaluate(u, derivative, out);
    return out;
}

void JointSpline::evaluate(const Eigen::Ref<const Eigen::VectorXd>& u, int derivative,
                           Eigen::Ref<RowMatrixXd> out) const {
    if (derivative < 0 || derivative > 3)
        throw Error("derivative order must be 0..3, got " + std::to_string(derivative));
    if (out.rows() != u.size() || out.cols() != dof_) throw Error("evaluate: output has the wrong shape");
    const double umax = num_targets_ - 1;
    for (Eigen::Index i = 0; i < u.size(); ++i) {
        const double ui = u[i];
        if (!(ui >= 0.0 && ui <= umax)) {
            std::ostringstream os;
            os << "u = " << ui << " outside the spline's range [0, " << umax << "]";
            throw Error(os.str());
        }
        int s = std::min(static_cast<int>(std::floor(ui)), num_targets_ - 2);
        const double t = ui - s;
        for (int j = 0; j < dof_; ++j) out(i, j) = horner(coeffs_, s * (degree_ + 1), degree_, j, t, derivative);
    }
}

RowMatrixXd JointSpline::sample_segment(int segment, int density) const {
    if (segment < 0 || segment >= num_segments())
        throw Error("segment " + std::to_string(segment) + " out of range");
    if (density < 1) throw Error("density must be at least 1, got " + std::to_string(density));
    RowMatrixXd out(density + 1, dof_);
    const int row = segment * (degree_ + 1);
    out.row(0) = targets_.row(segment);
    for (int i = 1; i < density; ++i) {
        const double t = static_cast<double>(i) / density;
        for (int j = 0; j < dof_; ++j) out(i, j) = horner(coeffs_, row, degree_, j, t, 0);
    }
    out.row(density) = targets_.row(segment + 1);
    return out;
}

Eigen::VectorXd JointSpline::coefficients(int segment, int joint) const {
    if (segment < 0 || segment >= num_segments() || joint < 0 || joint >= dof_)
        throw Error("coefficients: segment or joint out of range");
    return coeffs_.block(segment * (degree_ + 1), joint, degree_ + 1, 1);
}

}  // namespace pathopt
