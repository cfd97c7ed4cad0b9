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

#include "pathopt/problem.hpp"

namespace pathopt {

//! One objective evaluation (and one with its gradient) at the initial nodes, hot path (workspace
//! reused), against the same work through KDL: FK of the same samples with ChainFkSolverPos_recursive
//! and chord sum; Jacobians with ChainJntToJacSolver.
struct ObjectiveBench {
    double eval_ms = 0.0;      //!< J [ms], best of the repeats
    double grad_ms = 0.0;      //!< J and dJ/dx [ms]
    double kdl_eval_ms = 0.0;  //!< FK + chords through KDL [ms]
    double kdl_grad_ms = 0.0;  //!< FK + Jacobians through KDL [ms]
    long samples = 0;          //!< TCP positions per evaluation
    double J = 0.0;            //!< objective at the initial nodes [m]
    double kdl_length = 0.0;   //!< length measured through KDL [m]
};
ObjectiveBench bench_objective(const Problem& problem, int repeats);

}  // namespace pathopt
