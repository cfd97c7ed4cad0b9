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

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

namespace pathopt {

ObjectiveBench bench_objective(const Problem& problem, int repeats) {
    if (repeats < 1) throw Error("bench_objective: repeats must be positive");
    using clock = std::chrono::steady_clock;
    auto ms = [](clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
    const Eigen::VectorXd x = problem.initial_nodes();
    auto ws = problem.make_workspace();
    Eigen::VectorXd grad(problem.num_variables()), none;
    ObjectiveBench out;
    out.samples = problem.samples_per_evaluation();
    out.eval_ms = out.grad_ms = out.kdl_eval_ms = out.kdl_grad_ms = std::numeric_limits<double>::infinity();
    const RowMatrixXd Q = problem.samples(x);
    const Robot& robot = problem.robot();
    KDL::ChainFkSolverPos_recursive fk(robot.chain());
    KDL::ChainJntToJacSolver jac_solver(robot.chain());
    KDL::JntArray jq(robot.dof());
    KDL::Frame f;
    KDL::Jacobian jac(robot.dof());
    for (int r = 0; r < repeats; ++r) {
        auto t0 = clock::now();
        out.J = problem.evaluate(x, none, false, *ws).J;
        auto t1 = clock::now();
        problem.evaluate(x, grad, true, *ws);
        auto t2 = clock::now();
        double len = 0.0;
        KDL::Vector prev;
        for (Eigen::Index i = 0; i < Q.rows(); ++i) {
            jq.data = Q.row(i).transpose();
            fk.JntToCart(jq, f);
            if (i > 0) len += (f.p - prev).Norm();
            prev = f.p;
        }
        auto t3 = clock::now();
        for (Eigen::Index i = 0; i < Q.rows(); ++i) {
            jq.data = Q.row(i).transpose();
            fk.JntToCart(jq, f);
            jac_solver.JntToJac(jq, jac);
        }
        auto t4 = clock::now();
        out.kdl_length = len;
        out.eval_ms = std::min(out.eval_ms, ms(t1 - t0));
        out.grad_ms = std::min(out.grad_ms, ms(t2 - t1));
        out.kdl_eval_ms = std::min(out.kdl_eval_ms, ms(t3 - t2));
        out.kdl_grad_ms = std::min(out.kdl_grad_ms, ms(t4 - t3));
    }
    return out;
}

}  // namespace pathopt
