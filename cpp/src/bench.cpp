#include "pathopt/bench.hpp"

#include <chrono>
#include <limits>
#include <random>

#include "pathopt/error.hpp"

namespace pathopt {

BenchResult bench_fk(const Robot& robot, long samples, int repeats, std::uint64_t seed) {
    if (samples < 1 || repeats < 1) throw Error("bench_fk: samples and repeats must be positive");
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    RowMatrixXd Q(samples, robot.dof());
    for (long i = 0; i < samples; ++i)
        for (int j = 0; j < robot.dof(); ++j)
            Q(i, j) = robot.lower()[j] + unit(rng) * (robot.upper()[j] - robot.lower()[j]);
    RowMatrixX3d fast(samples, 3), kdl(samples, 3);
    using clock = std::chrono::steady_clock;
    double best_fast = std::numeric_limits<double>::infinity(), best_kdl = best_fast;
    for (int r = 0; r < repeats; ++r) {
        auto t0 = clock::now();
        robot.tcp_positions(Q, fast);
        auto t1 = clock::now();
        robot.tcp_positions_kdl(Q, kdl);
        auto t2 = clock::now();
        best_fast = std::min(best_fast, std::chrono::duration<double, std::nano>(t1 - t0).count());
        best_kdl = std::min(best_kdl, std::chrono::duration<double, std::nano>(t2 - t1).count());
    }
    BenchResult out;
    out.items = samples;
    out.fast_ns = best_fast / samples;
    out.baseline_ns = best_kdl / samples;
    out.ratio = out.baseline_ns / out.fast_ns;
    out.max_abs_diff = (fast - kdl).cwiseAbs().maxCoeff();
    return out;
}

}  // namespace pathopt
