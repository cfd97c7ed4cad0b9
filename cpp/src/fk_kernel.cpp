// The fast TCP evaluator: positions and position Jacobians of a batch of configurations, for any
// serial chain of fixed transforms and revolute joints (DH tables and URDF chains alike).
//
// Robot::build_kernel reduces the KDL chain to TCP = G_1 Rz(q_1) G_2 Rz(q_2) ... G_n Rz(q_n) tip:
// each joint's axis is turned onto z by a rotation folded into the fixed transforms around it, and
// consecutive fixed segments (fixed joints, DH rows, the tool) are composed once at load. A G_j
// whose rotation is a signed permutation (quarter turns: every DH twist of 0/+-90/180 deg, every
// URDF rpy of quarter turns) costs a relabelling of the state's columns and sign flips; only a
// general one costs a 3x3 product.
//
// Samples are processed in blocks of kBlock, structure-of-arrays, so that the compiler vectorises
// every inner loop (sincos included). The kernels are compiled twice, for baseline x86-64 and for
// AVX2, and chosen at load time (target_clones); floating-point contraction is off for this file,
// so both paths compute bit-identical results. No heap allocation in the kernels.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <kdl/segment.hpp>

#include "pathopt/error.hpp"
#include "pathopt/robot.hpp"

#if defined(__x86_64__) && defined(__linux__) && defined(__GNUC__)
#define PATHOPT_DISPATCH __attribute__((target_clones("default", "avx2")))
#define PATHOPT_INLINE __attribute__((always_inline)) inline
#else
#define PATHOPT_DISPATCH
#define PATHOPT_INLINE inline
#endif

namespace pathopt {

namespace {

constexpr int kBlock = 64;

//! Per-joint constants of the evaluator, copied out of Robot for the free kernels.
struct KernelParams {
    int n = 0, rot = 0;
    const double* fixed;  //!< 12 per joint (Robot::fixed_)
    const int* kind;      //!< per joint (Robot::kind_)
    const double* tip;    //!< 3
};

inline std::uint64_t bits(double x) {
    std::uint64_t u;
    std::memcpy(&u, &x, sizeof u);
    return u;
}
inline double from_bits(std::uint64_t u) {
    double x;
    std::memcpy(&x, &u, sizeof x);
    return x;
}

// sin/cos on |r| <= pi/4 with Cephes' minimax coefficients; reduction by k * pi/2 in three parts
// (Cody-Waite), k rounded with the 1.5 * 2^52 trick so that its low bits give the quadrant.
// The rounding error of the reduction is kept as r + rl (TwoSum) and fed to the polynomials as in
// fdlibm's __kernel_sin/__kernel_cos, and 1 - z/2 is compensated: under 1 ulp (|x| < 1e5, measured
// 8.8e-17 worst absolute); without both the error reached 1.55 ulp (1.7e-16, 2.2e-16 from std::sin).
PATHOPT_INLINE void sincos_block(const double* x, double* s, double* c, int n) {
    constexpr double kTwoOverPi = 0.63661977236758134308;
    constexpr double kMagic = 6755399441055744.0;  // 1.5 * 2^52
    constexpr double kP1 = 1.57079625129699707031e+00;
    constexpr double kP2 = 7.54978941586159635336e-08;
    constexpr double kP3 = 5.39030285815811905290e-15;
    constexpr double s0 = 1.58962301576546568060e-10, s1 = -2.50507477628578072866e-8,
                     s2 = 2.75573136213857245213e-6, s3 = -1.98412698295895385996e-4,
                     s4 = 8.33333333332211858878e-3, s5 = -1.66666666666666307295e-1;
    constexpr double c0 = -1.13585365213876817300e-11, c1 = 2.08757008419747316778e-9,
                     c2 = -2.75573141792967388112e-7, c3 = 2.48015872888517045348e-5,
                     c4 = -1.38888888888730564116e-3, c5 = 4.16666666666665929218e-2;
#pragma omp simd
    for (int i = 0; i < n; ++i) {
        const double xi = x[i];
        const double t = xi * kTwoOverPi + kMagic;
        const double k = t - kMagic;
        const std::uint64_t q = bits(t);
        const double a = xi - k * kP1;  // exact: kP1 has 24 significant bits
        const double b = k * kP2, e = k * kP3;
        const double r1 = a - b;
        const double v1 = a - r1, rl1 = (a - (r1 + v1)) + (v1 - b);
        const double r = r1 - e;
        const double v2 = r1 - r, rl2 = (r1 - (r + v2)) + (v2 - e);
        const double rl = rl1 + rl2;  // x - k pi/2 = r + rl
        const double z = r * r;
        const double ps = ((((s0 * z + s1) * z + s2) * z + s3) * z + s4) * z + s5;
        const double pc = ((((c0 * z + c1) * z + c2) * z + c3) * z + c4) * z + c5;
        // sin(r + rl) = sin r + rl cos r, cos(r + rl) = cos r - rl sin r, to first order in rl
        const double sp = r + (r * z * ps + rl * (1.0 - 0.5 * z));
        const double hz = 0.5 * z, w = 1.0 - hz;
        const double cp = w + (((1.0 - w) - hz) + (z * z * pc - r * rl));
        const std::uint64_t swap = std::uint64_t(0) - (q & 1u);
        const std::uint64_t sb = bits(sp), cb = bits(cp);
        std::uint64_t sin_b = (sb & ~swap) | (cb & swap);
        std::uint64_t cos_b = (cb & ~swap) | (sb & swap);
        sin_b ^= (q & 2u) << 62;
        cos_b ^= ((q + 1u) & 2u) << 62;
        s[i] = from_bits(sin_b);
        c[i] = from_bits(cos_b);
    }
}

struct Jac { double *zx, *zy, *zz, *ox, *oy, *oz; };

//! The state of a block: the rotation's columns X, Y, Z (component r of column c at C[c][r]) and
//! the position p. Columns are pointers so that a signed permutation relabels them.
struct State {
    double* C[3][3];
    double *px, *py, *pz;
};

// One joint whose fixed transform's rotation is a signed permutation (kSign) or the identity: the
// columns are already relabelled, column c is scaled by sg[c]; then p += R' t, Rz(q).
template <bool kSign, bool kJacobian>
PATHOPT_INLINE void pass_permuted(const State& S, const Jac& J, const double* sn, const double* cs, int m,
                                  const double* sg, const double* t) {
    double *X0 = S.C[0][0], *X1 = S.C[0][1], *X2 = S.C[0][2];
    double *Y0 = S.C[1][0], *Y1 = S.C[1][1], *Y2 = S.C[1][2];
    double *Z0 = S.C[2][0], *Z1 = S.C[2][1], *Z2 = S.C[2][2];
    const double sx = sg[0], sy = sg[1], sz = sg[2], tx = t[0], ty = t[1], tz = t[2];
#pragma omp simd
    for (int i = 0; i < m; ++i) {
        double x0 = X0[i], x1 = X1[i], x2 = X2[i];
        double y0 = Y0[i], y1 = Y1[i], y2 = Y2[i];
        double z0 = Z0[i], z1 = Z1[i], z2 = Z2[i];
        if constexpr (kSign) {
            x0 *= sx; x1 *= sx; x2 *= sx;
            y0 *= sy; y1 *= sy; y2 *= sy;
            z0 *= sz; z1 *= sz; z2 *= sz;
        }
        const double px = S.px[i] + (x0 * tx + y0 * ty + z0 * tz);
        const double py = S.py[i] + (x1 * tx + y1 * ty + z1 * tz);
        const double pz = S.pz[i] + (x2 * tx + y2 * ty + z2 * tz);
        if constexpr (kJacobian) {
            J.zx[i] = z0; J.zy[i] = z1; J.zz[i] = z2;
            J.ox[i] = px; J.oy[i] = py; J.oz[i] = pz;
        }
        const double c = cs[i], s = sn[i];
        X0[i] = c * x0 + s * y0; X1[i] = c * x1 + s * y1; X2[i] = c * x2 + s * y2;
        Y0[i] = c * y0 - s * x0; Y1[i] = c * y1 - s * x1; Y2[i] = c * y2 - s * x2;
        if constexpr (kSign) { Z0[i] = z0; Z1[i] = z1; Z2[i] = z2; }
        S.px[i] = px; S.py[i] = py; S.pz[i] = pz;
    }
}

// One joint with a general fixed transform: p += R g_p, R = R g_R, then Rz(q).
template <bool kJacobian>
PATHOPT_INLINE void pass_general(const State& S, const Jac& J, const double* sn, const double* cs, int m,
                                 const double* g) {
    double *X0 = S.C[0][0], *X1 = S.C[0][1], *X2 = S.C[0][2];
    double *Y0 = S.C[1][0], *Y1 = S.C[1][1], *Y2 = S.C[1][2];
    double *Z0 = S.C[2][0], *Z1 = S.C[2][1], *Z2 = S.C[2][2];
    const double g00 = g[0], g01 = g[1], g02 = g[2], g10 = g[3], g11 = g[4], g12 = g[5], g20 = g[6],
                 g21 = g[7], g22 = g[8], tx = g[9], ty = g[10], tz = g[11];
#pragma omp simd
    for (int i = 0; i < m; ++i) {
        const double x0 = X0[i], x1 = X1[i], x2 = X2[i];
        const double y0 = Y0[i], y1 = Y1[i], y2 = Y2[i];
        const double z0 = Z0[i], z1 = Z1[i], z2 = Z2[i];
        const double px = S.px[i] + (x0 * tx + y0 * ty + z0 * tz);
        const double py = S.py[i] + (x1 * tx + y1 * ty + z1 * tz);
        const double pz = S.pz[i] + (x2 * tx + y2 * ty + z2 * tz);
        const double a0 = x0 * g00 + y0 * g10 + z0 * g20, a1 = x1 * g00 + y1 * g10 + z1 * g20,
                     a2 = x2 * g00 + y2 * g10 + z2 * g20;
        const double b0 = x0 * g01 + y0 * g11 + z0 * g21, b1 = x1 * g01 + y1 * g11 + z1 * g21,
                     b2 = x2 * g01 + y2 * g11 + z2 * g21;
        const double e0 = x0 * g02 + y0 * g12 + z0 * g22, e1 = x1 * g02 + y1 * g12 + z1 * g22,
                     e2 = x2 * g02 + y2 * g12 + z2 * g22;
        if constexpr (kJacobian) {
            J.zx[i] = e0; J.zy[i] = e1; J.zz[i] = e2;
            J.ox[i] = px; J.oy[i] = py; J.oz[i] = pz;
        }
        const double c = cs[i], s = sn[i];
        X0[i] = c * a0 + s * b0; X1[i] = c * a1 + s * b1; X2[i] = c * a2 + s * b2;
        Y0[i] = c * b0 - s * a0; Y1[i] = c * b1 - s * a1; Y2[i] = c * b2 - s * a2;
        Z0[i] = e0; Z1[i] = e1; Z2[i] = e2;
        S.px[i] = px; S.py[i] = py; S.pz[i] = pz;
    }
}

// One block of m <= kBlock samples. Q points at the first sample's row (stride ldq).
// With J != nullptr also writes the position Jacobian rows (stride ldj, 3 * n entries each).
template <bool kJacobian>
PATHOPT_INLINE void fk_block(const KernelParams& k, const double* Q, long ldq, int m, double* P, double* J,
                             long ldj) {
    alignas(64) double R[9][kBlock];
    alignas(64) double p[3][kBlock];
    alignas(64) double ang[kBlock], sn[kBlock], cs[kBlock];
    alignas(64) double zx[kJacobian ? kMaxDof : 1][kBlock], zy[kJacobian ? kMaxDof : 1][kBlock],
        zz[kJacobian ? kMaxDof : 1][kBlock];
    alignas(64) double ox[kJacobian ? kMaxDof : 1][kBlock], oy[kJacobian ? kMaxDof : 1][kBlock],
        oz[kJacobian ? kMaxDof : 1][kBlock];

    State st{{{R[0], R[1], R[2]}, {R[3], R[4], R[5]}, {R[6], R[7], R[8]}}, p[0], p[1], p[2]};
    for (int j = 0; j < k.n; ++j) {
        if (j < k.rot) {
            for (int i = 0; i < m; ++i) ang[i] = Q[i * ldq + j];
            sincos_block(ang, sn, cs, m);
        } else {
            for (int i = 0; i < m; ++i) { sn[i] = 0.0; cs[i] = 1.0; }
        }
        const double* g = k.fixed + 12 * j;
        const int jj = kJacobian ? j : 0;  // without the Jacobian the arrays have one row
        Jac jac{zx[jj], zy[jj], zz[jj], ox[jj], oy[jj], oz[jj]};
        if (j == 0) {
            // The first joint acts on the identity: R = g_R Rz(q), p = g_p, in closed form.
            for (int i = 0; i < m; ++i) {
                const double c = cs[i], s = sn[i];
                for (int r = 0; r < 3; ++r) {
                    st.C[0][r][i] = c * g[3 * r] + s * g[3 * r + 1];
                    st.C[1][r][i] = c * g[3 * r + 1] - s * g[3 * r];
                    st.C[2][r][i] = g[3 * r + 2];
                    p[r][i] = g[9 + r];
                }
                if constexpr (kJacobian) {
                    jac.zx[i] = g[2]; jac.zy[i] = g[5]; jac.zz[i] = g[8];
                    jac.ox[i] = g[9]; jac.oy[i] = g[10]; jac.oz[i] = g[11];
                }
            }
            continue;
        }
        switch (k.kind[j]) {
            case 0: pass_permuted<false, kJacobian>(st, jac, sn, cs, m, g, g + 9); break;
            case 1: {
                // new column c = sign_c * old column perm_c (g: perm[3], sign[3], unused[3], t[3])
                double* old[3][3];
                std::memcpy(old, st.C, sizeof old);
                for (int c = 0; c < 3; ++c)
                    for (int r = 0; r < 3; ++r) st.C[c][r] = old[static_cast<int>(g[c])][r];
                pass_permuted<true, kJacobian>(st, jac, sn, cs, m, g + 3, g + 9);
                break;
            }
            default: pass_general<kJacobian>(st, jac, sn, cs, m, g); break;
        }
    }
    const double tx = k.tip[0], ty = k.tip[1], tz = k.tip[2];
    for (int i = 0; i < m; ++i) {
        for (int r = 0; r < 3; ++r)
            p[r][i] += st.C[0][r][i] * tx + st.C[1][r][i] * ty + st.C[2][r][i] * tz;
        P[3 * i + 0] = p[0][i]; P[3 * i + 1] = p[1][i]; P[3 * i + 2] = p[2][i];
    }
    if constexpr (kJacobian) {
        const int n = k.n;
        for (int j = 0; j < n; ++j) {
            // column j = z_j x (p - o_j)
            for (int i = 0; i < m; ++i) {
                const double dx = p[0][i] - ox[j][i], dy = p[1][i] - oy[j][i], dz = p[2][i] - oz[j][i];
                double* row = J + i * ldj;
                row[j] = zy[j][i] * dz - zz[j][i] * dy;
                row[n + j] = zz[j][i] * dx - zx[j][i] * dz;
                row[2 * n + j] = zx[j][i] * dy - zy[j][i] * dx;
            }
        }
    }
}

PATHOPT_DISPATCH
void fk_positions(const KernelParams& k, const double* Q, long ldq, long count, double* P) {
    for (long b = 0; b < count; b += kBlock) {
        const int m = static_cast<int>(std::min<long>(kBlock, count - b));
        fk_block<false>(k, Q + b * ldq, ldq, m, P + 3 * b, nullptr, 0);
    }
}

PATHOPT_DISPATCH
void fk_jacobians(const KernelParams& k, const double* Q, long ldq, long count, double* P, double* J,
                  long ldj) {
    for (long b = 0; b < count; b += kBlock) {
        const int m = static_cast<int>(std::min<long>(kBlock, count - b));
        fk_block<true>(k, Q + b * ldq, ldq, m, P + 3 * b, J + b * ldj, ldj);
    }
}

PATHOPT_DISPATCH
void sincos_dispatch(const double* x, double* s, double* c, int n) { sincos_block(x, s, c, n); }

}  // namespace

void detail::sincos_batch(const double* x, double* s, double* c, int n) { sincos_dispatch(x, s, c, n); }

void Robot::tcp_positions(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P) const {
    check_dof(Q.cols(), "tcp_positions");
    if (P.rows() != Q.rows())
        throw Error("tcp_positions: output has " + std::to_string(P.rows()) + " rows, input " +
                    std::to_string(Q.rows()));
    if (P.outerStride() != 3) throw Error("tcp_positions: output rows must be contiguous");
    const KernelParams k{dof(), rot_joints_, fixed_.data(), kind_.data(), tip_};
    fk_positions(k, Q.data(), Q.outerStride(), Q.rows(), P.data());
}

void Robot::position_jacobians(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P,
                               Eigen::Ref<RowMatrixXd> J) const {
    check_dof(Q.cols(), "position_jacobians");
    if (P.rows() != Q.rows() || J.rows() != Q.rows() || J.cols() != 3 * dof())
        throw Error("position_jacobians: outputs must be N x 3 and N x 3*dof");
    if (P.outerStride() != 3) throw Error("position_jacobians: output rows must be contiguous");
    const KernelParams k{dof(), rot_joints_, fixed_.data(), kind_.data(), tip_};
    fk_jacobians(k, Q.data(), Q.outerStride(), Q.rows(), P.data(), J.data(), J.outerStride());
}

}  // namespace pathopt

namespace pathopt {

namespace {

//! Entries within 1e-15 of 0 or +-1 snapped onto them: quarter turns computed in double (cos(pi/2)
//! is 6e-17) become exact, so that their transforms are recognised as signed permutations.
double snap(double v) {
    if (std::abs(v) < 1e-15) return 0.0;
    if (std::abs(std::abs(v) - 1.0) < 1e-15) return v > 0 ? 1.0 : -1.0;
    return v;
}

KDL::Rotation snapped(const KDL::Rotation& R) {
    KDL::Rotation out;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out(r, c) = snap(R(r, c));
    return out;
}

//! A rotation taking z onto the unit axis a: a signed permutation when a is +-x, +-y or +-z.
KDL::Rotation z_onto(KDL::Vector a) {
    a.Normalize();
    const double ax = snap(a.x()), ay = snap(a.y()), az = snap(a.z());
    using KDL::Vector;
    const Vector ex(1, 0, 0), ey(0, 1, 0), ez(0, 0, 1);
    if (ax == 0 && ay == 0) return az > 0 ? KDL::Rotation(ex, ey, ez) : KDL::Rotation(ex, -ey, -ez);
    if (ay == 0 && az == 0) return ax > 0 ? KDL::Rotation(ey, ez, ex) : KDL::Rotation(-ey, ez, -ex);
    if (ax == 0 && az == 0) return ay > 0 ? KDL::Rotation(ez, ex, ey) : KDL::Rotation(-ez, ex, -ey);
    Vector helper = std::abs(a.x()) < 0.9 ? ex : ey;
    Vector x = helper - KDL::dot(helper, a) * a;
    x.Normalize();
    return KDL::Rotation(x, a * x, a);
}

}  // namespace

void Robot::build_kernel() {
    fixed_.clear();
    kind_.clear();
    KDL::Frame T = KDL::Frame::Identity();  // fixed transform accumulated since the last joint
    int joint = 0;
    for (const KDL::Segment& seg : chain_.segments) {
        const KDL::Joint& jt = seg.getJoint();
        const std::string where = "robot '" + name_ + "', joint '" + jt.getName() + "'";
        switch (jt.getType()) {
            case KDL::Joint::Fixed:  // KDL's None
                T = T * seg.pose(0.0);
                continue;
            case KDL::Joint::RotAxis: case KDL::Joint::RotX: case KDL::Joint::RotY: case KDL::Joint::RotZ:
                break;
            default:
                throw Error(where + ": is a " + jt.getTypeName() +
                            " joint; only revolute (rotational) joints are supported");
        }
        const KDL::Vector o = jt.JointOrigin(), a = jt.JointAxis();
        // The evaluator assumes the segment's pose(q) = Trans(o) Rot(a, q) Trans(-o) pose(0):
        // a rotation about the joint's axis line, unit scale, no offset. Checked at one angle.
        const double probe = 0.7;
        const KDL::Frame expect = KDL::Frame(o) * KDL::Frame(KDL::Rotation::Rot2(a, probe)) * KDL::Frame(-o) * seg.pose(0.0);
        if (!KDL::Equal(seg.pose(probe), expect, 1e-12))
            throw Error(where + ": joints with a scale or an offset are not supported");
        const KDL::Rotation Ra = z_onto(a);
        const KDL::Frame G = T * KDL::Frame(o) * KDL::Frame(Ra);
        T = KDL::Frame(Ra.Inverse()) * KDL::Frame(-o) * seg.pose(0.0);

        const KDL::Rotation GR = snapped(G.M);
        double g[12];
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) g[3 * r + c] = GR(r, c);
        g[9] = G.p.x(); g[10] = G.p.y(); g[11] = G.p.z();
        int kind = 2;
        bool identity = true, permutation = true;
        int perm[3] = {0, 0, 0};
        double sign[3] = {1, 1, 1};
        for (int c = 0; c < 3; ++c) {
            int nonzero = 0;
            for (int r = 0; r < 3; ++r) {
                const double v = GR(r, c);
                if (v != (r == c ? 1.0 : 0.0)) identity = false;
                if (v != 0.0) {
                    ++nonzero;
                    perm[c] = r;
                    sign[c] = v;
                    if (v != 1.0 && v != -1.0) permutation = false;
                }
            }
            if (nonzero != 1) permutation = false;
        }
        if (identity) {
            kind = 0;
        } else if (permutation && joint > 0) {
            // new column c = sign_c * old column perm_c; the translation goes after the rotation:
            // p + R g_p = p + (R g_R)(g_R^T g_p)
            kind = 1;
            const KDL::Vector t = GR.Inverse() * G.p;
            for (int c = 0; c < 3; ++c) { g[c] = perm[c]; g[3 + c] = sign[c]; g[6 + c] = 0.0; }
            g[9] = t.x(); g[10] = t.y(); g[11] = t.z();
        }
        fixed_.insert(fixed_.end(), g, g + 12);
        kind_.push_back(kind);
        ++joint;
    }
    if (joint != dof())
        throw Error("robot '" + name_ + "': the chain has " + std::to_string(joint) + " joints but " +
                    std::to_string(dof()) + " are named");
    tip_[0] = T.p.x(); tip_[1] = T.p.y(); tip_[2] = T.p.z();
    // A trailing joint whose axis passes through the TCP cannot move it.
    rot_joints_ = dof();
    if (tip_[0] == 0.0 && tip_[1] == 0.0) rot_joints_ = dof() - 1;
}

}  // namespace pathopt
