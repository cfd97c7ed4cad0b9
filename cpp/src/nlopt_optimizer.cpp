// NLopt behind the optimiser interface: any NLopt algorithm by name. The only file that includes nlopt.hpp.
#include <chrono>
#include <cmath>
#include <limits>

#include <nlopt.hpp>

#include "pathopt/error.hpp"
#include "pathopt/optimizer.hpp"
#include "normal.hpp"

namespace pathopt {

std::vector<std::string> nlopt_algorithm_names() {
    return {"LN_BOBYQA", "LN_COBYLA", "LN_SBPLX", "LN_NELDERMEAD", "LN_PRAXIS", "GN_CRS2_LM", "GN_ISRES",
            "GN_ESCH", "LD_LBFGS", "LD_MMA", "LD_SLSQP", "LD_CCSAQ", "LD_TNEWTON_PRECOND_RESTART"};
}

namespace {

//! State shared by the objective callbacks of one NLopt run.
struct Run {
    const Problem* problem = nullptr;
    int segment = -1;  //!< >= 0: a PerSegment sub-problem
    detail::Workspace* ws = nullptr;
    const ProgressCallback* progress = nullptr;
    double cubic_length = 0.0;
    long* evaluations = nullptr;
    std::vector<HistoryEntry>* history = nullptr;
    double best_J = std::numeric_limits<double>::infinity();
    double best_L = 0.0, best_R = 0.0;
    Eigen::VectorXd best_x;
    bool interrupted = false;
    long limit = 0, count = 0;  //!< this run's evaluation budget (0: none) and its evaluations so far
    bool exhausted = false;     //!< the budget ran out (NLopt may ask for one more evaluation)
    double offset_J = 0.0, offset_L = 0.0, offset_R = 0.0;  //!< the other segments' part, for reporting
    double prior_J = std::numeric_limits<double>::infinity(), prior_L = 0.0;  //!< best of earlier starts
    //! Bend search: NLopt's variables are bend amplitudes a, the nodes base + bend(a) (see Bends).
    const struct Bends* bends = nullptr;
    const Eigen::VectorXd* base = nullptr;
    Eigen::VectorXd full, full_grad;  //!< scratch of the bend search
};

//! Smooth bends of every segment's nodes, zero at the targets: node k of segment s moves, in joint j, by
//! sum_m B(k, m) a[(s * modes + m) * dof + j] with B(k, m) = sin((m + 1) pi u_k), u_k = (k + 1) / (nodes + 1).
struct Bends {
    Bends(int segments, int nodes, int modes, int dof) : segments(segments), modes(modes), dof(dof), B(nodes, modes) {
        for (int k = 0; k < nodes; ++k)
            for (int m = 0; m < modes; ++m) B(k, m) = std::sin((m + 1) * kPi * (k + 1) / (nodes + 1));
    }
    int size() const { return segments * modes * dof; }
    //! x = base + bend(a)
    void apply(const double* a, const Eigen::VectorXd& base, Eigen::VectorXd& x) const {
        x = base;
        const long nodes = B.rows();
        for (int s = 0; s < segments; ++s)
            for (long k = 0; k < nodes; ++k)
                for (int m = 0; m < modes; ++m)
                    for (int j = 0; j < dof; ++j)
                        x[(s * nodes + k) * dof + j] += B(k, m) * a[(s * modes + m) * dof + j];
    }
    //! dJ/da from dJ/dx
    void gradient(const Eigen::VectorXd& gx, double* ga) const {
        const long nodes = B.rows();
        for (int i = 0; i < size(); ++i) ga[i] = 0.0;
        for (int s = 0; s < segments; ++s)
            for (long k = 0; k < nodes; ++k)
                for (int m = 0; m < modes; ++m)
                    for (int j = 0; j < dof; ++j)
                        ga[(s * modes + m) * dof + j] += B(k, m) * gx[(s * nodes + k) * dof + j];
    }
    int segments, modes, dof;
    Eigen::MatrixXd B;
};

double objective(unsigned n, const double* x, double* grad, void* data) {
    Run& run = *static_cast<Run*>(data);
    if (run.interrupted) throw nlopt::forced_stop();  // NLopt may call again before it notices
    if (run.limit > 0 && run.count >= run.limit) {     // a budget is a hard limit
        run.exhausted = true;
        throw nlopt::forced_stop();
    }
    ++run.count;
    if (run.bends) {
        run.bends->apply(x, *run.base, run.full);
        run.full_grad.resize(run.full.size());
    }
    Eigen::Map<const Eigen::VectorXd> xv(run.bends ? run.full.data() : x, run.bends ? run.full.size() : n);
    Eigen::VectorXd none;
    Evaluation ev;
    if (grad) {
        Eigen::Map<Eigen::VectorXd> g(run.bends ? run.full_grad.data() : grad, xv.size());
        ev = run.segment >= 0 ? run.problem->evaluate_segment(run.segment, xv, g, true, *run.ws)
                              : run.problem->evaluate(xv, g, true, *run.ws);
        if (run.bends) run.bends->gradient(run.full_grad, grad);
    } else {
        ev = run.segment >= 0 ? run.problem->evaluate_segment(run.segment, xv, none, false, *run.ws)
                              : run.problem->evaluate(xv, none, false, *run.ws);
    }
    const long it = ++*run.evaluations;
    const bool improved = ev.J < run.best_J;
    if (improved) { run.best_J = ev.J; run.best_L = ev.length; run.best_R = ev.regularization; run.best_x = xv; }
    if (run.history) {
        const double L = run.offset_L + ev.length;
        run.history->push_back({it, 0.0, run.offset_J + ev.J, L, run.offset_R + ev.regularization, improved,
                                run.cubic_length > 0 && L < run.cubic_length});
    }
    const bool prior = run.prior_J < run.best_J;
    if (run.progress && *run.progress &&
        !(*run.progress)(it, run.offset_J + (prior ? run.prior_J : run.best_J),
                         run.offset_L + (prior ? run.prior_L : run.best_L))) {
        run.interrupted = true;
        throw nlopt::forced_stop();
    }
    if (!std::isfinite(ev.J)) return std::numeric_limits<double>::max();
    return ev.J;
}

Status status_of(nlopt::result r) {
    switch (r) {
        case nlopt::MAXEVAL_REACHED: return Status::MaxEval;
        case nlopt::MAXTIME_REACHED: return Status::MaxTime;
        case nlopt::FORCED_STOP: return Status::Interrupted;
        default: return r > 0 ? Status::Finished : Status::Failed;
    }
}

const char* result_name(nlopt::result r) {
    switch (r) {
        case nlopt::SUCCESS: return "success";
        case nlopt::STOPVAL_REACHED: return "stopval reached";
        case nlopt::FTOL_REACHED: return "ftol_rel reached";
        case nlopt::XTOL_REACHED: return "xtol_rel reached";
        case nlopt::MAXEVAL_REACHED: return "maxeval reached";
        case nlopt::MAXTIME_REACHED: return "maxtime reached";
        case nlopt::FAILURE: return "failure";
        case nlopt::INVALID_ARGS: return "invalid arguments";
        case nlopt::OUT_OF_MEMORY: return "out of memory";
        case nlopt::ROUNDOFF_LIMITED: return "roundoff limited";
        case nlopt::FORCED_STOP: return "forced stop";
        default: break;
    }
    return "?";
}

//! One NLopt run from x0 (whole problem, or one segment when segment >= 0); returns the best point.
nlopt::result run_one(nlopt::algorithm alg, const OptimizerOptions& o, Run& run, const Eigen::VectorXd& lo,
                      const Eigen::VectorXd& hi, Eigen::VectorXd x, long maxeval, double maxtime) {
    const unsigned n = static_cast<unsigned>(x.size());
    nlopt::opt opt(alg, n);
    std::vector<double> vlo(lo.data(), lo.data() + n), vhi(hi.data(), hi.data() + n);
    opt.set_lower_bounds(vlo);
    opt.set_upper_bounds(vhi);
    opt.set_min_objective(objective, &run);
    if (maxeval > 0) opt.set_maxeval(static_cast<int>(std::min<long>(maxeval, std::numeric_limits<int>::max())));
    run.limit = maxeval;
    if (maxtime > 0) opt.set_maxtime(maxtime);
    if (o.ftol_rel > 0) opt.set_ftol_rel(o.ftol_rel);
    if (o.xtol_rel > 0) opt.set_xtol_rel(o.xtol_rel);
    if (o.vector_storage > 0) opt.set_vector_storage(static_cast<unsigned>(o.vector_storage));
    // Local derivative-free methods start with steps of delta0 rather than a fraction of the huge box.
    const char* id = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(alg));
    if (id && id[0] == 'L' && id[1] == 'N') opt.set_initial_step(std::max(o.delta0, 1e-6));
    std::vector<double> xs(x.data(), x.data() + n);
    double f = 0.0;
    nlopt::result r;
    try {
        r = opt.optimize(xs, f);
    } catch (nlopt::forced_stop&) {
        r = nlopt::FORCED_STOP;
    } catch (nlopt::roundoff_limited&) {
        r = nlopt::ROUNDOFF_LIMITED;
    } catch (std::invalid_argument& e) {
        throw Error(std::string("NLopt rejected the options of ") + id + ": " + e.what());
    } catch (std::runtime_error& e) {
        r = nlopt::FAILURE;
    }
    if (run.interrupted) r = nlopt::FORCED_STOP;
    else if (run.exhausted) r = nlopt::MAXEVAL_REACHED;
    return r;
}

constexpr double kHalfTurn = kPi;  //!< bound of the bend amplitudes [rad]

//! Seeded bend amplitudes: a ~ N(0, sigma^2) / (m + 1) for mode m, inside +-kHalfTurn.
Eigen::VectorXd random_amplitudes(const Bends& bends, double sigma, detail::Normal& normal) {
    Eigen::VectorXd a(bends.size());
    for (int s = 0; s < bends.segments; ++s)
        for (int m = 0; m < bends.modes; ++m)
            for (int j = 0; j < bends.dof; ++j) a[(s * bends.modes + m) * bends.dof + j] = sigma * normal() / (m + 1);
    return a.cwiseMax(-kHalfTurn).cwiseMin(kHalfTurn);
}

}  // namespace

OptimizerResult detail::nlopt_optimize(const Problem& problem, const OptimizerOptions& o, const Eigen::VectorXd& x0,
                                       double cubic_length, const ProgressCallback& progress) {
    const std::string name = o.method.substr(6);
    const nlopt_algorithm a = nlopt_algorithm_from_string(name.c_str());
    if (static_cast<int>(a) < 0) {
        std::string known;
        for (const auto& k : nlopt_algorithm_names()) known += (known.empty() ? "" : ", ") + k;
        throw Error("unknown NLopt algorithm '" + name + "' (e.g. " + known + ")", "method");
    }
    const auto alg = static_cast<nlopt::algorithm>(a);
    const bool is_global = name[0] == 'G';
    if (o.maxeval <= 0 && o.maxtime <= 0 && o.ftol_rel <= 0 && o.xtol_rel <= 0)
        throw Error("method " + o.method + " needs a stopping rule: maxeval, maxtime, ftol_rel or xtol_rel",
                    "maxeval,maxtime,ftol_rel,xtol_rel");
    if (is_global && o.maxeval <= 0 && o.maxtime <= 0)
        throw Error("global method " + o.method + " needs maxeval or maxtime", "maxeval,maxtime");
    nlopt::srand(static_cast<unsigned long>(o.seed));

    OptimizerResult out;
    out.x = x0;
    const Eigen::VectorXd lo_all = problem.lower_bounds(), hi_all = problem.upper_bounds();
    auto ws = problem.make_workspace();
    detail::Normal normal(o.seed);

    const bool decompose = o.decompose && problem.options().shape == PathShape::PerSegment;
    const int parts = decompose ? problem.num_segments() : 1;
    const long part_maxeval = o.maxeval > 0 ? std::max<long>(1, o.maxeval / parts) : 0;
    const int nv = decompose ? problem.variables_per_segment() : problem.num_variables();

    // Per-part contributions at the start, so that history rows report whole-path figures.
    Eigen::VectorXd partJ(parts), partL(parts), partR(parts);
    if (decompose) {
        Eigen::VectorXd none;
        for (int s = 0; s < parts; ++s) {
            const Evaluation ev = problem.evaluate_segment(s, x0.segment(s * nv, nv), none, false, *ws);
            partJ[s] = ev.J; partL[s] = ev.length; partR[s] = ev.regularization;
        }
    }
    Status status = Status::Finished;
    std::string message;
    using Clock = std::chrono::steady_clock;
    const auto t_start = Clock::now();
    auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
    for (int s = 0; s < parts; ++s) {
        const long off = static_cast<long>(s) * nv;
        const Eigen::VectorXd lo = lo_all.segment(off, nv), hi = hi_all.segment(off, nv);
        const Eigen::VectorXd x0s = x0.segment(off, nv);
        // Time left over by parts that converged early goes to the parts after them.
        const double part_time = o.maxtime > 0 ? std::max(1e-3, (o.maxtime - since(t_start)) / (parts - s)) : 0.0;
        const auto t_part = Clock::now();
        const long evals_before = out.evaluations;
        double best_J = std::numeric_limits<double>::infinity(), best_L = 0, best_R = 0;
        Eigen::VectorXd best_x = x0s;
        // The best J any run of the part has seen, bend searches included: what progress reports show, so
        // that the best-so-far they report never goes up from one run to the next.
        double shown_J = best_J, shown_L = 0;
        // The state of one run: whole-path figures in the history, the part's best for progress reports.
        auto make_run = [&](const Bends* bends) {
            Run run;
            run.problem = &problem;
            run.segment = decompose ? s : -1;
            run.ws = ws.get();
            run.progress = &progress;
            run.cubic_length = cubic_length;
            run.evaluations = &out.evaluations;
            run.history = &out.history;
            run.prior_J = std::min(best_J, shown_J);
            run.prior_L = best_J <= shown_J ? best_L : shown_L;
            run.bends = bends;
            run.base = &x0s;
            if (decompose) {
                run.offset_J = partJ.sum() - partJ[s];
                run.offset_L = partL.sum() - partL[s];
                run.offset_R = partR.sum() - partR[s];
            }
            return run;
        };
        // A box-constrained run's best point becomes the part's best if it beats that.
        auto keep = [&](const Run& run) {
            if (run.best_J < best_J) { best_J = run.best_J; best_L = run.best_L; best_R = run.best_R; best_x = run.best_x; }
        };
        // Runs one search from `start` (bend amplitudes when `bends` is set) and returns its best point (the
        // nodes); box-constrained searches also keep it as the part's best if it beats that.
        auto search = [&](const Eigen::VectorXd& start, long maxeval, double maxtime, const Bends* bends,
                          double* found_J) {
            Run run = make_run(bends);
            // Bend amplitudes beyond half a turn bend nothing new; finite bounds also suit BOBYQA and MMA.
            const Eigen::VectorXd half_turn = Eigen::VectorXd::Constant(start.size(), kHalfTurn);
            const nlopt::result r = bends ? run_one(alg, o, run, -half_turn, half_turn, start, maxeval, maxtime)
                                          : run_one(alg, o, run, lo, hi, start, maxeval, maxtime);
            if (!bends) keep(run);
            if (run.best_J < shown_J) { shown_J = run.best_J; shown_L = run.best_L; }
            if (r == nlopt::FORCED_STOP) status = Status::Interrupted;
            else if (status != Status::Interrupted) {
                const Status st = status_of(r);
                if (st == Status::Failed || status == Status::Finished) status = st;
            }
            message = result_name(r);
            if (found_J) *found_J = run.best_J;
            return run.best_x.size() ? run.best_x : x0s;
        };
        auto stopped = [&] { return status == Status::Interrupted; };
        const int candidates = 1 + (o.global_starts > 0 ? 1 : 0) + o.restarts;
        const Status before = status;  // screening runs end at their small budget by design
        const int bend_segments = decompose ? 1 : problem.num_segments();
        if (o.global_starts > 0 && is_global) {
            // A global method searches the bounded bend space itself (one run, half of the part's budget);
            // its best bend, clipped into the node box, then competes with the method's run in the box.
            const Bends bends(bend_segments, problem.options().nodes, o.bend_modes, problem.dof());
            const Eigen::VectorXd x =
                search(Eigen::VectorXd::Zero(bends.size()), part_maxeval > 0 ? std::max<long>(1, part_maxeval / 2) : 0,
                       part_time > 0 ? 0.5 * part_time : 0.0, &bends, nullptr);
            if (!stopped()) {
                status = before;
                Run run = make_run(nullptr);
                const Eigen::VectorXd box = x.cwiseMax(lo).cwiseMin(hi);
                try {
                    objective(static_cast<unsigned>(nv), box.data(), nullptr, &run);
                } catch (nlopt::forced_stop&) {
                    status = Status::Interrupted;
                }
                keep(run);
            }
        } else if (candidates > 1 && (part_maxeval == 0 || part_maxeval >= 4 * candidates)) {
            // Candidates, each screened: the initial nodes (first, so that every part's history begins
            // there), the best point of the bend search, the restarts. The best point found is polished.
            // With an evaluation budget the bend search and the screening get a quarter of it each.
            const int n = candidates;
            const long screen = part_maxeval > 0 ? std::min<long>(o.screen_evals, part_maxeval / (4 * n)) : o.screen_evals;
            const double screen_time = part_time > 0 ? 0.25 * part_time / n : 0.0;
            search(x0s, screen, screen_time, nullptr, nullptr);
            if (o.global_starts > 0 && !stopped()) {
                const Bends bends(bend_segments, problem.options().nodes, o.bend_modes, problem.dof());
                const long pool = part_maxeval / 4;
                const int starts = part_maxeval > 0 ? static_cast<int>(std::min<long>(o.global_starts, pool)) : o.global_starts;
                const long evals = part_maxeval > 0 ? std::min<long>(o.bend_evals, pool / starts) : o.bend_evals;
                const auto t_bend = Clock::now();
                double bend_J = std::numeric_limits<double>::infinity();
                Eigen::VectorXd bend_x;
                for (int g = 0; g < starts && !stopped(); ++g) {
                    const double t = part_time > 0 ? std::max(1e-3, (0.25 * part_time - since(t_bend)) / (starts - g)) : 0.0;
                    double J = 0.0;
                    const Eigen::VectorXd x = search(random_amplitudes(bends, o.restart_sigma, normal), evals, t, &bends, &J);
                    if (J < bend_J) { bend_J = J; bend_x = x; }
                }
                if (bend_x.size() && !stopped()) search(bend_x.cwiseMax(lo).cwiseMin(hi), screen, screen_time, nullptr, nullptr);
            }
            // Restarts come in mirrored pairs (x0 + d, x0 - d): a basin on either side of the start is found.
            const Bends three(bend_segments, problem.options().nodes, 3, problem.dof());
            Eigen::VectorXd d;
            for (int k = 1; k <= o.restarts && !stopped(); ++k) {
                if (k % 2 == 1) three.apply(random_amplitudes(three, o.restart_sigma, normal).data(), Eigen::VectorXd::Zero(nv), d);
                search((x0s + (k % 2 == 1 ? 1.0 : -1.0) * d).cwiseMax(lo).cwiseMin(hi), screen, screen_time, nullptr, nullptr);
            }
            if (!stopped()) status = before;
        }
        // The polish (or the only run): the best point so far with what is left of the part's budget.
        if (!stopped()) {
            const long left = part_maxeval > 0 ? part_maxeval - (out.evaluations - evals_before) : 0;
            const double t = part_time > 0 ? std::max(1e-3, part_time - since(t_part)) : 0.0;
            const Eigen::VectorXd start = best_x;
            if (part_maxeval == 0 || left > 0) search(start, left, t, nullptr, nullptr);
            else if (status == Status::Finished) status = Status::MaxEval;
        }
        out.x.segment(off, nv) = best_x;
        if (decompose && std::isfinite(best_J)) { partJ[s] = best_J; partL[s] = best_L; partR[s] = best_R; }
        if (status == Status::Interrupted) { message = "interrupted"; break; }
    }
    out.status = status;
    out.message = message;
    return out;
}

}  // namespace pathopt
