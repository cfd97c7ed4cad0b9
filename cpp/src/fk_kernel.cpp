// The fast TCP evaluator: positions and position Jacobians of a batch of configurations.
//
// Samples are processed in blocks of kBlock, structure-of-arrays, so that the compiler vectorises
// every inner loop (sincos included). The kernels are compiled twice, for baseline x86-64 and for
// AVX2, and chosen at load time (target_clones); floating-point contraction is off for this file,
// so both paths compute bit-identical results. No heap allocation: scratch lives on the stack.
#include <algorithm>
#include <cstdint>
#include <cstring>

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
    const double *pre_a, *pre_ca, *pre_sa, *theta, *d, *post_a, *post_ca, *post_sa;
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

struct State { double *X0, *X1, *X2, *Y0, *Y1, *Y2, *Z0, *Z1, *Z2, *px, *py, *pz; };
struct Jac { double *zx, *zy, *zz, *ox, *oy, *oz; };

// One fused pass over a block for joint j: Tx(pa) Rx(pre) Rz(q + theta) Tz(d) Tx(qa) Rx(post).
// The rotations about x are compiled in only where the joint has them: 0 none, 1 a quarter turn
// (cos = 0, sin = +-1: a swap), 2 general.
template <int kPre, int kPost, bool kJacobian>
PATHOPT_INLINE void joint_pass(const State& S, const Jac& J, const double* sn, const double* cs, int m,
                               double pa, double pca, double psa, double d, double qa, double qca, double qsa) {
#pragma omp simd
    for (int i = 0; i < m; ++i) {
        double x0 = S.X0[i], x1 = S.X1[i], x2 = S.X2[i];
        double y0 = S.Y0[i], y1 = S.Y1[i], y2 = S.Y2[i];
        double z0 = S.Z0[i], z1 = S.Z1[i], z2 = S.Z2[i];
        double px = S.px[i] + pa * x0, py = S.py[i] + pa * x1, pz = S.pz[i] + pa * x2;
        if constexpr (kPre == 2) {
            const double t0 = pca * y0 + psa * z0, t1 = pca * y1 + psa * z1, t2 = pca * y2 + psa * z2;
            z0 = pca * z0 - psa * y0; z1 = pca * z1 - psa * y1; z2 = pca * z2 - psa * y2;
            y0 = t0; y1 = t1; y2 = t2;
        } else if constexpr (kPre == 1) {
            const double t0 = psa * z0, t1 = psa * z1, t2 = psa * z2;
            z0 = -psa * y0; z1 = -psa * y1; z2 = -psa * y2;
            y0 = t0; y1 = t1; y2 = t2;
        }
        if constexpr (kJacobian) {
            J.zx[i] = z0; J.zy[i] = z1; J.zz[i] = z2;
            J.ox[i] = px; J.oy[i] = py; J.oz[i] = pz;
        }
        const double c = cs[i], s = sn[i];
        const double u0 = c * x0 + s * y0, u1 = c * x1 + s * y1, u2 = c * x2 + s * y2;
        y0 = c * y0 - s * x0; y1 = c * y1 - s * x1; y2 = c * y2 - s * x2;
        x0 = u0; x1 = u1; x2 = u2;
        px += d * z0 + qa * x0; py += d * z1 + qa * x1; pz += d * z2 + qa * x2;
        if constexpr (kPost == 2) {
            const double t0 = qca * y0 + qsa * z0, t1 = qca * y1 + qsa * z1, t2 = qca * y2 + qsa * z2;
            z0 = qca * z0 - qsa * y0; z1 = qca * z1 - qsa * y1; z2 = qca * z2 - qsa * y2;
            y0 = t0; y1 = t1; y2 = t2;
        } else if constexpr (kPost == 1) {
            const double t0 = qsa * z0, t1 = qsa * z1, t2 = qsa * z2;
            z0 = -qsa * y0; z1 = -qsa * y1; z2 = -qsa * y2;
            y0 = t0; y1 = t1; y2 = t2;
        }
        S.X0[i] = x0; S.X1[i] = x1; S.X2[i] = x2;
        S.Y0[i] = y0; S.Y1[i] = y1; S.Y2[i] = y2;
        S.Z0[i] = z0; S.Z1[i] = z1; S.Z2[i] = z2;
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

    double* X0 = R[0]; double* X1 = R[1]; double* X2 = R[2];
    double* Y0 = R[3]; double* Y1 = R[4]; double* Y2 = R[5];
    double* Z0 = R[6]; double* Z1 = R[7]; double* Z2 = R[8];

    for (int j = 0; j < k.n; ++j) {
        const bool rotates = j < k.rot;
        if (rotates) {
            const double th = k.theta[j];
            for (int i = 0; i < m; ++i) ang[i] = Q[i * ldq + j] + th;
            sincos_block(ang, sn, cs, m);
        } else {
            for (int i = 0; i < m; ++i) { sn[i] = 0.0; cs[i] = 1.0; }
        }
        const double pa = k.pre_a[j], pca = k.pre_ca[j], psa = k.pre_sa[j], d = k.d[j];
        const double qa = rotates ? k.post_a[j] : 0.0, qca = rotates ? k.post_ca[j] : 1.0,
                     qsa = rotates ? k.post_sa[j] : 0.0;
        auto kind = [](double ca, double sa) { return sa == 0.0 && ca == 1.0 ? 0 : (ca == 0.0 ? 1 : 2); };
        State st{X0, X1, X2, Y0, Y1, Y2, Z0, Z1, Z2, p[0], p[1], p[2]};
        const int jj = kJacobian ? j : 0;  // without the Jacobian the arrays have one row
        Jac jac{zx[jj], zy[jj], zz[jj], ox[jj], oy[jj], oz[jj]};
        if (j == 0) {
            // The first joint acts on the identity: its frame in closed form, no pass over the state.
            for (int i = 0; i < m; ++i) {
                const double c = cs[i], s = sn[i];
                const double x0 = c, x1 = s * pca, x2 = s * psa;      // Rz applied to the pre-rotated axes
                const double y0 = -s, y1 = c * pca, y2 = c * psa;
                const double z0 = 0.0, z1 = -psa, z2 = pca;
                if constexpr (kJacobian) {
                    jac.zx[i] = z0; jac.zy[i] = z1; jac.zz[i] = z2;
                    jac.ox[i] = pa; jac.oy[i] = 0.0; jac.oz[i] = 0.0;
                }
                p[0][i] = pa + qa * x0;
                p[1][i] = d * z1 + qa * x1;
                p[2][i] = d * z2 + qa * x2;
                X0[i] = x0; X1[i] = x1; X2[i] = x2;
                Y0[i] = qca * y0 + qsa * z0; Y1[i] = qca * y1 + qsa * z1; Y2[i] = qca * y2 + qsa * z2;
                Z0[i] = qca * z0 - qsa * y0; Z1[i] = qca * z1 - qsa * y1; Z2[i] = qca * z2 - qsa * y2;
            }
            continue;
        }
#define PATHOPT_PASS(A, B) joint_pass<A, B, kJacobian>(st, jac, sn, cs, m, pa, pca, psa, d, qa, qca, qsa)
        switch (3 * kind(pca, psa) + kind(qca, qsa)) {
            case 0: PATHOPT_PASS(0, 0); break;
            case 1: PATHOPT_PASS(0, 1); break;
            case 2: PATHOPT_PASS(0, 2); break;
            case 3: PATHOPT_PASS(1, 0); break;
            case 4: PATHOPT_PASS(1, 1); break;
            case 5: PATHOPT_PASS(1, 2); break;
            case 6: PATHOPT_PASS(2, 0); break;
            case 7: PATHOPT_PASS(2, 1); break;
            default: PATHOPT_PASS(2, 2); break;
        }
#undef PATHOPT_PASS
    }
    for (int i = 0; i < m; ++i) {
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
    const KernelParams k{dof(), rot_joints_, pre_a_.data(), pre_ca_.data(), pre_sa_.data(), theta_.data(),
                         d_.data(), post_a_.data(), post_ca_.data(), post_sa_.data()};
    fk_positions(k, Q.data(), Q.outerStride(), Q.rows(), P.data());
}

void Robot::position_jacobians(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P,
                               Eigen::Ref<RowMatrixXd> J) const {
    check_dof(Q.cols(), "position_jacobians");
    if (P.rows() != Q.rows() || J.rows() != Q.rows() || J.cols() != 3 * dof())
        throw Error("position_jacobians: outputs must be N x 3 and N x 3*dof");
    if (P.outerStride() != 3) throw Error("position_jacobians: output rows must be contiguous");
    const KernelParams k{dof(), rot_joints_, pre_a_.data(), pre_ca_.data(), pre_sa_.data(), theta_.data(),
                         d_.data(), post_a_.data(), post_ca_.data(), post_sa_.data()};
    fk_jacobians(k, Q.data(), Q.outerStride(), Q.rows(), P.data(), J.data(), J.outerStride());
}

}  // namespace pathopt
