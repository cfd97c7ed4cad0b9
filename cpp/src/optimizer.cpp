#include "pathopt/optimizer.hpp"

#include <algorithm>
#include <chrono>

#include "pathopt/error.hpp"
#include "thread_pool.hpp"

namespace pathopt {

//! Share of the budget the per-segment warm start of a Global problem uses [-].
constexpr double kWarmStartShare = 0.4;

std::string to_string(Status status) {
    switch (status) {
        case Status::Finished: return "finished";
        case Status::MaxEval: return "maxeval";
        case Status::MaxTime: return "maxtime";
        case Status::Interrupted: return "interrupted";
        case Status::Failed: return "failed";
    }
    return "?";
}

namespace {

//! `second` continued from `first`: evaluations summed, histories joined, both messages kept.
OptimizerResult chain(OptimizerResult first, OptimizerResult second, const std::string& first_name,
                      const std::string& second_name) {
    second.evaluations += first.evaluations;
    first.history.insert(first.history.end(), second.history.begin(), second.history.end());
    second.history = std::move(first.history);
    second.message = first_name + ": " + first.message + "; " + second_name + ": " + second.message;
    return second;
}

//! The budget of `o` scaled by `share` (stage one), or what is left of it (stage two, a polish of stage
//! one's result: no bend search, no restarts).
OptimizerOptions share_of(const OptimizerOptions& o, double share, bool first) {
    OptimizerOptions out = o;
    if (!first) { out.restarts = 0; out.global_starts = 0; }
    // A budget stays a budget in both stages (0 would mean none).
    const long evals = o.maxeval > 0 ? std::max<long>(1, static_cast<long>(o.maxeval * share)) : 0;
    out.maxeval = first ? evals : (o.maxeval > 0 ? std::max<long>(1, o.maxeval - evals) : 0);
    out.maxtime = first ? o.maxtime * share : o.maxtime - o.maxtime * share;
    return out;
}

//! Stage two's budget: what is left of the evaluations, and of the time since `t0` (what stage one took
//! beyond its share comes off stage two's, down to a token of it, so that the whole stays in budget).
OptimizerOptions rest_of(const OptimizerOptions& o, double share, std::chrono::steady_clock::time_point t0) {
    OptimizerOptions out = share_of(o, share, false);
    if (o.maxtime > 0) {
        const double used = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        out.maxtime = std::max(0.01 * out.maxtime, o.maxtime - used);
    }
    return out;
}

//! An NLopt method, coarse-to-fine when options.coarse_density asks for it.
OptimizerResult nlopt_coarse_to_fine(const Problem& problem, const OptimizerOptions& options, const Eigen::VectorXd& x0,
                                     double cubic_length, const ProgressCallback& progress) {
    const int coarse = options.coarse_density;
    if (coarse <= 0 || coarse >= problem.options().density)
        return detail::nlopt_optimize(problem, options, x0, cubic_length, progress);
    // Stage 1: the same problem sampled coarsely (cheaper evaluations, the same optimum to within the
    // chord error); stage 2: polish at the requested density.
    ProblemOptions po = problem.options();
    po.density = coarse;
    const auto t0 = std::chrono::steady_clock::now();
    const Problem rough(problem.robot(), problem.targets(), po);
    OptimizerResult first = detail::nlopt_optimize(rough, share_of(options, options.coarse_share, true), x0,
                                                   cubic_length, progress);
    if (first.status == Status::Interrupted) return first;
    const std::string stage = "coarse (density " + std::to_string(coarse) + ")";
    const OptimizerOptions rest = rest_of(options, options.coarse_share, t0);
    if (options.maxtime > 0 && rest.maxtime <= 0.01 * (options.maxtime - options.maxtime * options.coarse_share)) {
        // Stage one took the whole time (very many segments): its nodes are the result.
        first.message = stage + ": " + first.message + "; fine: skipped, no time left";
        return first;
    }
    OptimizerResult second = detail::nlopt_optimize(problem, rest, first.x, cubic_length, progress);
    return chain(std::move(first), std::move(second), stage, "fine");
}

}  // namespace

int thread_count(int requested) { return detail::thread_count(requested); }

OptimizerOptions recommended_optimizer_options() {
    OptimizerOptions o;
    o.method = "nlopt:LD_LBFGS";
    o.global_starts = 16;
    o.bend_modes = 1;
    o.bend_evals = 100;
    o.screen_evals = 300;
    o.restart_sigma = 30.0 * kRadPerDeg;
    o.coarse_density = 24;
    o.coarse_share = 0.85;
    o.vector_storage = 120;
    return o;
}

OptimizerResult optimize(const Problem& problem, const OptimizerOptions& options, const Eigen::VectorXd& x0_in,
                         double cubic_length, const ProgressCallback& progress) {
    Eigen::VectorXd x0 = x0_in.size() ? x0_in : problem.initial_nodes();
    if (x0.size() != problem.num_variables())
        throw Error("optimize: start has " + std::to_string(x0.size()) + " variables, the problem " +
                    std::to_string(problem.num_variables()));
    if (!x0.allFinite()) throw Error("optimize: start must be finite");
    if (options.iterations < 0) throw Error("iterations must be >= 0, got " + std::to_string(options.iterations), "iterations");
    if (options.maxeval < 0) throw Error("maxeval must be >= 0", "maxeval");
    if (!(options.maxtime >= 0.0)) throw Error("maxtime must be >= 0", "maxtime");
    if (!(options.ftol_rel >= 0.0)) throw Error("ftol_rel must be >= 0", "ftol_rel");
    if (!(options.xtol_rel >= 0.0)) throw Error("xtol_rel must be >= 0", "xtol_rel");
    if (options.restarts < 0) throw Error("restarts must be >= 0", "restarts");
    if (options.vector_storage < 0) throw Error("vector_storage must be >= 0", "vector_storage");
    if (options.screen_evals < 1) throw Error("screen_evals must be >= 1", "screen_evals");
    if (options.global_starts < 0) throw Error("global_starts must be >= 0", "global_starts");
    if (options.bend_modes < 1 || options.bend_modes > 64) throw Error("bend_modes must be in 1..64", "bend_modes");
    if (options.bend_evals < 1) throw Error("bend_evals must be >= 1", "bend_evals");
    if (!(options.restart_sigma >= 0.0)) throw Error("restart_sigma must be >= 0", "restart_sigma");
    // The start is clipped into the node box.
    x0 = x0.cwiseMax(problem.lower_bounds()).cwiseMin(problem.upper_bounds());
    const auto t0 = std::chrono::steady_clock::now();
    OptimizerResult out;
    if (options.method == "anneal") {
        out = detail::anneal(problem, options, x0, cubic_length, progress);
    } else if (options.method.rfind("nlopt:", 0) == 0) {
        if (options.coarse_density < 0) throw Error("coarse_density must be >= 0", "coarse_density");
        if (!(options.coarse_share > 0.0 && options.coarse_share < 1.0)) throw Error("coarse_share must be in (0, 1)", "coarse_share");
        if (problem.options().shape == PathShape::Global && options.global_starts > 0) {
            // The global shape couples every node; its bend search runs on the per-segment problem
            // (independent segments, the same stations), whose result starts the global problem.
            ProblemOptions po = problem.options();
            po.shape = PathShape::PerSegment;
            const Problem segments(problem.robot(), problem.targets(), po);
            const auto t_warm = std::chrono::steady_clock::now();
            OptimizerResult first = nlopt_coarse_to_fine(segments, share_of(options, kWarmStartShare, true), x0,
                                                         cubic_length, progress);
            if (first.status == Status::Interrupted) {
                out = std::move(first);
            } else {
                OptimizerResult second = nlopt_coarse_to_fine(problem, rest_of(options, kWarmStartShare, t_warm),
                                                              first.x, cubic_length, progress);
                out = chain(std::move(first), std::move(second), "per-segment warm start", "global");
            }
        } else {
            out = nlopt_coarse_to_fine(problem, options, x0, cubic_length, progress);
        }
    } else {
        throw Error("unknown method '" + options.method + "' (expected anneal or nlopt:<ALGORITHM>, e.g. nlopt:LD_LBFGS)",
                    "method");
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // Every term at the result and at the start (reports), the segments side by side.
    const int pieces = problem.options().shape == PathShape::PerSegment ? problem.num_segments() : 1;
    detail::ThreadPool pool(std::min(detail::thread_count(options.threads), pieces));
    std::vector<std::unique_ptr<detail::Workspace>> ws;
    for (int w = 0; w < pool.size(); ++w) {
        ws.push_back(problem.make_workspace());
        ws.back()->report_all = true;
    }
    Eigen::VectorXd none;
    out.best = problem.evaluate(out.x, none, false, ws, pool);
    out.initial = problem.evaluate(x0, none, false, ws, pool);
    return out;
}

}  // namespace pathopt
