// The fast TCP evaluator: positions and position Jacobians of a batch of configurations, for any
// serial chain of fixed transforms and revolute joints (DH tables and URDF chains alike).
//
// Robot::build_kernel reduces the KDL chain to TCP = G_1 Rz(q_1) G_2 Rz(q_2) ... G_n Rz(q_n) tip:
// each joint's axis is turned onto z by a rotation folded into the fixed transforms around it, and
// consecutive fixed segments (fixed joints, DH rows, the tool) are composed once at load. A G_j
// whose rotation is a signed permutation (quarter turns: every DH twist of 0/+-90/180 deg, every
// URDF rpy of quarter turns) costs a relabelling and sign flips; only a general one costs a 3x3
// product. Positions are carried from the tip inwards (a point, no rotation); the Jacobian adds the
// rotations from the base outwards.
//
// Samples are processed in blocks of kBlock, structure-of-arrays, so that the compiler vectorises
// every inner loop (sincos included). The kernels are compiled for baseline x86-64, AVX2 and
// AVX-512 (x86-64-v4) and chosen at run time by the CPU, never with -march=native; floating-point
// contraction is off for this file, so every set computes bit-identical results (test_fk checks
// it). No heap allocation in the kernels.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <kdl/segment.hpp>

#include "pathopt/error.hpp"
#include "pathopt/robot.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#define PATHOPT_X86_SETS 1
#define PATHOPT_INLINE __attribute__((always_inline)) inline
#else
#define PATHOPT_X86_SETS 0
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
// x[i * stride], i < n: the angles of one joint straight from the rows of Q.
PATHOPT_INLINE void sincos_block(const double* x, long stride, double* s, double* c, int n) {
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
        const double xi = x[i * stride];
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

// Positions run from the tip inwards: v_n = tip, v_{j-1} = G_j Rz(q_j) v_j, TCP = v_0, where v_j
// is the TCP seen from the frame after joint j. Only a point is carried, never a rotation: a
// quarter-turn G_j costs three additions (and exact sign flips), a general one a 3x3 product.
// (In the code joints count from 0: joint j of the comments is index j - 1.)

//! out = G_j Rz(q_j) in (without kRot: out = G_j in); in and out may be the same arrays.
//! kKind as Robot::kind_: 0 G_R = 1, out = g_p + w; 1 a signed permutation, out = G_R (t + w) with
//! t = G_R^T g_p; 2 general, out = g_p + G_R w; w = Rz(q_j) in.
template <int kKind, bool kRot>
PATHOPT_INLINE void back_pass(double* const in[3], double* const out[3], const double* sn, const double* cs,
                              int m, const double* g) {
    const double *X = in[0], *Y = in[1], *Z = in[2];
    double *O0 = out[0], *O1 = out[1], *O2 = out[2];
    if constexpr (kKind == 1) {  // component c lands in out[perm_c], times sign_c
        O0 = out[static_cast<int>(g[0])];
        O1 = out[static_cast<int>(g[1])];
        O2 = out[static_cast<int>(g[2])];
    }
    const double g00 = g[0], g01 = g[1], g02 = g[2], g10 = g[3], g11 = g[4], g12 = g[5], g20 = g[6],
                 g21 = g[7], g22 = g[8], tx = g[9], ty = g[10], tz = g[11];
#pragma omp simd
    for (int i = 0; i < m; ++i) {
        double w0 = X[i], w1 = Y[i];
        const double w2 = Z[i];
        if constexpr (kRot) {
            const double c = cs[i], s = sn[i];
            const double r0 = c * w0 - s * w1, r1 = s * w0 + c * w1;
            w0 = r0; w1 = r1;
        }
        if constexpr (kKind == 0) {
            O0[i] = tx + w0; O1[i] = ty + w1; O2[i] = tz + w2;
        } else if constexpr (kKind == 1) {
            const double a0 = g[3] * (tx + w0), a1 = g[4] * (ty + w1), a2 = g[5] * (tz + w2);
            O0[i] = a0; O1[i] = a1; O2[i] = a2;
        } else {
            const double a0 = tx + (g00 * w0 + g01 * w1 + g02 * w2);
            const double a1 = ty + (g10 * w0 + g11 * w1 + g12 * w2);
            const double a2 = tz + (g20 * w0 + g21 * w1 + g22 * w2);
            O0[i] = a0; O1[i] = a1; O2[i] = a2;
        }
    }
}

PATHOPT_INLINE void back_pass(int kind, bool rot, double* const in[3], double* const out[3], const double* sn,
                              const double* cs, int m, const double* g) {
    switch (kind + 3 * rot) {
        case 0: back_pass<0, false>(in, out, sn, cs, m, g); break;
        case 1: back_pass<1, false>(in, out, sn, cs, m, g); break;
        case 2: back_pass<2, false>(in, out, sn, cs, m, g); break;
        case 3: back_pass<0, true>(in, out, sn, cs, m, g); break;
        case 4: back_pass<1, true>(in, out, sn, cs, m, g); break;
        default: back_pass<2, true>(in, out, sn, cs, m, g); break;
    }
}

//! TCP positions of one block of m <= kBlock samples; with V, also v_1 .. v_n (v_{j+1} at V + 3 j kBlock:
//! rows x, y, z).
PATHOPT_INLINE void block_positions(const KernelParams& k, int m, const double* sn, const double* cs, double* P,
                                    double* V) {
    alignas(64) double v[3][kBlock];
    double* cur[3] = {v[0], v[1], v[2]};
    if (V) { cur[0] = V + 3 * (k.n - 1) * kBlock; cur[1] = cur[0] + kBlock; cur[2] = cur[1] + kBlock; }
    for (int i = 0; i < m; ++i) { cur[0][i] = k.tip[0]; cur[1][i] = k.tip[1]; cur[2][i] = k.tip[2]; }
    for (int j = k.n - 1; j > 0; --j) {
        double* next[3] = {cur[0], cur[1], cur[2]};
        if (V) { next[0] = V + 3 * (j - 1) * kBlock; next[1] = next[0] + kBlock; next[2] = next[1] + kBlock; }
        back_pass(k.kind[j], j < k.rot, cur, next, sn + j * m, cs + j * m, m, k.fixed + 12 * j);
        std::memcpy(cur, next, sizeof cur);
    }
    double* out[3] = {v[0], v[1], v[2]};
    back_pass(k.kind[0], 0 < k.rot, cur, out, sn, cs, m, k.fixed);
    for (int i = 0; i < m; ++i) { P[3 * i + 0] = v[0][i]; P[3 * i + 1] = v[1][i]; P[3 * i + 2] = v[2][i]; }
}

// The Jacobian: dTCP/dq_j = R_j (e_z x v_j) = v_j,x Y_j - v_j,y X_j, with X_j, Y_j the first two
// columns of the rotation of the frame after joint j, carried from the base outwards. The
// positions are those of block_positions, bit for bit.

//! The rotation's columns X, Y, Z of a block (component r of column c at C[c][r]); pointers, so
//! that a signed permutation relabels them.
struct Columns { double* C[3][3]; };

//! R = R G_R Rz(q_j), then Jacobian column j from v_j (V: rows x, y, z of kBlock) into the rows of J.
//! kKind as Robot::kind_; for 1 the columns are already relabelled and column c is scaled by sign_c.
template <int kKind>
PATHOPT_INLINE void fwd_pass(const Columns& S, const double* sn, const double* cs, int m, const double* g,
                             const double* V, double* J, long ldj, int n, int j) {
    double *X0 = S.C[0][0], *X1 = S.C[0][1], *X2 = S.C[0][2];
    double *Y0 = S.C[1][0], *Y1 = S.C[1][1], *Y2 = S.C[1][2];
    double *Z0 = S.C[2][0], *Z1 = S.C[2][1], *Z2 = S.C[2][2];
    const double sx = g[3], sy = g[4], sz = g[5];
    const double g00 = g[0], g01 = g[1], g02 = g[2], g10 = g[3], g11 = g[4], g12 = g[5], g20 = g[6],
                 g21 = g[7], g22 = g[8];
    const double *vx = V, *vy = V + kBlock;
#pragma omp simd
    for (int i = 0; i < m; ++i) {
        double a0 = X0[i], a1 = X1[i], a2 = X2[i];
        double b0 = Y0[i], b1 = Y1[i], b2 = Y2[i];
        double e0 = Z0[i], e1 = Z1[i], e2 = Z2[i];
        if constexpr (kKind == 1) {
            a0 *= sx; a1 *= sx; a2 *= sx;
            b0 *= sy; b1 *= sy; b2 *= sy;
            e0 *= sz; e1 *= sz; e2 *= sz;
        } else if constexpr (kKind == 2) {
            const double x0 = a0, x1 = a1, x2 = a2, y0 = b0, y1 = b1, y2 = b2, z0 = e0, z1 = e1, z2 = e2;
            a0 = x0 * g00 + y0 * g10 + z0 * g20; a1 = x1 * g00 + y1 * g10 + z1 * g20;
            a2 = x2 * g00 + y2 * g10 + z2 * g20;
            b0 = x0 * g01 + y0 * g11 + z0 * g21; b1 = x1 * g01 + y1 * g11 + z1 * g21;
            b2 = x2 * g01 + y2 * g11 + z2 * g21;
            e0 = x0 * g02 + y0 * g12 + z0 * g22; e1 = x1 * g02 + y1 * g12 + z1 * g22;
            e2 = x2 * g02 + y2 * g12 + z2 * g22;
        }
        const double c = cs[i], s = sn[i];
        const double x0 = c * a0 + s * b0, x1 = c * a1 + s * b1, x2 = c * a2 + s * b2;
        const double y0 = c * b0 - s * a0, y1 = c * b1 - s * a1, y2 = c * b2 - s * a2;
        X0[i] = x0; X1[i] = x1; X2[i] = x2;
        Y0[i] = y0; Y1[i] = y1; Y2[i] = y2;
        if constexpr (kKind != 0) { Z0[i] = e0; Z1[i] = e1; Z2[i] = e2; }
        const double ux = vx[i], uy = vy[i];
        double* row = J + i * ldj + j;
        row[0] = ux * y0 - uy * x0;
        row[n] = ux * y1 - uy * x1;
        row[2 * n] = ux * y2 - uy * x2;
    }
}

//! Positions and position Jacobians of one block of m <= kBlock samples (rows of J, stride ldj).
PATHOPT_INLINE void block_jacobians(const KernelParams& k, int m, const double* sn, const double* cs, double* P,
                                    double* J, long ldj) {
    alignas(64) double V[kMaxDof * 3 * kBlock];
    block_positions(k, m, sn, cs, P, V);
    alignas(64) double R[9][kBlock];
    Columns st{{{R[0], R[1], R[2]}, {R[3], R[4], R[5]}, {R[6], R[7], R[8]}}};
    const int n = k.n;
    // The rotation starts at the identity.
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
            for (int i = 0; i < m; ++i) st.C[c][r][i] = c == r ? 1.0 : 0.0;
    for (int j = 0; j < k.rot; ++j) {
        const double* g = k.fixed + 12 * j;
        const double* Vj = V + 3 * j * kBlock;
        switch (k.kind[j]) {
            case 0: fwd_pass<0>(st, sn + j * m, cs + j * m, m, g, Vj, J, ldj, n, j); break;
            case 1: {
                // new column c = sign_c * old column perm_c (g: perm[3], sign[3], unused[3], t[3])
                double* old[3][3];
                std::memcpy(old, st.C, sizeof old);
                for (int c = 0; c < 3; ++c)
                    for (int r = 0; r < 3; ++r) st.C[c][r] = old[static_cast<int>(g[c])][r];
                fwd_pass<1>(st, sn + j * m, cs + j * m, m, g, Vj, J, ldj, n, j);
                break;
            }
            default: fwd_pass<2>(st, sn + j * m, cs + j * m, m, g, Vj, J, ldj, n, j); break;
        }
    }
    // A trailing joint with the TCP on its axis does not move it: its column is zero.
    for (int j = k.rot; j < n; ++j)
        for (int i = 0; i < m; ++i)
            for (int a = 0; a < 3; ++a) J[i * ldj + a * n + j] = 0.0;
}

//! Cache lines of the next block (rows of Q, P and J), asked for a slice at a time while this block
//! is computed: a block's loads and stores come in bursts too short for the hardware prefetchers, and
//! a batch larger than the caches would otherwise wait for memory (a third longer at 100000 samples).
struct Prefetch {
    const char* q = nullptr;  //!< rows of Q (read)
    char *p = nullptr, *j = nullptr;  //!< rows of P and J (written)
    long nq = 0, np = 0, nj = 0;  //!< cache lines of each
    Prefetch(const KernelParams& k, const double* Q, long ldq, long count, long b, double* P, double* J, long ldj) {
        const long next = b + kBlock, rows = std::min<long>(kBlock, count - next);
        if (rows <= 0) return;
        q = reinterpret_cast<const char*>(Q + next * ldq);
        nq = ((rows - 1) * ldq + k.n) * 8 / 64 + 1;
        p = reinterpret_cast<char*>(P + 3 * next);
        np = rows * 3 * 8 / 64 + 1;
        if (J) {
            j = reinterpret_cast<char*>(J + next * ldj);
            nj = ((rows - 1) * ldj + 3 * k.n) * 8 / 64 + 1;
        }
    }
    PATHOPT_INLINE void slice(int part, int parts) const {
        for (long l = nq * part / parts; l < nq * (part + 1) / parts; ++l) __builtin_prefetch(q + 64 * l, 0, 3);
        for (long l = np * part / parts; l < np * (part + 1) / parts; ++l) __builtin_prefetch(p + 64 * l, 1, 3);
        for (long l = nj * part / parts; l < nj * (part + 1) / parts; ++l) __builtin_prefetch(j + 64 * l, 1, 3);
    }
};

//! sin and cos of the rotating joints of m samples (rows of Q, stride ldq): index j at [j * m, (j + 1) * m).
PATHOPT_INLINE void block_sincos(const KernelParams& k, const double* Q, long ldq, int m, double* sn, double* cs,
                                 const Prefetch& pf) {
    for (int j = 0; j < k.rot; ++j) {
        pf.slice(j, k.rot);
        sincos_block(Q + j, ldq, sn + j * m, cs + j * m, m);
    }
}

PATHOPT_INLINE void fk_positions(const KernelParams& k, const double* Q, long ldq, long count, double* P) {
    alignas(64) double sn[kMaxDof * kBlock], cs[kMaxDof * kBlock];
    for (long b = 0; b < count; b += kBlock) {
        const int m = static_cast<int>(std::min<long>(kBlock, count - b));
        block_sincos(k, Q + b * ldq, ldq, m, sn, cs, Prefetch(k, Q, ldq, count, b, P, nullptr, 0));
        block_positions(k, m, sn, cs, P + 3 * b, nullptr);
    }
}

PATHOPT_INLINE void fk_jacobians(const KernelParams& k, const double* Q, long ldq, long count, double* P,
                                 double* J, long ldj) {
    alignas(64) double sn[kMaxDof * kBlock], cs[kMaxDof * kBlock];
    for (long b = 0; b < count; b += kBlock) {
        const int m = static_cast<int>(std::min<long>(kBlock, count - b));
        block_sincos(k, Q + b * ldq, ldq, m, sn, cs, Prefetch(k, Q, ldq, count, b, P, J, ldj));
        block_jacobians(k, m, sn, cs, P + 3 * b, J + b * ldj, ldj);
    }
}

// The kernels compiled once per instruction set, chosen at run time by the CPU (or by
// detail::use_fk_kernels). Contraction is off for this file and nothing is reassociated, so every
// set computes the same bits; test_fk checks it on the sets the CPU has.
struct Kernels {
    const char* name;
    void (*positions)(const KernelParams&, const double*, long, long, double*);
    void (*jacobians)(const KernelParams&, const double*, long, long, double*, double*, long);
    void (*sincos)(const double*, double*, double*, int);
};

#define PATHOPT_KERNELS(set, attr)                                                                          \
    attr void positions_##set(const KernelParams& k, const double* Q, long ldq, long count, double* P) {   \
        fk_positions(k, Q, ldq, count, P);                                                                  \
    }                                                                                                       \
    attr void jacobians_##set(const KernelParams& k, const double* Q, long ldq, long count, double* P,     \
                              double* J, long ldj) {                                                        \
        fk_jacobians(k, Q, ldq, count, P, J, ldj);                                                          \
    }                                                                                                       \
    attr void sincos_##set(const double* x, double* s, double* c, int n) { sincos_block(x, 1, s, c, n); }  \
    constexpr Kernels k_##set{#set, positions_##set, jacobians_##set, sincos_##set};

PATHOPT_KERNELS(baseline, )
#if PATHOPT_X86_SETS
PATHOPT_KERNELS(avx2, __attribute__((target("avx2"))))
PATHOPT_KERNELS(avx512, __attribute__((target("arch=x86-64-v4"))))
#endif
#undef PATHOPT_KERNELS

//! The sets this CPU runs, baseline first, the widest last.
std::vector<const Kernels*> available_kernels() {
    std::vector<const Kernels*> out{&k_baseline};
#if PATHOPT_X86_SETS
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2")) out.push_back(&k_avx2);
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512vl"))
        out.push_back(&k_avx512);  // x86-64-v4
#endif
    return out;
}

const std::vector<const Kernels*>& kernel_sets() {
    static const std::vector<const Kernels*> sets = available_kernels();
    return sets;
}

std::atomic<const Kernels*> g_chosen{nullptr};  //!< nullptr: the widest set of this CPU

const Kernels& kernels() {
    const Kernels* k = g_chosen.load(std::memory_order_relaxed);
    return k ? *k : *kernel_sets().back();
}

}  // namespace

void detail::sincos_batch(const double* x, double* s, double* c, int n) { kernels().sincos(x, s, c, n); }

std::vector<std::string> detail::fk_kernel_sets() {
    std::vector<std::string> out;
    for (const Kernels* k : kernel_sets()) out.emplace_back(k->name);
    return out;
}

std::string detail::fk_kernel_set() { return kernels().name; }

void detail::use_fk_kernels(const std::string& name) {
    if (name.empty()) {
        g_chosen.store(nullptr);
        return;
    }
    for (const Kernels* k : kernel_sets())
        if (name == k->name) {
            g_chosen.store(k);
            return;
        }
    std::string known;
    for (const std::string& n : fk_kernel_sets()) known += (known.empty() ? "" : ", ") + n;
    throw Error("use_fk_kernels: no kernel set '" + name + "' on this CPU (it runs " + known + ")");
}

void Robot::tcp_positions(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P) const {
    check_dof(Q.cols(), "tcp_positions");
    if (P.rows() != Q.rows())
        throw Error("tcp_positions: output has " + std::to_string(P.rows()) + " rows, input " +
                    std::to_string(Q.rows()));
    if (P.outerStride() != 3) throw Error("tcp_positions: output rows must be contiguous");
    const KernelParams k{dof(), rot_joints_, fixed_.data(), kind_.data(), tip_};
    kernels().positions(k, Q.data(), Q.outerStride(), Q.rows(), P.data());
}

void Robot::position_jacobians(const Eigen::Ref<const RowMatrixXd>& Q, Eigen::Ref<RowMatrixX3d> P,
                               Eigen::Ref<RowMatrixXd> J) const {
    check_dof(Q.cols(), "position_jacobians");
    if (P.rows() != Q.rows() || J.rows() != Q.rows() || J.cols() != 3 * dof())
        throw Error("position_jacobians: outputs must be N x 3 and N x 3*dof");
    if (P.outerStride() != 3) throw Error("position_jacobians: output rows must be contiguous");
    const KernelParams k{dof(), rot_joints_, fixed_.data(), kind_.data(), tip_};
    kernels().jacobians(k, Q.data(), Q.outerStride(), Q.rows(), P.data(), J.data(), J.outerStride());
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
