#pragma once
//! \file bench.hpp In-process benchmarks: the fast path against KDL on the same work.

#include <cstdint>

#include "pathopt/robot.hpp"

namespace pathopt {

//! Timings of one benchmark: fast path against a baseline, on identical inputs, same run.
struct BenchResult {
    double fast_ns = 0.0;      //!< per item, best of the repeats [ns]
    double baseline_ns = 0.0;  //!< per item, best of the repeats [ns]
    double ratio = 0.0;        //!< baseline_ns / fast_ns [-]
    double max_abs_diff = 0.0; //!< largest disagreement between the two [m]
    long items = 0;            //!< items per repeat
};

//! Batch TCP positions of `samples` random configurations inside the limits (seeded):
//! Robot::tcp_positions against KDL's ChainFkSolverPos_recursive.
BenchResult bench_fk(const Robot& robot, long samples, int repeats, std::uint64_t seed);

}  // namespace pathopt
