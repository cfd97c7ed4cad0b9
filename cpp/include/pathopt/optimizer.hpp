#pragma once
//! \file optimizer.hpp Optimisers behind one interface, chosen by name: "anneal" or "nlopt:<ALGORITHM>".

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pathopt/problem.hpp"

namespace pathopt {

//! How a search ended.
enum class Status {
    Finished,     //!< the method's own stopping rule was met (iterations done, tolerance reached)
    MaxEval,      //!< stopped at the evaluation budget
    MaxTime,      //!< stopped at the time budget
    Interrupted,  //!< the progress callback asked to stop; the best point so far is returned
    Failed,       //!< the method reported a failure; the best point seen is still returned
};
std::string to_string(Status status);

//! Options of every method; each method reads the fields that concern it.
struct OptimizerOptions {
    std::string method = "nlopt:LD_LBFGS";  //!< "anneal" or "nlopt:<NLopt algorithm name>"
    std::uint64_t seed = 1;                 //!< RNG seed (annealing moves, bend starts, restarts, nlopt::srand) [-]
    //! Threads: the segments of a decomposed PerSegment problem are optimised side by side, annealing
    //! evaluates them side by side; 0 = one per core. Results do not depend on it (with a time budget
    //! each part gets its share of the wall time, so more threads give each part more time) [-].
    int threads = 0;
    // annealing (the paper's method)
    int iterations = 100;          //!< annealing iterations T [-]
    double delta0 = 5.0 * kRadPerDeg;     //!< initial perturbation sigma delta_0 [rad]
    double delta_min = 0.1 * kRadPerDeg;  //!< final perturbation sigma delta_min [rad]
    double temperature = 1e-3;     //!< initial Metropolis temperature, decreasing linearly to 0 [m]
    // NLopt stopping rules (0 = unset)
    long maxeval = 0;              //!< evaluation budget [-]
    double maxtime = 0.0;          //!< time budget [s]
    double ftol_rel = 0.0;         //!< relative tolerance on J [-]
    double xtol_rel = 0.0;         //!< relative tolerance on x [-]
    //! Gradients kept by NLopt's quasi-Newton methods (LD_LBFGS, LD_TNEWTON*, LD_VAR*); 0 = NLopt's own
    //! default, which for small problems keeps every gradient and makes each step O(iterations) [-].
    int vector_storage = 0;
    //! PerSegment problems: optimise each segment as its own problem (they are independent) [-].
    bool decompose = true;
    // Beyond one basin (NLopt methods; per segment when decomposed). Candidate starts, each screened for
    // screen_evals evaluations (a quarter of the part's time for all of them): the initial nodes first,
    // the best point of the bend search (which may use another quarter), the restarts. Then only the best
    // point found is polished with the rest of the part's budget.
    //! Bend search: up to this many seeded starts of a local search over smooth bends of the initial nodes,
    //! zero at the targets: node k moves, in joint j, by sum_{m=1..bend_modes} a_mj sin(m pi u_k),
    //! u_k = (k + 1) / (nodes + 1), start a_mj ~ N(0, restart_sigma^2) / m; a search of bend_modes * dof
    //! variables per segment, amplitudes within +-180 deg, run by the method itself; 0 = off. A global
    //! (GN_*) method instead searches the bend space once with half of the budget, then the node box.
    //! A part's bend search gets a quarter of its budget (evaluations, or its time at the measured cost of
    //! an evaluation), as many starts of bend_evals as that holds up to global_starts, and none when that is
    //! fewer than two: a small budget goes to the straight start [-].
    int global_starts = 0;
    int bend_modes = 1;            //!< sine modes of the bend search [-]
    int bend_evals = 100;          //!< evaluations of each bend-search start [-]
    //! Random restarts: smooth bends with three modes, in mirrored pairs (x0 + d, x0 - d) [-].
    int restarts = 0;
    double restart_sigma = 0.5;    //!< sigma of the bend amplitudes a_mj [rad]
    int screen_evals = 300;        //!< evaluations of each candidate before the best is polished [-]
    //! Coarse-to-fine (NLopt methods): first search at this evaluation density, then polish at the
    //! problem's own density; 0 = off [samples per station interval].
    int coarse_density = 0;
    //! Share of maxeval / maxtime the coarse stage may use [-].
    double coarse_share = 0.7;
};

//! One row of the iteration history (the paper's Tables 8-9).
struct HistoryEntry {
    long iteration = 0;     //!< iteration (annealing) or evaluation (NLopt) [-]
    double delta = 0.0;     //!< perturbation sigma (annealing), 0 otherwise [rad]
    double J = 0.0;         //!< objective of this candidate [m]
    double length = 0.0;    //!< its TCP length [m]
    double regularization = 0.0;  //!< its R [rad^2]
    bool accepted = false;  //!< accepted by the Metropolis rule (annealing); improved the best (NLopt)
    bool shorter = false;   //!< shorter than the cubic-spline baseline
};

struct OptimizerResult {
    Eigen::VectorXd x;              //!< best nodes [rad]
    Evaluation best;                //!< every term at x (travel and smoothness included)
    Evaluation initial;             //!< every term at the initial nodes
    Status status = Status::Finished;
    std::string message;            //!< what the method said
    long evaluations = 0;           //!< objective evaluations [-]
    double seconds = 0.0;           //!< wall time [s]
    std::vector<HistoryEntry> history;
};

//! Called now and then with (iteration (annealing) or evaluations so far (NLopt), best J so far [m], its
//! length [m]); return false to stop. Always called from the thread that called optimize(): after every
//! annealing iteration and every evaluation of a one-thread NLopt search, every 10 ms while an NLopt
//! search's segments run on more threads.
using ProgressCallback = std::function<bool(long iteration, double J, double length)>;

//! What the CLI and Python use: L-BFGS with the bend search (up to 16 starts, 1 mode, sigma 30 deg, 100
//! evaluations each, 300 to screen), coarse-to-fine (density 24, 85 % of the budget), 120 gradients
//! kept, one thread per core. The plain defaults of OptimizerOptions are a single local search.
OptimizerOptions recommended_optimizer_options();

//! The threads OptimizerOptions::threads asks for: itself, or for 0 one per core [-].
int thread_count(int requested = 0);

//! The NLopt algorithm names pathopt accepts after "nlopt:".
std::vector<std::string> nlopt_algorithm_names();

//! Runs the method named in options.method from x0 (empty: the problem's initial nodes).
//! `cubic_length` [m] marks history rows as shorter than the cubic baseline (0: not marked).
OptimizerResult optimize(const Problem& problem, const OptimizerOptions& options,
                         const Eigen::VectorXd& x0 = Eigen::VectorXd(), double cubic_length = 0.0,
                         const ProgressCallback& progress = {});

namespace detail {
OptimizerResult anneal(const Problem& problem, const OptimizerOptions& options, const Eigen::VectorXd& x0,
                       double cubic_length, const ProgressCallback& progress);
OptimizerResult nlopt_optimize(const Problem& problem, const OptimizerOptions& options, const Eigen::VectorXd& x0,
                               double cubic_length, const ProgressCallback& progress);
}  // namespace detail

}  // namespace pathopt
