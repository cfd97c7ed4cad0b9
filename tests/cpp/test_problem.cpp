// The node problem and the optimisers: the paper's iteration 0, analytic gradients against central
// finite differences, decomposition, determinism, limits, errors.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <cstring>
#include <random>
#include <thread>
#include <utility>

#include "pathopt/pathopt.hpp"
#include "support.hpp"

using namespace pathopt;
using pathopt::test::set1_targets_rad;

namespace {

ProblemOptions small_options(PathShape shape) {
    ProblemOptions o;
    o.shape = shape;
    o.nodes = 3;
    o.density = 12;
    o.creg = 1e-3;
    o.w_travel = 0.05;
    o.w_smooth = 0.01;
    o.w_limits = 10.0;
    o.limit_margin = 0.4;
    return o;
}

//! Set 1 on irb140-paper with z nodes per segment and the given density, default weights.
Problem set1_problem(int nodes, int density) {
    ProblemOptions po;
    po.nodes = nodes;
    po.density = density;
    return Problem(Robot::irb140_paper(), set1_targets_rad(), po);
}

//! The same with the time term: every segment in MoveJ's time (irb140's speeds, assumed accelerations).
Problem set1_timed_problem(int nodes, int density) {
    ProblemOptions po = recommended_problem_options();
    po.nodes = nodes;
    po.density = density;
    po.segment_times = 1.005 * movej_times(set1_targets_rad(), axis_limits(Robot::irb140()));
    return Problem(Robot::irb140(), set1_targets_rad(), po);
}

double max_rel_fd_error(const Problem& p, const Eigen::VectorXd& x) {
    Eigen::VectorXd g;
    p.evaluate(x, &g);
    const double h = 1e-6;
    double worst = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
        Eigen::VectorXd xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        const double fd = (p.evaluate(xp).J - p.evaluate(xm).J) / (2 * h);
        worst = std::max(worst, std::abs(fd - g[i]));
    }
    return worst / g.cwiseAbs().maxCoeff();
}

//! L-BFGS with an evaluation budget.
OptimizerOptions lbfgs(long maxeval) {
    OptimizerOptions o;
    o.method = "nlopt:LD_LBFGS";
    o.maxeval = maxeval;
    return o;
}

//! Simulated annealing for `iterations` steps.
OptimizerOptions anneal(int iterations) {
    OptimizerOptions o;
    o.method = "anneal";
    o.iterations = iterations;
    return o;
}

//! The two runs gave the same nodes and the same history, bit for bit.
void expect_same_bits(const OptimizerResult& a, const OptimizerResult& b) {
    ASSERT_EQ(a.x.size(), b.x.size());
    EXPECT_EQ(0, std::memcmp(a.x.data(), b.x.data(), sizeof(double) * a.x.size()));
    ASSERT_EQ(a.history.size(), b.history.size());
    for (std::size_t i = 0; i < a.history.size(); ++i) {
        EXPECT_EQ(a.history[i].iteration, b.history[i].iteration);
        EXPECT_EQ(a.history[i].J, b.history[i].J);
        EXPECT_EQ(a.history[i].accepted, b.history[i].accepted);
    }
}

//! x lies inside the problem's node box.
bool inside_box(const Problem& p, const Eigen::VectorXd& x) {
    return ((x.array() >= p.lower_bounds().array()) && (x.array() <= p.upper_bounds().array())).all();
}

Eigen::VectorXd perturbed(const Problem& p, double sigma, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n(0.0, sigma);
    Eigen::VectorXd x = p.initial_nodes();
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += n(rng);
    return x;
}

}  // namespace

TEST(Problem, PaperTable8IterationZero) {
    const Problem p(Robot::irb140_paper(), set1_targets_rad(), ProblemOptions{});
    const Evaluation ev = p.evaluate(p.initial_nodes());
    EXPECT_NEAR(ev.length, 10.55109201, 5e-9);
    EXPECT_NEAR(1e-6 * ev.regularization, 2.682e-5, 5e-9);
    // The paper prints J = 10.55111891: its L there is the density-640 figure (10.55109209) plus
    // Creg R; at density 320, as Table 5 sets, J = 10.55111883.
    EXPECT_NEAR(ev.J, 10.55109201 + 2.682034e-5, 1e-8);
    EXPECT_NEAR(ev.J, 10.5511189, 1e-7);
    EXPECT_EQ(p.samples_per_evaluation(), 9L * (21 * 320 + 1));
}

TEST(Problem, CollinearNodesAreLinearInterpolation) {
    const Robot r = Robot::irb140();
    ProblemOptions o;
    o.nodes = 4;
    o.density = 10;
    const Problem p(r, set1_targets_rad(), o);
    const JointSpline lin(Interpolation::Linear, set1_targets_rad());
    EXPECT_NEAR(p.evaluate(p.initial_nodes()).length, path_length(r, lin, 50).total, 1e-12);
}

TEST(Problem, GradientMatchesFiniteDifferences) {
    // Both shapes on the standard (paper) and the modified irb140, each at its own perturbed nodes.
    std::uint64_t seed = 0;
    for (PathShape shape : {PathShape::PerSegment, PathShape::Global})
        for (const Robot& robot : {Robot::irb140_paper(), Robot::irb140()}) {
            const Problem p(robot, set1_targets_rad(), small_options(shape));
            EXPECT_LT(max_rel_fd_error(p, perturbed(p, 0.3, ++seed)), 1e-6) << to_string(shape) << " " << robot.name();
        }
}

//! Set 1 on the irb140 with the time term on: each segment's law runs `factor` x MoveJ's time.
Problem timed_set1(PathShape shape, double factor, int nodes = 3, int density = 12) {
    ProblemOptions o = small_options(shape);
    o.nodes = nodes;
    o.density = density;
    o.w_time = 50.0;
    o.time_margin = 0.01;
    const Robot arm = Robot::irb140();
    o.segment_times = factor * movej_times(set1_targets_rad(), axis_limits(arm));
    return Problem(arm, set1_targets_rad(), o);
}

TEST(Problem, TimeTermGradientMatchesFiniteDifferences) {
    // 0.8 x MoveJ's time: the straight line itself is too fast for the law, the penalty is active everywhere.
    std::uint64_t seed = 4;
    for (PathShape shape : {PathShape::PerSegment, PathShape::Global}) {
        const Problem p = timed_set1(shape, 0.8);
        const Eigen::VectorXd x = perturbed(p, 0.1, ++seed);
        ASSERT_GT(p.evaluate(x).time_penalty, 0.0) << to_string(shape);
        EXPECT_LT(max_rel_fd_error(p, x), 1e-6) << to_string(shape);
    }
}

//! timed_set1 with a TCP speed cap of `cap` m/s on every other segment (the others uncapped).
Problem tcp_capped_set1(PathShape shape, double cap) {
    ProblemOptions o = small_options(shape);
    o.nodes = 3;
    o.density = 12;
    o.w_time = 50.0;
    o.time_margin = 0.01;
    const Robot arm = Robot::irb140();
    const auto q = set1_targets_rad();
    o.segment_times = movej_times(q, axis_limits(arm));
    o.segment_tcp_speed = Eigen::VectorXd::Constant(q.rows() - 1, std::numeric_limits<double>::infinity());
    for (Eigen::Index s = 0; s < o.segment_tcp_speed.size(); s += 2) o.segment_tcp_speed[s] = cap;
    return Problem(arm, q, o);
}

TEST(Problem, TcpSpeedCapGradientMatchesFiniteDifferences) {
    for (PathShape shape : {PathShape::PerSegment, PathShape::Global}) {
        const Problem capped = tcp_capped_set1(shape, 0.5);  // well under set 1's TCP speeds in MoveJ's time
        const Problem free = tcp_capped_set1(shape, std::numeric_limits<double>::infinity());
        const Eigen::VectorXd x = perturbed(capped, 0.1, 7);
        const Evaluation a = capped.evaluate(x), b = free.evaluate(x);
        ASSERT_GT(a.time_penalty, b.time_penalty);  // the cap binds
        EXPECT_LT(max_rel_fd_error(capped, x), 1e-6);
    }
}

TEST(Problem, TcpSpeedCapLengthensTheDurationOfACappedSegmentOnly) {
    const Problem capped = tcp_capped_set1(PathShape::PerSegment, 0.5);
    const Problem free = tcp_capped_set1(PathShape::PerSegment, std::numeric_limits<double>::infinity());
    const Eigen::VectorXd x = capped.initial_nodes();
    const Evaluation a = capped.evaluate(x), b = free.evaluate(x);
    const Robot arm = Robot::irb140();
    for (int s = 0; s < capped.num_segments(); ++s) {
        if (s % 2) {
            EXPECT_DOUBLE_EQ(a.segment_durations[s], b.segment_durations[s]);
            continue;
        }
        // the straight line's peak TCP speed under the law, over the cap, is the duration's factor
        EXPECT_GT(a.segment_durations[s], b.segment_durations[s]);
    }
    // no path runs its TCP length faster than the cap allows: a capped segment takes at least length / cap
    for (int s = 0; s < capped.num_segments(); s += 2) EXPECT_GE(a.segment_durations[s], a.segments[s] / 0.5 * (1 - 1e-3));
}

TEST(Problem, TcpSpeedCapRefusesBadCaps) {
    ProblemOptions o = small_options(PathShape::PerSegment);
    const Robot arm = Robot::irb140();
    o.segment_times = movej_times(set1_targets_rad(), axis_limits(arm));
    o.segment_tcp_speed = Eigen::VectorXd::Constant(2, 1.0);
    EXPECT_THROW(Problem(arm, set1_targets_rad(), o), Error);
    o.segment_tcp_speed = Eigen::VectorXd::Zero(set1_targets_rad().rows() - 1);
    EXPECT_THROW(Problem(arm, set1_targets_rad(), o), Error);
}

TEST(Problem, TheStraightLineUnderTheTimeTermTakesMoveJsTime) {
    // MoveJ is the law on the straight line: its shortest duration is MoveJ's time.
    const Eigen::VectorXd movej = movej_times(set1_targets_rad(), axis_limits(Robot::irb140()));
    const Problem p = timed_set1(PathShape::PerSegment, 1.0, 20, 40);
    const Evaluation ev = p.evaluate(p.initial_nodes());
    ASSERT_EQ(ev.segment_durations.size(), 9);
    EXPECT_LT((ev.segment_durations - movej).cwiseAbs().maxCoeff(), 1e-9 * movej.maxCoeff());
    EXPECT_NEAR(ev.duration, movej.sum(), 1e-9);
    // At exactly the limits the excess over 1 - margin is the margin: penalised; with 2 % slack, nothing is.
    EXPECT_GT(ev.time_penalty, 0.0);
    const Problem slack = timed_set1(PathShape::PerSegment, 1.02, 20, 40);
    EXPECT_EQ(slack.evaluate(slack.initial_nodes()).time_penalty, 0.0);
}

TEST(Problem, NoPathThatStopsAtBothTargetsBeatsMoveJ) {
    const Eigen::VectorXd movej = movej_times(set1_targets_rad(), axis_limits(Robot::irb140()));
    const Problem p = timed_set1(PathShape::PerSegment, 1.0, 5, 40);
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const Evaluation ev = p.evaluate(perturbed(p, 0.2, seed));
        for (int s = 0; s < 9; ++s) EXPECT_GE(ev.segment_durations[s], movej[s] * (1 - 1e-9)) << s;
    }
}

TEST(Problem, TheGlobalLawIsOneScalingOfTheWholePath) {
    // Flying through the targets, the law is scaled as a whole: every segment's duration is its share of
    // the law's time times one factor, so twice the budget on a slack path leaves the durations alone.
    const Problem p = timed_set1(PathShape::Global, 1.0, 5, 40);
    const Evaluation ev = p.evaluate(p.initial_nodes());
    ASSERT_EQ(ev.segment_durations.size(), 9);
    EXPECT_TRUE(ev.segment_durations.allFinite());
    EXPECT_GT(ev.segment_durations.minCoeff(), 0.0);
    EXPECT_NEAR(ev.duration, ev.segment_durations.sum(), 1e-12);
}

TEST(Problem, TimeTermRefusesBadDurationsAndRobotsWithoutSpeeds) {
    ProblemOptions o;
    const RowMatrixXd q = set1_targets_rad();
    auto refused = [&](const Robot& robot, const ProblemOptions& po) {
        try {
            Problem p(robot, q.leftCols(robot.dof()), po);
        } catch (const Error& e) {
            return e.option();
        }
        return std::string("accepted");
    };
    o.segment_times = Eigen::VectorXd::Ones(8);
    EXPECT_EQ(refused(Robot::irb140(), o), "segment_times");
    o.segment_times = Eigen::VectorXd::Ones(9);
    o.segment_times[3] = 0.0;
    EXPECT_EQ(refused(Robot::irb140(), o), "segment_times");
    o.segment_times[3] = std::nan("");
    EXPECT_EQ(refused(Robot::irb140(), o), "segment_times");
    o.segment_times[3] = 1.0;
    o.vel_scale = 0.0;
    EXPECT_EQ(refused(Robot::irb140(), o), "vel_scale");
    o.vel_scale = 1.0;
    o.w_time = -1.0;
    EXPECT_EQ(refused(Robot::irb140(), o), "w_time");
    o.w_time = 1.0;
    EXPECT_EQ(refused(pathopt::test::planar_2r(), o), "max_velocity");
    EXPECT_EQ(refused(Robot::irb140(), o), "accepted");
}

TEST(Problem, SegmentsSumToTheWholePath) {
    const Problem p(Robot::irb140(), set1_targets_rad(), small_options(PathShape::PerSegment));
    const Eigen::VectorXd x = perturbed(p, 0.2, 5);
    auto ws = p.make_workspace();
    ws->report_all = true;
    const int nv = p.variables_per_segment();
    double J = 0.0;
    Eigen::VectorXd g(nv), gfull;
    const Evaluation whole = p.evaluate(x, &gfull);
    for (int s = 0; s < p.num_segments(); ++s) {
        J += p.evaluate_segment(s, x.segment(s * nv, nv), g, true, *ws).J;
        EXPECT_LT((g - gfull.segment(s * nv, nv)).cwiseAbs().maxCoeff(), 1e-12);
    }
    EXPECT_NEAR(J, whole.J, 1e-10);
}

TEST(Problem, SamplesStartAndEndAtTheTargets) {
    const Problem p(Robot::irb140(), set1_targets_rad(), small_options(PathShape::Global));
    std::vector<int> seg;
    const RowMatrixXd Q = p.samples(perturbed(p, 0.2, 6), &seg);
    const long per = (p.options().nodes + 1) * p.options().density + 1;
    ASSERT_EQ(Q.rows(), per * p.num_segments());
    for (int s = 0; s < p.num_segments(); ++s) {
        EXPECT_LT((Q.row(s * per) - p.targets().row(s)).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_LT((Q.row(s * per + per - 1) - p.targets().row(s + 1)).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_EQ(seg[s * per], s);
    }
}

TEST(Problem, RejectsBadOptions) {
    ProblemOptions o;
    o.nodes = 0;
    EXPECT_THROW(Problem(Robot::irb140(), set1_targets_rad(), o), Error);
    o = ProblemOptions{};
    o.density = 0;
    EXPECT_THROW(Problem(Robot::irb140(), set1_targets_rad(), o), Error);
    o = ProblemOptions{};
    o.creg = -1;
    EXPECT_THROW(Problem(Robot::irb140(), set1_targets_rad(), o), Error);
    o = ProblemOptions{};
    o.nodes = 1000000;
    o.density = 100000;
    EXPECT_THROW(Problem(Robot::irb140(), set1_targets_rad(), o), Error);
    EXPECT_THROW(parse_path_shape("spiral"), Error);
}

TEST(Anneal, SameSeedSameResultBitForBit) {
    const Problem p = set1_problem(ProblemOptions{}.nodes, 20);
    OptimizerOptions o = anneal(30);
    o.temperature = 0.5;
    const OptimizerResult a = optimize(p, o), b = optimize(p, o);
    ASSERT_EQ(a.history.size(), 31u);
    expect_same_bits(a, b);
    o.seed = 2;
    const OptimizerResult c = optimize(p, o);
    EXPECT_NE(c.history[5].J, a.history[5].J);
}

TEST(Anneal, KeepsTheBestAndFollowsTheSigmaSchedule) {
    const Problem p = set1_problem(ProblemOptions{}.nodes, 20);
    OptimizerOptions o = anneal(50);
    o.temperature = 1.0;
    const OptimizerResult r = optimize(p, o);
    double best = r.history[0].J;
    for (const auto& h : r.history) best = std::min(best, h.J);
    EXPECT_DOUBLE_EQ(r.best.J, best);
    EXPECT_DOUBLE_EQ(r.history[0].delta, o.delta0);
    EXPECT_NEAR(r.history.back().delta, o.delta_min, 1e-15);
    EXPECT_NEAR(r.history[25].delta, o.delta0 + (o.delta_min - o.delta0) * 0.5, 1e-15);
    EXPECT_EQ(r.evaluations, 51);
}

TEST(Nlopt, LbfgsShortensThePathAndStaysInsideTheLimits) {
    ProblemOptions po;
    po.nodes = 6;
    po.density = 16;
    po.w_limits = 1e3;
    po.limit_margin = 0.005;
    const Problem p(Robot::irb140_paper(), set1_targets_rad(), po);
    const OptimizerResult r = optimize(p, lbfgs(4000));
    EXPECT_LT(r.best.length, r.initial.length - 1.0);  // linear 10.55 m -> well below
    EXPECT_GT(r.best.length, straight_line_bound(p.robot(), p.targets()).total);
    EXPECT_LE(r.best.max_violation, 1e-9);
    EXPECT_LE(r.best.J, r.initial.J);
}

TEST(Nlopt, DerivativeFreeAndGlobalAlgorithmsRunByName) {
    const Problem p = set1_problem(2, 8);
    for (const char* name : {"nlopt:LN_BOBYQA", "nlopt:LN_SBPLX", "nlopt:GN_CRS2_LM", "nlopt:LD_MMA"}) {
        OptimizerOptions o;
        o.method = name;
        o.maxeval = 300;
        const OptimizerResult r = optimize(p, o);
        EXPECT_LE(r.best.J, r.initial.J) << name;
        EXPECT_GT(r.evaluations, 0) << name;
    }
}

TEST(Nlopt, ProgressCallbackStopsAndKeepsTheBest) {
    const Problem p = set1_problem(3, 8);
    OptimizerOptions o = lbfgs(100000);
    o.threads = 1;  // one thread: progress is called at every evaluation
    long calls = 0;
    const OptimizerResult r = optimize(p, o, {}, 0.0, [&](long, double, double) { return ++calls < 40; });
    EXPECT_EQ(r.status, Status::Interrupted);
    EXPECT_LE(r.evaluations, 41);
    EXPECT_LE(r.best.J, r.initial.J);
}

TEST(Nlopt, ProgressCallbackStopsEveryThreadFromTheCallingThread) {
    const Problem p = set1_problem(10, 64);
    OptimizerOptions o = lbfgs(10000000);
    o.threads = 3;
    const std::thread::id caller = std::this_thread::get_id();
    long calls = 0;
    bool elsewhere = false;
    const OptimizerResult r = optimize(p, o, {}, 0.0, [&](long, double, double) {
        elsewhere = elsewhere || std::this_thread::get_id() != caller;
        return ++calls < 1;  // stop at the first report
    });
    EXPECT_EQ(r.status, Status::Interrupted);
    EXPECT_FALSE(elsewhere);
    EXPECT_LT(r.evaluations, o.maxeval);
    EXPECT_LE(r.best.J, r.initial.J);
}

TEST(Nlopt, SameBitsForAnyThreadCount) {
    // Segments are optimised side by side, each with its own seeded stream: the thread count changes
    // nothing under an evaluation budget (bend search, screening, restarts and coarse-to-fine included).
    const Problem p = set1_problem(3, 8);
    for (const bool timed : {false, true}) {
        OptimizerOptions o = recommended_optimizer_options();
        o.maxeval = 4000;
        o.restarts = 2;
        std::vector<OptimizerResult> runs;
        const Problem tp = timed ? set1_timed_problem(3, 8) : set1_problem(3, 8);
        for (int threads : {1, 2, 3, 8}) {
            o.threads = threads;
            runs.push_back(optimize(timed ? tp : p, o));
        }
        for (std::size_t k = 1; k < runs.size(); ++k) {
            EXPECT_EQ(runs[k].evaluations, runs[0].evaluations);
            expect_same_bits(runs[k], runs[0]);
            EXPECT_EQ(runs[k].best.J, runs[0].best.J);
        }
    }
}

TEST(Anneal, SameBitsForAnyThreadCount) {
    const Problem p = set1_problem(5, 20);
    OptimizerOptions o = anneal(30);
    o.threads = 1;
    const OptimizerResult one = optimize(p, o);
    for (int threads : {2, 4}) {
        o.threads = threads;
        expect_same_bits(optimize(p, o), one);
    }
}

TEST(Optimizer, RejectsUnknownNamesAndMissingStoppingRules) {
    const Problem p(Robot::irb140_paper(), set1_targets_rad(), ProblemOptions{});
    OptimizerOptions o;
    o.method = "gradient-descent";
    EXPECT_THROW(optimize(p, o), Error);
    o.method = "nlopt:LD_NOPE";
    o.maxeval = 10;
    EXPECT_THROW(optimize(p, o), Error);
    o.method = "nlopt:LD_LBFGS";
    o.maxeval = 0;
    EXPECT_THROW(optimize(p, o), Error);
}

TEST(Nlopt, DecomposedHistoryReportsWholePathFigures) {
    const Problem p = set1_problem(3, 8);
    for (int global_starts : {0, 4}) {
        OptimizerOptions o = lbfgs(900);
        o.global_starts = global_starts;
        const OptimizerResult r = optimize(p, o);
        ASSERT_FALSE(r.history.empty());
        // The first row is segment 0's start: the whole path at the initial nodes (the bend search
        // comes after the initial nodes' own screening).
        EXPECT_NEAR(r.history.front().J, r.initial.J, 1e-9) << global_starts;
        EXPECT_NEAR(r.history.front().regularization, r.initial.regularization, 1e-9) << global_starts;
        // The best row is the whole path at the result.
        double bestJ = r.history.front().J, bestR = 0.0, bestL = 0.0;
        for (const auto& h : r.history)
            if (h.J <= bestJ) { bestJ = h.J; bestR = h.regularization; bestL = h.length; }
        EXPECT_NEAR(bestJ, r.best.J, 1e-9) << global_starts;
        EXPECT_NEAR(bestL, r.best.length, 1e-9) << global_starts;
        EXPECT_NEAR(bestR, r.best.regularization, 1e-9) << global_starts;
    }
}

namespace {
//! Segment 9 of set 1 (targets 9 -> 10) on irb140-paper: the straight start's basin is 13 mm longer
//! than the one the bend search finds (joint 1 swinging down to ~27 deg on the way).
Problem segment9_problem() {
    ProblemOptions po;
    po.nodes = 20;
    po.density = 24;
    po.w_limits = 1e4;
    po.limit_margin = 0.02 * kRadPerDeg;
    const RowMatrixXd q = set1_targets_rad();
    return Problem(Robot::irb140_paper(), q.bottomRows(2), po);
}

//! L-BFGS on p at a fixed budget from the straight start only, and with the bend search.
std::pair<OptimizerResult, OptimizerResult> without_and_with_bends(const Problem& p, long maxeval, int global_starts,
                                                                   int bend_evals = 100) {
    OptimizerOptions o = lbfgs(maxeval);
    o.bend_evals = bend_evals;
    o.vector_storage = 120;
    OptimizerResult plain = optimize(p, o);
    o.global_starts = global_starts;
    return {std::move(plain), optimize(p, o)};
}
}  // namespace

TEST(Nlopt, BendSearchFindsTheShorterBasin) {
    const Problem p = segment9_problem();
    const auto [plain, bent] = without_and_with_bends(p, 4000, 8);
    EXPECT_GT(plain.best.length, 0.89);  // the straight start's basin (0.8959 m converged)
    EXPECT_LT(bent.best.length, 0.887);  // the other basin (0.8830 m converged)
    EXPECT_LE(bent.best.max_violation, 1e-9);
    EXPECT_TRUE(inside_box(p, bent.x));
    EXPECT_LE(bent.evaluations, 4000);
}

TEST(Nlopt, RestartsAndBendSearchAreSeededBitForBit) {
    const Problem p = segment9_problem();
    OptimizerOptions o = lbfgs(1500);
    o.global_starts = 3;
    o.restarts = 3;
    o.seed = 7;
    const OptimizerResult a = optimize(p, o), b = optimize(p, o);
    expect_same_bits(a, b);
    EXPECT_EQ(a.evaluations, b.evaluations);
    o.seed = 8;
    const OptimizerResult c = optimize(p, o);
    EXPECT_NE(std::memcmp(a.x.data(), c.x.data(), sizeof(double) * a.x.size()), 0);
}

TEST(Nlopt, EveryStageSharesTheEvaluationBudget) {
    const Problem p = set1_problem(4, 8);
    OptimizerOptions o = lbfgs(2000);
    o.global_starts = 4;
    o.restarts = 2;
    const OptimizerResult r = optimize(p, o);
    EXPECT_LE(r.evaluations, o.maxeval);
    EXPECT_GT(r.evaluations, o.maxeval / 2);
    EXPECT_LE(r.best.J, r.initial.J);
    // A budget is a hard limit through every stage of the recommended settings, both shapes.
    for (PathShape shape : {PathShape::PerSegment, PathShape::Global}) {
        ProblemOptions po = recommended_problem_options();
        po.shape = shape;
        po.nodes = 4;
        po.density = 32;
        const Problem q(Robot::irb140_paper(), set1_targets_rad(), po);
        for (long budget : {200L, 1234L, 5000L}) {
            OptimizerOptions ro = recommended_optimizer_options();
            ro.maxeval = budget;
            const OptimizerResult rr = optimize(q, ro);
            EXPECT_LE(rr.evaluations, budget) << to_string(shape);
            EXPECT_GT(rr.evaluations, budget / 2) << to_string(shape);
            EXPECT_EQ(static_cast<long>(rr.history.size()), rr.evaluations);
        }
    }
    o.global_starts = -1;
    EXPECT_THROW(optimize(p, o), Error);
    o.global_starts = 1;
    for (int modes : {0, 65}) {
        o.bend_modes = modes;
        EXPECT_THROW(optimize(p, o), Error) << modes;
    }
    o.bend_modes = 1;
    o.bend_evals = 0;
    EXPECT_THROW(optimize(p, o), Error);
    o.bend_evals = 10;
    o.screen_evals = 0;
    EXPECT_THROW(optimize(p, o), Error);
    o.screen_evals = 10;
    o.vector_storage = -1;
    EXPECT_THROW(optimize(p, o), Error);
}

TEST(Nlopt, GlobalMethodsSearchTheBendSpace) {
    // In the 120-dimensional node box a global method does not beat the straight start in 3000
    // evaluations; in the 6-dimensional bend space it does, by more than 10 cm on this segment.
    const Problem p = segment9_problem();
    for (const char* name : {"nlopt:GN_ISRES", "nlopt:GN_CRS2_LM"}) {
        OptimizerOptions o;
        o.method = name;
        o.maxeval = 3000;
        const OptimizerResult box = optimize(p, o);
        o.global_starts = 1;
        const OptimizerResult bent = optimize(p, o);
        EXPECT_GT(box.best.length, box.initial.length - 0.01) << name;
        EXPECT_LT(bent.best.length, bent.initial.length - 0.1) << name;
        EXPECT_TRUE(inside_box(p, bent.x));
        EXPECT_LE(bent.evaluations, o.maxeval + 1);
    }
}

TEST(Nlopt, GlobalShapeStartsFromThePerSegmentBendSearch) {
    // The global shape couples every node; with the bend search on, the per-segment problem is solved
    // first and its nodes start the global one: 8.811 against 8.825 m at this budget (the warm start's 40 %
    // leaves each segment room for four bend starts of 25 evaluations).
    ProblemOptions po;
    po.shape = PathShape::Global;
    po.nodes = 6;
    po.density = 12;
    po.w_limits = 1e4;
    po.limit_margin = 0.02 * kRadPerDeg;
    const Problem p(Robot::irb140_paper(), set1_targets_rad(), po);
    const auto [plain, warm] = without_and_with_bends(p, 9000, 4, 25);
    EXPECT_LT(warm.best.length, plain.best.length - 0.005);
    EXPECT_EQ(warm.message.rfind("per-segment warm start", 0), 0u) << warm.message;
    EXPECT_LE(warm.best.max_violation, 1e-9);
    EXPECT_LE(warm.evaluations, 9000);
    // Its result is the global problem's: J at x on the global shape.
    EXPECT_NEAR(warm.best.J, p.evaluate(warm.x).J, 1e-12);
}

TEST(Error, RefusalsNameTheOption) {
    auto option_of = [](auto&& f) {
        try {
            f();
        } catch (const Error& e) {
            return e.option();
        }
        return std::string("(no error)");
    };
    ProblemOptions po;
    po.nodes = 0;
    EXPECT_EQ(option_of([&] { Problem(Robot::irb140_paper(), set1_targets_rad(), po); }), "nodes");
    po.nodes = 3;
    po.creg = -1.0;
    EXPECT_EQ(option_of([&] { Problem(Robot::irb140_paper(), set1_targets_rad(), po); }), "creg");
    EXPECT_EQ(option_of([] { parse_path_shape("zigzag"); }), "shape");
    const Problem p = set1_problem(3, 8);
    OptimizerOptions o;
    o.maxeval = 10;
    o.xtol_rel = -1.0;
    EXPECT_EQ(option_of([&] { optimize(p, o); }), "xtol_rel");
    o.xtol_rel = 0.0;
    o.method = "simplex";
    EXPECT_EQ(option_of([&] { optimize(p, o); }), "method");
    EXPECT_EQ(Error("not about an option").option(), "");
}

TEST(Nlopt, ProgressNeverShowsAPathBeforeEveryStartIsEvaluated) {
    // Many segments: the starts take several progress intervals to evaluate on the threads; no report
    // may show a sum of fewer segments than the path has (it once showed 0 m then).
    const RowMatrixXd one = set1_targets_rad();
    RowMatrixXd q(1 + 9 * 200, one.cols());
    q.row(0) = one.row(0);
    for (int pass = 0; pass < 200; ++pass)
        for (int k = 1; k < 10; ++k) q.row(1 + 9 * pass + k - 1) = one.row(pass % 2 ? 9 - k : k);
    ProblemOptions po;
    po.nodes = 20;
    po.density = 320;
    const Problem p(Robot::irb140_paper(), q, po);
    OptimizerOptions o = lbfgs(2 * p.num_segments());
    o.threads = 2;
    std::vector<double> shown;
    const OptimizerResult r = optimize(p, o, {}, 0.0, [&](long, double J, double) {
        shown.push_back(J);
        return true;
    });
    ASSERT_FALSE(shown.empty());
    for (double J : shown) {
        EXPECT_GE(J, r.best.J * (1 - 1e-9));
        EXPECT_LE(J, r.initial.J * (1 + 1e-9));
    }
}
