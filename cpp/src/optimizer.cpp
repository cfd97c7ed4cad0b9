#include "pathopt/optimizer.hpp"

#include <algorithm>
#include <chrono>

#include "pathopt/error.hpp"

namespace pathopt {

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

OptimizerResult optimize(const Problem& problem, const OptimizerOptions& options, const Eigen::VectorXd& x0_in,
                         double cubic_length, const ProgressCallback& progress) {
    Eigen::VectorXd x0 = x0_in.size() ? x0_in : problem.initial_nodes();
    if (x0.size() != problem.num_variables())
        throw Error("optimize: start has " + std::to_string(x0.size()) + " variables, the problem " +
                    std::to_string(problem.num_variables()));
    if (!x0.allFinite()) throw Error("optimize: start must be finite");
    if (options.iterations < 0) throw Error("iterations must be >= 0, got " + std::to_string(options.iterations));
    if (options.maxeval < 0) throw Error("maxeval must be >= 0");
    if (!(options.maxtime >= 0.0)) throw Error("maxtime must be >= 0");
    if (!(options.ftol_rel >= 0.0) || !(options.xtol_rel >= 0.0)) throw Error("ftol_rel and xtol_rel must be >= 0");
    if (options.restarts < 0) throw Error("restarts must be >= 0");
    if (options.vector_storage < 0) throw Error("vector_storage must be >= 0");
    if (options.screen_evals < 1) throw Error("screen_evals must be >= 1");
    if (options.global_starts < 0) throw Error("global_starts must be >= 0");
    if (options.bend_modes < 1 || options.bend_modes > 64) throw Error("bend_modes must be in 1..64");
    if (options.bend_evals < 1) throw Error("bend_evals must be >= 1");
    if (!(options.restart_sigma >= 0.0)) throw Error("restart_sigma must be >= 0");
    // The start is clipped into the node box.
    x0 = x0.cwiseMax(problem.lower_bounds()).cwiseMin(problem.upper_bounds());
    const auto t0 = std::chrono::steady_clock::now();
    OptimizerResult out;
    if (options.method == "anneal") {
        out = detail::anneal(problem, options, x0, cubic_length, progress);
    } else if (options.method.rfind("nlopt:", 0) == 0) {
        const int coarse = options.coarse_density;
        if (coarse < 0) throw Error("coarse_density must be >= 0");
        if (!(options.coarse_share > 0.0 && options.coarse_share < 1.0)) throw Error("coarse_share must be in (0, 1)");
        if (coarse > 0 && coarse < problem.options().density) {
            // Stage 1: the same problem sampled coarsely (cheaper evaluations, the same optimum to
            // within the chord error); stage 2: polish at the requested density.
            ProblemOptions po = problem.options();
            po.density = coarse;
            const Problem rough(problem.robot(), problem.targets(), po);
            OptimizerOptions o1 = options, o2 = options;
            o1.maxeval = static_cast<long>(options.maxeval * options.coarse_share);
            o1.maxtime = options.maxtime * options.coarse_share;
            o2.maxeval = options.maxeval - o1.maxeval;
            o2.maxtime = options.maxtime - o1.maxtime;
            o2.restarts = 0;
            o2.global_starts = 0;
            OptimizerResult first = detail::nlopt_optimize(rough, o1, x0, cubic_length, progress);
            if (first.status == Status::Interrupted) {
                out = std::move(first);
            } else {
                out = detail::nlopt_optimize(problem, o2, first.x, cubic_length, progress);
                out.evaluations += first.evaluations;
                first.history.insert(first.history.end(), out.history.begin(), out.history.end());
                out.history = std::move(first.history);
                out.message = "coarse (density " + std::to_string(coarse) + "): " + first.message +
                              "; fine: " + out.message;
            }
        } else {
            out = detail::nlopt_optimize(problem, options, x0, cubic_length, progress);
        }
    } else {
        throw Error("unknown method '" + options.method + "' (expected anneal or nlopt:<ALGORITHM>, e.g. nlopt:LD_LBFGS)");
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.best = problem.evaluate(out.x);
    out.initial = problem.evaluate(x0);
    return out;
}

}  // namespace pathopt
