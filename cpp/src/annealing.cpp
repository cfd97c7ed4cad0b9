// Simulated annealing on the nodes, as the paper describes it (Cristoiu et al. 2025, Sect. 2):
// every iteration perturbs every node by a Gaussian of sigma(t) = delta0 + (delta_min - delta0) t / T,
// Metropolis acceptance against the current point with temperature tau(t) = tau0 (1 - t / T),
// the best point so far is kept. Iteration 0 is the start itself (the paper's Table 8, row 0).
#include <algorithm>
#include <cmath>

#include "pathopt/error.hpp"
#include "pathopt/optimizer.hpp"
#include "normal.hpp"
#include "thread_pool.hpp"

namespace pathopt {

using detail::Normal;
using detail::ThreadPool;
using detail::Workspace;

OptimizerResult detail::anneal(const Problem& problem, const OptimizerOptions& o, const Eigen::VectorXd& x0,
                               double cubic_length, const ProgressCallback& progress) {
    if (!(o.delta0 >= 0.0)) throw Error("delta0 must be >= 0", "delta0");
    if (!(o.delta_min >= 0.0)) throw Error("delta_min must be >= 0", "delta_min");
    if (!(o.temperature >= 0.0)) throw Error("temperature must be >= 0", "temperature");
    const Eigen::VectorXd lo = problem.lower_bounds(), hi = problem.upper_bounds();
    // Every iteration evaluates the whole path; its segments are evaluated side by side.
    const int pieces = problem.options().shape == PathShape::PerSegment ? problem.num_segments() : 1;
    ThreadPool pool(std::min(detail::thread_count(o.threads), pieces));
    std::vector<std::unique_ptr<Workspace>> ws;
    for (int w = 0; w < pool.size(); ++w) ws.push_back(problem.make_workspace());
    Eigen::VectorXd none;
    Normal normal(o.seed);
    OptimizerResult out;
    Eigen::VectorXd x = x0, cand(x0.size());
    Evaluation cur = problem.evaluate(x, none, false, ws, pool);
    Evaluation best = cur;
    out.x = x;
    out.evaluations = 1;
    out.history.push_back({0, o.delta0, cur.J, cur.length, cur.regularization, true,
                           cubic_length > 0 && cur.length < cubic_length});
    const int T = o.iterations;
    for (int t = 1; t <= T; ++t) {
        const double frac = static_cast<double>(t) / T;
        const double delta = o.delta0 + (o.delta_min - o.delta0) * frac;
        for (Eigen::Index i = 0; i < x.size(); ++i) cand[i] = std::min(hi[i], std::max(lo[i], x[i] + delta * normal()));
        const Evaluation ev = problem.evaluate(cand, none, false, ws, pool);
        ++out.evaluations;
        const double tau = o.temperature * (1.0 - frac);
        const double dJ = ev.J - cur.J;
        // The uniform is drawn every iteration, so the random stream does not depend on the outcomes.
        const double u = normal.uniform();
        const bool accept = dJ < 0.0 || (tau > 0.0 && u < std::exp(-dJ / tau));
        if (accept) { x = cand; cur = ev; }
        if (ev.J < best.J) { best = ev; out.x = cand; }
        out.history.push_back({t, delta, ev.J, ev.length, ev.regularization, accept,
                               cubic_length > 0 && ev.length < cubic_length});
        if (progress && !progress(t, best.J, best.length)) {
            out.status = Status::Interrupted;
            out.message = "interrupted after " + std::to_string(t) + " iterations";
            return out;
        }
    }
    out.status = Status::Finished;
    out.message = std::to_string(T) + " iterations";
    return out;
}

}  // namespace pathopt
