#include "pathopt/problem.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "pathopt/error.hpp"
#include "thread_pool.hpp"

namespace pathopt {

PathShape parse_path_shape(const std::string& name) {
    if (name == "per_segment") return PathShape::PerSegment;
    if (name == "global") return PathShape::Global;
    throw Error("unknown path shape '" + name + "' (expected per_segment or global)", "shape");
}

std::string to_string(PathShape shape) { return shape == PathShape::PerSegment ? "per_segment" : "global"; }

ProblemOptions recommended_problem_options() {
    ProblemOptions o;
    o.w_limits = 1e4;
    o.limit_margin = 0.02 * kRadPerDeg;
    o.w_time = 1e3;
    o.time_margin = 0.002;
    return o;
}

namespace {
// Second derivative of the cubic Hermite basis (h00, h10, h01, h11) at t = i / D, i = 0..D.
void second_derivative_basis(int D, Eigen::VectorXd& b00, Eigen::VectorXd& b10, Eigen::VectorXd& b01,
                             Eigen::VectorXd& b11) {
    b00.resize(D + 1); b10.resize(D + 1); b01.resize(D + 1); b11.resize(D + 1);
    for (int i = 0; i <= D; ++i) {
        const double t = static_cast<double>(i) / D;
        b00[i] = 12 * t - 6; b10[i] = 6 * t - 4; b01[i] = 6 - 12 * t; b11[i] = 6 * t - 2;
    }
}

// Stations in one spline piece, and pieces per problem.
int piece_stations(const ProblemOptions& o, int segments) {
    return o.shape == PathShape::PerSegment ? o.nodes + 2 : segments * (o.nodes + 1) + 1;
}
int piece_count(const ProblemOptions& o, int segments) { return o.shape == PathShape::PerSegment ? segments : 1; }
}  // namespace

Problem::Problem(const Robot& robot, const Eigen::Ref<const RowMatrixXd>& targets, ProblemOptions options)
    : robot_(robot), targets_(targets), options_(options) {
    if (targets_.rows() < 2) throw Error("a path needs at least two targets, got " + std::to_string(targets_.rows()));
    if (targets_.cols() != robot_.dof())
        throw Error("targets have " + std::to_string(targets_.cols()) + " joints, robot '" + robot_.name() +
                    "' has " + std::to_string(robot_.dof()));
    if (!targets_.allFinite()) throw Error("targets must be finite");
    if (options_.nodes < 1) throw Error("nodes must be at least 1, got " + std::to_string(options_.nodes), "nodes");
    if (options_.density < 1) throw Error("density must be at least 1, got " + std::to_string(options_.density), "density");
    const std::pair<double, const char*> weights[] = {{options_.creg, "creg"}, {options_.w_travel, "w_travel"},
                                                      {options_.w_smooth, "w_smooth"}, {options_.w_limits, "w_limits"},
                                                      {options_.limit_margin, "limit_margin"}, {options_.w_time, "w_time"},
                                                      {options_.time_margin, "time_margin"}};
    for (const auto& [w, name] : weights)
        if (!(std::isfinite(w) && w >= 0.0)) throw Error(std::string(name) + " must be finite and >= 0", name);
    const int S = num_segments();
    const double stations = static_cast<double>(piece_stations(options_, S));
    const double samples = (stations - 1.0) * options_.density + 1.0;
    // scratch per workspace: Q, gQ, J (3 n), P per sample
    const double bytes = samples * (5.0 * robot_.dof() + 6.0) * sizeof(double);
    if (bytes > 4e9)
        throw Error("problem too large: " + std::to_string(static_cast<long long>(samples)) +
                    " samples per spline piece would need " + std::to_string(static_cast<long long>(bytes / 1e9)) +
                    " GB of scratch (nodes x density too large)",
                    "nodes,density");
    if (has_time_term()) {  // the timing law's two factors per time sample, every segment
        const double law_bytes = 2.0 * S * ((options_.nodes + 1.0) * options_.time_density + 1.0) * sizeof(double);
        if (law_bytes > 4e9)
            throw Error("problem too large: the time term's law would need " +
                        std::to_string(static_cast<long long>(law_bytes / 1e9)) +
                        " GB (segments x nodes x time_density too large)", "nodes,time_density");
    }

    const int D = options_.density;
    h00_.resize(D + 1); h10_.resize(D + 1); h01_.resize(D + 1); h11_.resize(D + 1);
    for (int i = 0; i <= D; ++i) {
        const double t = static_cast<double>(i) / D, t2 = t * t, t3 = t2 * t;
        h00_[i] = 2 * t3 - 3 * t2 + 1; h10_[i] = t3 - 2 * t2 + t;
        h01_[i] = -2 * t3 + 3 * t2;    h11_[i] = t3 - t2;
    }
    second_derivative_basis(D, d00_, d10_, d01_, d11_);
    const int M = static_cast<int>(stations);
    fixed_.assign(static_cast<size_t>(S), 0);
    for (Eigen::Index i = 0; i < options_.fixed_segments.size(); ++i) {
        const int s = options_.fixed_segments[i];
        if (s < 0 || s >= S)
            throw Error("fixed segment " + std::to_string(s) + " is not a segment (0.." + std::to_string(S - 1) + ")",
                        "fixed_segments");
        if (fixed_[static_cast<size_t>(s)])
            throw Error("fixed segment " + std::to_string(s) + " is given twice", "fixed_segments");
        fixed_[static_cast<size_t>(s)] = 1;
    }
    if (options_.fixed_segments.size() > 0 && options_.shape != PathShape::PerSegment)
        throw Error("fixed segments (a program's own motion kept) need the per_segment shape: the global spline "
                    "reshapes every segment", "shape");
    if (has_time_term()) init_time_term();
    if (options_.collision && (options_.collision->robot().dof() != robot_.dof() ||
                               options_.collision->robot().chain().getNrOfSegments() != robot_.chain().getNrOfSegments()))
        throw Error("collision: the collision model was built for another robot or tool", "collision");
    if (options_.clearance.density < 1) throw Error("clearance density must be at least 1", "clearance");
    thomas_inv_.resize(M);
    thomas_inv_[0] = 0.5;
    for (int i = 1; i < M; ++i) thomas_inv_[i] = 1.0 / ((i == M - 1 ? 2.0 : 4.0) - thomas_inv_[i - 1]);
}

void Problem::init_time_term() {
    const int S = num_segments(), z = options_.nodes, Dt = options_.time_density;
    const Eigen::VectorXd& T = options_.segment_times;
    if (T.size() != S)
        throw Error("segment_times: " + std::to_string(T.size()) + " durations for " + std::to_string(S) + " segments",
                    "segment_times");
    for (int s = 0; s < S; ++s)
        if (!(std::isfinite(T[s]) && T[s] > 0.0))
            throw Error("segment_times: segment " + std::to_string(s + 1) + " must take a finite time > 0 s, got " +
                        std::to_string(T[s]), "segment_times");
    if (!(options_.time_margin < 1.0)) throw Error("time_margin must be < 1", "time_margin");
    if (Dt < 1 || Dt > 100000)
        throw Error("time_density must be in 1..100000, got " + std::to_string(Dt), "time_density");
    limits_ = axis_limits(robot_, options_.vel_scale, options_.acc_scale);
    const int n = dof();
    inv_v_.resize(S, n);
    inv_a_.resize(S, n);
    for (const auto* m : {&options_.segment_vel_scale, &options_.segment_acc_scale}) {
        if (m->size() == 0) continue;
        if (m->rows() != S || m->cols() != n)
            throw Error("segment_vel_scale/segment_acc_scale: " + std::to_string(m->rows()) + " x " +
                            std::to_string(m->cols()) + " for " + std::to_string(S) + " segments of " +
                            std::to_string(n) + " joints", "segment_vel_scale");
        for (Eigen::Index i = 0; i < m->size(); ++i)
            if (!((*m)(i / n, i % n) > 0.0 && (*m)(i / n, i % n) <= 1.0))
                throw Error("segment_vel_scale/segment_acc_scale: every factor must be in (0, 1]", "segment_vel_scale");
    }
    for (int s = 0; s < S; ++s)
        for (int j = 0; j < n; ++j) {
            const double fv = options_.segment_vel_scale.size() ? options_.segment_vel_scale(s, j) : 1.0;
            const double fa = options_.segment_acc_scale.size() ? options_.segment_acc_scale(s, j) : 1.0;
            inv_v_(s, j) = 1.0 / (limits_.velocity[j] * fv);
            inv_a_(s, j) = 1.0 / (limits_.acceleration[j] * fa);
        }
    inv_tcp_ = Eigen::VectorXd::Zero(S);
    if (options_.segment_tcp_speed.size()) {
        if (options_.segment_tcp_speed.size() != S)
            throw Error("segment_tcp_speed: " + std::to_string(options_.segment_tcp_speed.size()) + " caps for " +
                        std::to_string(S) + " segments", "segment_tcp_speed");
        for (int s = 0; s < S; ++s) {
            const double v = options_.segment_tcp_speed[s];
            if (!(v > 0.0)) throw Error("segment_tcp_speed: every cap must be > 0 m/s (inf: none)", "segment_tcp_speed");
            inv_tcp_[s] = std::isfinite(v) ? 1.0 / v : 0.0;
        }
    }
    // Hermite basis of p' and p'' at t = i / Dt.
    for (Eigen::VectorXd* b : {&e00_, &e10_, &e01_, &e11_}) b->resize(Dt + 1);
    for (int i = 0; i <= Dt; ++i) {
        const double t = static_cast<double>(i) / Dt, t2 = t * t;
        e00_[i] = 6 * t2 - 6 * t; e10_[i] = 3 * t2 - 4 * t + 1;
        e01_[i] = 6 * t - 6 * t2; e11_[i] = 3 * t2 - 2 * t;
    }
    second_derivative_basis(Dt, f00_, f10_, f01_, f11_);
    // The law's factors per sample (segment-major, `per` each): q' = A p', q'' = A^2 p'' + C p' with
    // A = dsigma/dt, C = d2sigma/dt2, sigma the path parameter in station intervals (nodes + 1 per segment).
    const long per = static_cast<long>(z + 1) * Dt + 1;
    const double Sigma = z + 1.0;
    law_a_.resize(S * per); law_c_.resize(S * per);
    law_time_.resize(S);
    auto set = [&](int s, long i, double a, double c) { law_a_[s * per + i] = a; law_c_[s * per + i] = c; };
    auto ramp_of = [&](int s) {
        const AxisLimits seg{inv_v_.row(s).transpose().cwiseInverse(), inv_a_.row(s).transpose().cwiseInverse()};
        const MoveJProfile mj = movej_profile((targets_.row(s + 1) - targets_.row(s)).transpose(), seg);
        return mj.bottleneck >= 0 ? std::min(mj.ramp, 0.5 * T[s]) : 0.5 * T[s];
    };
    if (options_.shape == PathShape::PerSegment) {
        // Each segment at rest at both targets: a trapezoid with MoveJ's ramp time.
        for (int s = 0; s < S; ++s) {
            const TrapezoidLaw law(std::min(0.5, ramp_of(s) / T[s]));
            for (long i = 0; i < per; ++i) {
                const double tau = law.inverse(static_cast<double>(i) / (per - 1));
                set(s, i, Sigma * law.rate(tau) / T[s], Sigma * law.curvature(tau) / (T[s] * T[s]));
            }
            law_time_[s] = T[s];
        }
        return;
    }
    // Global: one law flying through the targets, at rest at the first and the last. Its speed dsigma/dt is
    // piecewise linear in t: 0 at the start, each segment's mean speed Sigma / T_s at the middle of its time,
    // 0 at the end (with MoveJ's ramps of the first and last segments when they are shorter), scaled so
    // that it ends at the last target.
    std::vector<double> kt{0.0}, kw{0.0};
    double t0 = 0.0;
    for (int s = 0; s < S; ++s) {
        if (s == 0 && ramp_of(0) < 0.5 * T[0]) { kt.push_back(ramp_of(0)); kw.push_back(Sigma / T[0]); }
        kt.push_back(t0 + 0.5 * T[s]); kw.push_back(Sigma / T[s]);
        if (s == S - 1 && ramp_of(s) < 0.5 * T[s]) { kt.push_back(t0 + T[s] - ramp_of(s)); kw.push_back(Sigma / T[s]); }
        t0 += T[s];
    }
    kt.push_back(t0); kw.push_back(0.0);
    const std::size_t K = kt.size();
    std::vector<double> ks(K, 0.0);  // sigma at the knots
    for (std::size_t m = 1; m < K; ++m) ks[m] = ks[m - 1] + 0.5 * (kw[m - 1] + kw[m]) * (kt[m] - kt[m - 1]);
    const double scale = S * Sigma / ks[K - 1];
    for (std::size_t m = 0; m < K; ++m) { kw[m] *= scale; ks[m] *= scale; }
    // t at sigma: the knot interval by bisection, then the quadratic sigma(t) inverted.
    auto time_at = [&](double sigma, std::size_t* interval) {
        std::size_t m = std::upper_bound(ks.begin(), ks.end(), sigma) - ks.begin();
        m = std::min(std::max<std::size_t>(m, 1), K - 1) - 1;  // sigma in [ks[m], ks[m+1]]
        *interval = m;
        const double h = kt[m + 1] - kt[m], slope = (kw[m + 1] - kw[m]) / h, ds = sigma - ks[m];
        if (ds <= 0.0) return kt[m];
        if (std::abs(slope) < 1e-300) return kt[m] + (kw[m] > 0 ? ds / kw[m] : 0.0);
        const double disc = std::max(0.0, kw[m] * kw[m] + 2.0 * slope * ds);
        return kt[m] + 2.0 * ds / (kw[m] + std::sqrt(disc));  // the root of w0 dt + slope dt^2 / 2 = ds
    };
    for (int s = 0; s < S; ++s) {
        std::size_t m = 0;
        law_time_[s] = time_at((s + 1) * Sigma, &m) - time_at(s * Sigma, &m);
        for (long i = 0; i < per; ++i) {
            const double sigma = s * Sigma + Sigma * static_cast<double>(i) / (per - 1);
            const double t = time_at(sigma, &m);
            const double slope = (kw[m + 1] - kw[m]) / (kt[m + 1] - kt[m]);
            set(s, i, kw[m] + slope * (t - kt[m]), slope);
        }
    }
}

Problem::~Problem() = default;

long Problem::samples_per_evaluation() const {
    const int S = num_segments();
    return static_cast<long>(piece_count(options_, S)) * ((piece_stations(options_, S) - 1L) * options_.density + 1L);
}

Eigen::VectorXd Problem::initial_nodes() const {
    const int z = options_.nodes, n = dof();
    Eigen::VectorXd x(num_variables());
    for (int s = 0; s < num_segments(); ++s)
        for (int k = 0; k < z; ++k) {
            const double f = static_cast<double>(k + 1) / (z + 1);
            for (int j = 0; j < n; ++j)
                x[(s * z + k) * n + j] = targets_(s, j) + f * (targets_(s + 1, j) - targets_(s, j));
        }
    return x;
}

int Problem::num_free_segments() const {
    int n = 0;
    for (char f : fixed_) n += f ? 0 : 1;
    return n;
}

// A fixed segment's box is its initial nodes (the straight line); the others' the joint limits.
static Eigen::VectorXd node_box(const Problem& p, const Eigen::VectorXd& limit) {
    Eigen::VectorXd out = limit.replicate(p.num_segments() * p.options().nodes, 1);
    const int nv = p.variables_per_segment();
    if (p.num_free_segments() == p.num_segments()) return out;
    const Eigen::VectorXd x0 = p.initial_nodes();
    for (int s = 0; s < p.num_segments(); ++s)
        if (p.is_fixed(s)) out.segment(static_cast<Eigen::Index>(s) * nv, nv) = x0.segment(static_cast<Eigen::Index>(s) * nv, nv);
    return out;
}

Eigen::VectorXd Problem::lower_bounds() const { return node_box(*this, robot_.lower()); }
Eigen::VectorXd Problem::upper_bounds() const { return node_box(*this, robot_.upper()); }

std::unique_ptr<detail::Workspace> Problem::make_workspace() const {
    auto ws = std::make_unique<detail::Workspace>();
    const int M = piece_stations(options_, num_segments()), n = dof();
    const long Ns = (M - 1L) * options_.density + 1L;
    ws->S.resize(M, n); ws->V.resize(M, n); ws->gS.resize(M, n); ws->gV.resize(M, n);
    ws->Q.resize(Ns, n); ws->gQ.resize(Ns, n); ws->P.resize(Ns, 3);
    return ws;
}

// x and grad point at this piece's first node (per_segment) or at the whole vector (global).
Evaluation Problem::evaluate_piece(int piece, const double* x, double* grad, detail::Workspace& ws) const {
    const int n = dof(), z = options_.nodes, D = options_.density, nseg = num_segments();
    const bool per_segment = options_.shape == PathShape::PerSegment;
    const int M = piece_stations(options_, nseg);
    const long Ns = (M - 1L) * D + 1L;
    RowMatrixXd& S = ws.S;
    RowMatrixXd& V = ws.V;
    RowMatrixXd& Q = ws.Q;

    // Stations of this piece.
    if (per_segment) {
        S.row(0) = targets_.row(piece);
        for (int k = 0; k < z; ++k) S.row(1 + k) = Eigen::Map<const Eigen::RowVectorXd>(x + k * n, n);
        S.row(M - 1) = targets_.row(piece + 1);
    } else {
        for (int s = 0; s < nseg; ++s) {
            S.row(s * (z + 1)) = targets_.row(s);
            for (int k = 0; k < z; ++k)
                S.row(s * (z + 1) + 1 + k) = Eigen::Map<const Eigen::RowVectorXd>(x + (s * z + k) * n, n);
        }
        S.row(M - 1) = targets_.row(nseg);
    }
    // Natural cubic: velocities at the stations (Thomas algorithm on the fixed tridiagonal system).
    auto thomas = [&](RowMatrixXd& B) {
        B.row(0) *= thomas_inv_[0];
        for (int i = 1; i < M; ++i) B.row(i) = (B.row(i) - B.row(i - 1)) * thomas_inv_[i];
        for (int i = M - 2; i >= 0; --i) B.row(i) -= thomas_inv_[i] * B.row(i + 1);
    };
    V.row(0) = 3.0 * (S.row(1) - S.row(0));
    for (int k = 1; k < M - 1; ++k) V.row(k) = 3.0 * (S.row(k + 1) - S.row(k - 1));
    V.row(M - 1) = 3.0 * (S.row(M - 1) - S.row(M - 2));
    thomas(V);

    // Samples.
    for (int k = 0; k < M - 1; ++k) {
        const double* s0 = S.row(k).data(); const double* s1 = S.row(k + 1).data();
        const double* v0 = V.row(k).data(); const double* v1 = V.row(k + 1).data();
        for (int i = 0; i < D; ++i) {
            double* q = Q.row(static_cast<long>(k) * D + i).data();
            const double a = h00_[i], b = h10_[i], c = h01_[i], d = h11_[i];
            for (int j = 0; j < n; ++j) q[j] = a * s0[j] + b * v0[j] + c * s1[j] + d * v1[j];
        }
    }
    Q.row(Ns - 1) = S.row(M - 1);

    const bool want_grad = grad != nullptr;
    if (want_grad) {
        if (ws.J.rows() != Ns) ws.J.resize(Ns, 3 * n);
        robot_.position_jacobians(Q, ws.P, ws.J);
        ws.gQ.setZero();
    } else {
        robot_.tcp_positions(Q, ws.P);
    }

    Evaluation ev;
    const int segs_here = per_segment ? 1 : nseg;
    ev.segments = Eigen::VectorXd::Zero(segs_here);
    const long rows_per_segment = static_cast<long>(z + 1) * D;
    // TCP speed caps of the time term, on the length's chords: chord r of segment seg spans dsigma = 1 / D
    // station intervals, so the TCP speed there is about |dP| D A(sigma) with A = dsigma/dt of the law at
    // the chord's middle (interpolated on the law's own grid); its squared excess over 1 - time_margin of
    // the cap, integrated over sigma (sum / D), joins C; the chord weight 1 + w_time dC/d|dP| carries its
    // gradient through the length's own adjoint.
    const bool tcp_term = has_time_term() && inv_tcp_.size() && inv_tcp_.maxCoeff() > 0.0;
    Eigen::VectorXd tcp_max = Eigen::VectorXd::Zero(segs_here);
    double tcp_pen = 0.0;
    const int Dt = options_.time_density;
    const long law_per = static_cast<long>(z + 1) * Dt + 1;
    const double lim_t = 1.0 - options_.time_margin;
    auto tcp_factor = [&](int ls, long i) -> double {  // D A(sigma) / v_tcp at local chord i of local segment ls
        const int seg = per_segment ? piece : ls;
        const double f = (static_cast<double>(i) + 0.5) * Dt / D;
        const long i0 = std::min(static_cast<long>(f), law_per - 2);
        const double w = f - static_cast<double>(i0);
        const double* la = law_a_.data() + seg * law_per;
        return D * ((1.0 - w) * la[i0] + w * la[i0 + 1]) * inv_tcp_[seg];
    };
    // Length and its gradient with respect to the samples, segment by segment.
    const double* Pd = ws.P.data();  // N x 3, row-major
    double prev[3] = {0.0, 0.0, 0.0};  // unit chord entering the current sample (times its weight)
    for (int ls = 0; ls < segs_here; ++ls) {
        const long r0 = ls * rows_per_segment, r1 = std::min(Ns - 1, r0 + rows_per_segment);
        const bool capped = tcp_term && inv_tcp_[per_segment ? piece : ls] > 0.0;
        double len_sum = 0.0;
        if (!want_grad) {
            for (long r = r0; r < r1; ++r) {
                const double* a = Pd + 3 * r;
                const double dx = a[3] - a[0], dy = a[4] - a[1], dz = a[5] - a[2];
                const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
                len_sum += len;
                if (capped) {
                    const double rt = len * tcp_factor(ls, r - r0);
                    tcp_max[ls] = std::max(tcp_max[ls], rt);
                    if (rt > lim_t) tcp_pen += (rt - lim_t) * (rt - lim_t) / D;
                }
            }
        } else {
            for (long r = r0; r < r1; ++r) {
                const double* a = Pd + 3 * r;
                const double dx = a[3] - a[0], dy = a[4] - a[1], dz = a[5] - a[2];
                const double len = std::sqrt(dx * dx + dy * dy + dz * dz);
                len_sum += len;
                double weight = 1.0;
                if (capped) {
                    const double k = tcp_factor(ls, r - r0), rt = len * k;
                    tcp_max[ls] = std::max(tcp_max[ls], rt);
                    if (rt > lim_t) {
                        tcp_pen += (rt - lim_t) * (rt - lim_t) / D;
                        weight += options_.w_time * 2.0 * (rt - lim_t) * k / D;
                    }
                }
                const double inv = len > 0.0 ? weight / len : 0.0;
                const double u0 = dx * inv, u1 = dy * inv, u2 = dz * inv;
                const double g0 = prev[0] - u0, g1 = prev[1] - u1, g2 = prev[2] - u2;  // dL/dP_r
                const double* Jr = ws.J.row(r).data();
                double* g = ws.gQ.row(r).data();
                for (int j = 0; j < n; ++j) g[j] += Jr[j] * g0 + Jr[n + j] * g1 + Jr[2 * n + j] * g2;
                prev[0] = u0; prev[1] = u1; prev[2] = u2;
            }
        }
        ev.segments[ls] = len_sum;
    }
    if (want_grad) {
        const double* Jr = ws.J.row(Ns - 1).data();
        double* g = ws.gQ.row(Ns - 1).data();
        for (int j = 0; j < n; ++j) g[j] += Jr[j] * prev[0] + Jr[n + j] * prev[1] + Jr[2 * n + j] * prev[2];
    }
    ev.length = ev.segments.sum();

    // Joint limits on the samples: the range of each joint first, the penalty only where it is needed.
    const Eigen::VectorXd& lo = robot_.lower();
    const Eigen::VectorXd& hi = robot_.upper();
    const double margin = options_.limit_margin;
    {
        double qmin[kMaxDof], qmax[kMaxDof];
        for (int j = 0; j < n; ++j) { qmin[j] = Q(0, j); qmax[j] = Q(0, j); }
        for (long r = 1; r < Ns; ++r) {
            const double* q = Q.row(r).data();
            for (int j = 0; j < n; ++j) { qmin[j] = std::min(qmin[j], q[j]); qmax[j] = std::max(qmax[j], q[j]); }
        }
        for (int j = 0; j < n; ++j) {
            ev.max_violation = std::max(ev.max_violation, std::max(qmax[j] - hi[j], lo[j] - qmin[j]));
            const double up = hi[j] - margin, dn = lo[j] + margin;
            if (qmax[j] <= up && qmin[j] >= dn) continue;
            const double w2 = want_grad && options_.w_limits > 0 ? 2.0 * options_.w_limits : 0.0;
            for (long r = 0; r < Ns; ++r) {
                const double q = Q(r, j);
                const double eu = q - up, el = dn - q;
                if (eu > 0) { ev.limit_penalty += eu * eu; ws.gQ(r, j) += w2 * eu; }
                if (el > 0) { ev.limit_penalty += el * el; ws.gQ(r, j) -= w2 * el; }
            }
        }
    }
    // Joint travel: the joint-space length of the samples.
    if (options_.w_travel > 0 || ws.report_all) {
        for (long r = 0; r + 1 < Ns; ++r) {
            const double t = (Q.row(r + 1) - Q.row(r)).norm();
            ev.travel += t;
            if (want_grad && options_.w_travel > 0 && t > 0) {
                const double f = options_.w_travel / t;
                for (int j = 0; j < n; ++j) {
                    const double u = (Q(r + 1, j) - Q(r, j)) * f;
                    ws.gQ(r, j) -= u;
                    ws.gQ(r + 1, j) += u;
                }
            }
        }
    }

    // Back through the Hermite map to stations and velocities.
    RowMatrixXd& gS = ws.gS;
    RowMatrixXd& gV = ws.gV;
    if (want_grad) {
        gS.setZero();
        gV.setZero();
        for (int k = 0; k < M - 1; ++k) {
            double* gs0 = gS.row(k).data(); double* gs1 = gS.row(k + 1).data();
            double* gv0 = gV.row(k).data(); double* gv1 = gV.row(k + 1).data();
            for (int i = 0; i < D; ++i) {
                const double* g = ws.gQ.row(static_cast<long>(k) * D + i).data();
                const double a = h00_[i], b = h10_[i], c = h01_[i], d = h11_[i];
                for (int j = 0; j < n; ++j) {
                    gs0[j] += a * g[j]; gv0[j] += b * g[j]; gs1[j] += c * g[j]; gv1[j] += d * g[j];
                }
            }
        }
        gS.row(M - 1) += ws.gQ.row(Ns - 1);
    }

    // Smoothness: mean ||q''||^2 over the samples of the whole path (q'' per station interval^2).
    if (options_.w_smooth > 0 || ws.report_all) {
        const double total_samples = static_cast<double>(samples_per_evaluation());
        const double wg = want_grad && options_.w_smooth > 0 ? 2.0 * options_.w_smooth / total_samples : 0.0;
        double acc = 0.0;
        Eigen::RowVectorXd qdd(n);
        for (int k = 0; k < M - 1; ++k) {
            const int iend = (k == M - 2) ? D : D - 1;  // the last interval also owns the final sample
            for (int i = 0; i <= iend; ++i) {
                qdd = d00_[i] * S.row(k) + d10_[i] * V.row(k) + d01_[i] * S.row(k + 1) + d11_[i] * V.row(k + 1);
                acc += qdd.squaredNorm();
                if (wg != 0.0) {
                    gS.row(k) += (wg * d00_[i]) * qdd; gV.row(k) += (wg * d10_[i]) * qdd;
                    gS.row(k + 1) += (wg * d01_[i]) * qdd; gV.row(k + 1) += (wg * d11_[i]) * qdd;
                }
            }
        }
        ev.smoothness = acc / total_samples;
    }

    // Time term: the sampled speed and acceleration of each segment run by its timing law.
    if (has_time_term()) {
        const int segs = per_segment ? 1 : nseg;
        const long per = law_per;
        const double lim = 1.0 - options_.time_margin;
        const double g2 = want_grad && options_.w_time > 0 ? 2.0 * options_.w_time / Dt : 0.0;
        ev.segment_durations = Eigen::VectorXd::Zero(segs);
        for (int ls = 0; ls < segs; ++ls) {
            const int seg = per_segment ? piece : ls;
            const double* la = law_a_.data() + seg * per;
            const double* lc = law_c_.data() + seg * per;
            const double *e00 = e00_.data(), *e10 = e10_.data(), *e01 = e01_.data(), *e11 = e11_.data();
            const double *d00 = f00_.data(), *d10 = f10_.data(), *d01 = f01_.data(), *d11 = f11_.data();
            double rv_max = 0.0, ra_max = 0.0, pen = 0.0;
            long i0 = 0;  // first sample of the interval in this segment
            for (int kl = 0; kl <= z; ++kl) {
                const int k = ls * (z + 1) + kl;  // station starting this interval
                const int count = kl == z ? Dt + 1 : Dt;  // the last interval also owns the target at its end
                const double* A = la + i0; const double* C = lc + i0;
                // Joint by joint, the samples of the interval in one branch-free loop the compiler vectorises.
                for (int j = 0; j < n; ++j) {
                    const double s0 = S(k, j), v0 = V(k, j), s1 = S(k + 1, j), v1 = V(k + 1, j);
                    const double iv = inv_v_(seg, j), ia = inv_a_(seg, j);
                    double rvm = 0.0, ram = 0.0, p = 0.0, G0 = 0.0, G1 = 0.0, G2 = 0.0, G3 = 0.0;
                    if (g2 == 0.0) {
#pragma omp simd reduction(max : rvm, ram) reduction(+ : p)
                        for (int ti = 0; ti < count; ++ti) {
                            const double pd = e00[ti] * s0 + e10[ti] * v0 + e01[ti] * s1 + e11[ti] * v1;
                            const double pdd = d00[ti] * s0 + d10[ti] * v0 + d01[ti] * s1 + d11[ti] * v1;
                            const double rv = std::abs(A[ti] * pd) * iv;
                            const double ra = std::abs(A[ti] * A[ti] * pdd + C[ti] * pd) * ia;
                            rvm = rvm > rv ? rvm : rv;
                            ram = ram > ra ? ram : ra;
                            const double ev_ = rv > lim ? rv - lim : 0.0, ea = ra > lim ? ra - lim : 0.0;
                            p += ev_ * ev_ + ea * ea;
                        }
                    } else {
#pragma omp simd reduction(max : rvm, ram) reduction(+ : p, G0, G1, G2, G3)
                        for (int ti = 0; ti < count; ++ti) {
                            const double pd = e00[ti] * s0 + e10[ti] * v0 + e01[ti] * s1 + e11[ti] * v1;
                            const double pdd = d00[ti] * s0 + d10[ti] * v0 + d01[ti] * s1 + d11[ti] * v1;
                            const double B = A[ti] * A[ti];
                            const double qd = A[ti] * pd, qdd = B * pdd + C[ti] * pd;
                            const double rv = std::abs(qd) * iv, ra = std::abs(qdd) * ia;
                            rvm = rvm > rv ? rvm : rv;
                            ram = ram > ra ? ram : ra;
                            const double ev_ = rv > lim ? rv - lim : 0.0, ea = ra > lim ? ra - lim : 0.0;
                            p += ev_ * ev_ + ea * ea;
                            // d(excess^2)/dp' and /dp'', through q' = A p' and q'' = B p'' + C p'
                            const double tv = qd > 0.0 ? g2 * ev_ * iv : -g2 * ev_ * iv;
                            const double ta = qdd > 0.0 ? g2 * ea * ia : -g2 * ea * ia;
                            const double gpd = tv * A[ti] + ta * C[ti], gpdd = ta * B;
                            G0 += e00[ti] * gpd + d00[ti] * gpdd; G1 += e10[ti] * gpd + d10[ti] * gpdd;
                            G2 += e01[ti] * gpd + d01[ti] * gpdd; G3 += e11[ti] * gpd + d11[ti] * gpdd;
                        }
                        gS(k, j) += G0; gV(k, j) += G1; gS(k + 1, j) += G2; gV(k + 1, j) += G3;
                    }
                    rv_max = std::max(rv_max, rvm);
                    ra_max = std::max(ra_max, ram);
                    pen += p;
                }
                i0 += count;
            }
            ev.time_penalty += pen / Dt;
            // the law's time factor, for now (the TCP cap's ratio scales with the law's speed, as the axes' do)
            ev.segment_durations[ls] = std::max({rv_max, std::sqrt(ra_max), tcp_max[ls]});
        }
        ev.time_penalty += tcp_pen;
        // Per segment its own law, scaled on its own; the global law is one, scaled as a whole.
        const double whole = per_segment ? 0.0 : ev.segment_durations.maxCoeff();
        for (int ls = 0; ls < segs; ++ls) {
            const int seg = per_segment ? piece : ls;
            ev.segment_durations[ls] = law_time_[seg] * (per_segment ? ev.segment_durations[ls] : whole);
        }
        ev.duration = ev.segment_durations.sum();
    }

    // Clearance: the arm's spheres against the cell and itself, the TCP corridor (collision.cpp).
    if (options_.collision || options_.corridor)
        ev.clearance_penalty = detail::clearance_term(
            options_.collision.get(), options_.corridor.get(), options_.clearance, options_.w_corridor, S, V,
            per_segment ? piece : 0, z + 1, want_grad, gS, gV, robot_, &ev.min_sphere_distance);

    // Regularisation over consecutive stations.
    for (int k = 0; k + 1 < M; ++k) {
        const auto dlt = S.row(k + 1) - S.row(k);
        ev.regularization += dlt.squaredNorm();
        if (want_grad && options_.creg > 0) {
            gS.row(k + 1) += (2.0 * options_.creg) * dlt;
            gS.row(k) -= (2.0 * options_.creg) * dlt;
        }
    }

    if (want_grad) {
        // Adjoint of the velocity solve: V = A^{-1} B S with A symmetric, so gS += B^T A^{-1} gV.
        thomas(gV);
        gS.row(0) -= 3.0 * gV.row(0);
        gS.row(1) += 3.0 * gV.row(0);
        for (int k = 1; k < M - 1; ++k) {
            gS.row(k + 1) += 3.0 * gV.row(k);
            gS.row(k - 1) -= 3.0 * gV.row(k);
        }
        gS.row(M - 1) += 3.0 * gV.row(M - 1);
        gS.row(M - 2) -= 3.0 * gV.row(M - 1);
        // Scatter the node rows.
        if (per_segment) {
            for (int k = 0; k < z; ++k)
                Eigen::Map<Eigen::RowVectorXd>(grad + k * n, n) = gS.row(1 + k);
        } else {
            for (int s = 0; s < nseg; ++s)
                for (int k = 0; k < z; ++k)
                    Eigen::Map<Eigen::RowVectorXd>(grad + (s * z + k) * n, n) = gS.row(s * (z + 1) + 1 + k);
        }
    }

    ev.J = ev.length + options_.creg * ev.regularization + options_.w_travel * ev.travel +
           options_.w_smooth * ev.smoothness + options_.w_limits * ev.limit_penalty +
           options_.w_time * ev.time_penalty + ev.clearance_penalty;
    return ev;
}

Evaluation Problem::evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> grad,
                             bool want_grad, detail::Workspace& ws) const {
    check_sizes(x, grad, want_grad);
    const Eigen::VectorXd xc = x;  // contiguous
    Evaluation total = empty_total();
    const int pieces = piece_count(options_, num_segments());
    for (int p = 0; p < pieces; ++p) {
        const long off = options_.shape == PathShape::PerSegment ? static_cast<long>(p) * variables_per_segment() : 0;
        accumulate(total, evaluate_piece(p, xc.data() + off, want_grad ? grad.data() + off : nullptr, ws), p);
    }
    return total;
}

Evaluation Problem::evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> grad,
                             bool want_grad, std::vector<std::unique_ptr<detail::Workspace>>& ws,
                             detail::ThreadPool& pool) const {
    const int pieces = piece_count(options_, num_segments());
    if (pieces == 1 || pool.size() == 1) return evaluate(x, grad, want_grad, *ws.at(0));
    check_sizes(x, grad, want_grad);
    if (static_cast<int>(ws.size()) < pool.size()) throw Error("evaluate: one workspace per thread is needed");
    const Eigen::VectorXd xc = x;  // contiguous
    std::vector<Evaluation> part(pieces);
    const long nv = variables_per_segment();
    pool.run(pieces, [&](int p, int worker) {
        part[p] = evaluate_piece(p, xc.data() + p * nv, want_grad ? grad.data() + p * nv : nullptr, *ws[worker]);
    });
    // Summed in piece order, as the one-thread evaluation does: the same bits.
    Evaluation total = empty_total();
    for (int p = 0; p < pieces; ++p) accumulate(total, part[p], p);
    return total;
}

void Problem::check_sizes(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<Eigen::VectorXd>& grad,
                          bool want_grad) const {
    if (x.size() != num_variables())
        throw Error("evaluate: " + std::to_string(x.size()) + " variables given, the problem has " +
                    std::to_string(num_variables()));
    if (want_grad && grad.size() != num_variables()) throw Error("evaluate: gradient has the wrong size");
}

Evaluation Problem::empty_total() const {
    Evaluation total;
    total.segments = Eigen::VectorXd::Zero(num_segments());
    if (has_time_term()) total.segment_durations = Eigen::VectorXd::Zero(num_segments());
    return total;
}

void Problem::accumulate(Evaluation& total, const Evaluation& ev, int p) const {
    total.J += ev.J; total.length += ev.length; total.regularization += ev.regularization;
    total.travel += ev.travel; total.smoothness += ev.smoothness; total.limit_penalty += ev.limit_penalty;
    total.max_violation = std::max(total.max_violation, ev.max_violation);
    total.time_penalty += ev.time_penalty; total.duration += ev.duration;
    total.clearance_penalty += ev.clearance_penalty;
    total.min_sphere_distance = std::min(total.min_sphere_distance, ev.min_sphere_distance);
    if (options_.shape == PathShape::PerSegment) {
        total.segments[p] = ev.segments[0];
        if (has_time_term()) total.segment_durations[p] = ev.segment_durations[0];
    } else {
        total.segments = ev.segments;
        total.segment_durations = ev.segment_durations;
    }
}

Evaluation Problem::evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* grad) const {
    auto ws = make_workspace();
    ws->report_all = true;
    Eigen::VectorXd dummy;
    if (grad) {
        grad->resize(num_variables());
        return evaluate(x, *grad, true, *ws);
    }
    return evaluate(x, dummy, false, *ws);
}

Evaluation Problem::evaluate_segment(int segment, const Eigen::Ref<const Eigen::VectorXd>& xs,
                                     Eigen::Ref<Eigen::VectorXd> grad, bool want_grad, detail::Workspace& ws) const {
    if (options_.shape != PathShape::PerSegment) throw Error("evaluate_segment needs the per_segment shape");
    if (segment < 0 || segment >= num_segments()) throw Error("segment out of range");
    const int nv = variables_per_segment();
    if (xs.size() != nv) throw Error("evaluate_segment: wrong number of variables");
    if (want_grad && grad.size() != nv) throw Error("evaluate_segment: gradient has the wrong size");
    const Eigen::VectorXd xc = xs;
    return evaluate_piece(segment, xc.data(), want_grad ? grad.data() : nullptr, ws);
}

RowMatrixXd Problem::stations(const Eigen::Ref<const Eigen::VectorXd>& x) const {
    if (x.size() != num_variables()) throw Error("stations: wrong number of variables");
    const int n = dof(), z = options_.nodes, S = num_segments();
    RowMatrixXd out(S * (z + 1) + 1, n);
    for (int s = 0; s < S; ++s) {
        out.row(s * (z + 1)) = targets_.row(s);
        for (int k = 0; k < z; ++k) out.row(s * (z + 1) + 1 + k) = x.segment((s * z + k) * n, n).transpose();
    }
    out.row(S * (z + 1)) = targets_.row(S);
    return out;
}

RowMatrixXd Problem::samples(const Eigen::Ref<const Eigen::VectorXd>& x, std::vector<int>* segment_of_row,
                             std::vector<double>* u) const {
    if (x.size() != num_variables()) throw Error("samples: wrong number of variables");
    auto ws = make_workspace();
    const Eigen::VectorXd xc = x;
    const int n = dof(), z = options_.nodes, D = options_.density, S = num_segments();
    const long per_seg = static_cast<long>(z + 1) * D;  // intervals per segment
    RowMatrixXd out(S * (per_seg + 1), n);
    if (segment_of_row) segment_of_row->assign(out.rows(), 0);
    if (u) u->assign(out.rows(), 0.0);
    const int pieces = piece_count(options_, S);
    for (int p = 0; p < pieces; ++p) {
        const long off = options_.shape == PathShape::PerSegment ? static_cast<long>(p) * variables_per_segment() : 0;
        evaluate_piece(p, xc.data() + off, nullptr, *ws);
        const int segs = options_.shape == PathShape::PerSegment ? 1 : S;
        for (int ls = 0; ls < segs; ++ls) {
            const int s = options_.shape == PathShape::PerSegment ? p : ls;
            for (long i = 0; i <= per_seg; ++i) {
                const long row = s * (per_seg + 1) + i;
                out.row(row) = ws->Q.row(ls * per_seg + i);
                if (segment_of_row) (*segment_of_row)[row] = s;
                if (u) (*u)[row] = s + static_cast<double>(i) / per_seg;
            }
        }
    }
    return out;
}

}  // namespace pathopt
