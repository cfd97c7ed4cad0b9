#pragma once
//! \file problem.hpp The node-optimisation problem: nodes -> spline -> sampled TCP path -> J and dJ/dx.

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pathopt/collision.hpp"
#include "pathopt/robot.hpp"
#include "pathopt/timing.hpp"
#include "pathopt/types.hpp"

namespace pathopt {

//! How the stations (targets and nodes) are joined.
enum class PathShape {
    //! One natural cubic spline per segment through q_s, its nodes, q_{s+1} (the paper's): C0 at the
    //! targets, where the robot stops. Segments are independent problems.
    PerSegment,
    //! One natural cubic spline through every station: C2 through the targets (fly-by programs).
    Global,
};
PathShape parse_path_shape(const std::string& name);  //!< "per_segment" / "global"
std::string to_string(PathShape shape);

//! The objective J = L + creg * R + w_travel * T + w_smooth * S + w_limits * P + w_time * C, a sum of terms.
//!
//! The time term C: the path is run along its path parameter by a fixed timing law. Per segment, in
//! segment_times[s] seconds by a trapezoid (TrapezoidLaw, at rest at both targets, with the ramp time of
//! MoveJ's profile for that segment); for the global shape, in their sum by one law flying through the
//! targets (speed piecewise linear in time through each segment's mean speed, at rest at the ends).
//! C integrates, over the path parameter (time_density samples per station interval), the squared excess
//! of every joint's sampled |q'(t)| / v and |q''(t)| / a over 1 - time_margin, and (segment_tcp_speed)
//! over the length's own samples the TCP speed's |dP/dt| / v_tcp. With C = 0 the path runs in
//! segment_times under the limits (at the samples), so a time-optimal parameterisation is at least as fast.
//! The nodes shape the path and its parameterisation together, so the fixed law restricts nothing but the
//! spline's freedom.
struct ProblemOptions {
    PathShape shape = PathShape::PerSegment;  //!< path shape [-]
    int nodes = 20;                           //!< internal nodes per segment z [-]
    int density = 320;                        //!< evaluation samples per station interval [-]
    double creg = 1e-6;        //!< weight of R = sum ||z_{j+1} - z_j||^2 over consecutive stations [m/rad^2]
    double w_travel = 0.0;     //!< weight of the joint-space length of the sampled path [m/rad]
    double w_smooth = 0.0;     //!< weight of mean ||q''||^2 over the samples (u in station intervals) [m/rad^2]
    double w_limits = 0.0;     //!< weight of sum over samples of squared joint-limit excess [m/rad^2]
    double limit_margin = 0.0; //!< the penalty acts this far inside the joint limits [rad]
    //! Duration of each segment's timing law [s], all > 0; empty: no time term.
    Eigen::VectorXd segment_times;
    double w_time = 0.0;       //!< weight of C, the integrated squared speed/acceleration excess [m]
    //! Samples per station interval of the time term, its own grid: speeds and accelerations along a cubic
    //! are smooth, so it needs far fewer than the length does [samples per station interval].
    int time_density = 32;
    double time_margin = 0.0;  //!< C acts from (1 - time_margin) of the limits [-]
    //! Per segment and joint, a factor on the axis speed / acceleration limits of the time term in (0, 1]
    //! (the program's own speed of each move: KRL Vel %, FANUC n %, UR movej's v; empty: 1 everywhere) [-].
    RowMatrixXd segment_vel_scale;
    RowMatrixXd segment_acc_scale;
    //! Per segment, a cap on the TCP speed of the time term (ABB v_tcp of a joint move, a Cartesian move's
    //! programmed speed; +inf: none; empty: none anywhere) [m/s]. The TCP speed at each chord of the sampled
    //! path, |dP| / dsigma x dsigma/dt of the segment's law, is held under it like every axis speed: a shorter
    //! TCP path under the cap is a faster one, and the search knows it.
    Eigen::VectorXd segment_tcp_speed;
    double vel_scale = 1.0;    //!< the robot's axis speeds are scaled by this, in (0, 1] [-]
    double acc_scale = 1.0;    //!< the robot's axis accelerations are scaled by this, in (0, 1] [-]
    //! Segments whose nodes stay on the straight joint-space line between their targets (a program's own
    //! motion kept: control flow between the moves, a Cartesian move): their node box is that line,
    //! lower = upper = the initial nodes, so no optimiser moves them. Indices 0..segments-1, each once;
    //! PerSegment shape only (the global spline couples every segment) [segment indices].
    Eigen::VectorXi fixed_segments;
    //! The cell and the arm's spheres (built for this robot with this tool); null: no clearance term.
    std::shared_ptr<const CollisionModel> collision;
    ClearanceTermOptions clearance;  //!< the clearance term's weight, hinge, margin and grid
    //! The TCP corridor around the program's own TCP path; null: none.
    std::shared_ptr<const Corridor> corridor;
    double w_corridor = 1e3;   //!< weight of the corridor's hinge integral [m/m]
};

//! What the CLI and Python use: the paper's Table 5 (z = 20, density 320, Creg 1e-6) with the sampled
//! path kept inside the limits (w_limits 1e4 m/rad^2 from 0.02 deg inside them), and the time term's
//! weight 1e3 m and margin 0.2 % (it is on when segment_times are set).
ProblemOptions recommended_problem_options();

//! Every term of J at one point, and the largest sampled joint-limit violation.
struct Evaluation {
    double J = 0.0;            //!< objective [m]
    double length = 0.0;       //!< TCP path length L [m]
    double regularization = 0.0;  //!< R [rad^2]
    double travel = 0.0;       //!< joint-space length of the samples [rad]
    double smoothness = 0.0;   //!< mean ||q''||^2 [rad^2]
    double limit_penalty = 0.0;  //!< sum of squared limit excess beyond the margin [rad^2]
    double max_violation = 0.0;  //!< largest sampled joint-limit violation [rad]
    Eigen::VectorXd segments;  //!< TCP length per segment [m]
    //! Time term only (segment_times set):
    double time_penalty = 0.0;   //!< C [-]
    //! Per segment, the time it takes under the shortest scaling of the law that keeps the samples within the
    //! limits: its law time * max(largest |q'|/v, sqrt(largest |q''|/a)), the maximum over the segment (per
    //! segment) or the whole path (global) [s]; empty without the time term.
    Eigen::VectorXd segment_durations;
    double duration = 0.0;       //!< sum of segment_durations [s]
    //! Clearance term (collision or corridor set): its weighted value [m] and the smallest sphere distance [m].
    double clearance_penalty = 0.0;
    double min_sphere_distance = std::numeric_limits<double>::infinity();
};

namespace detail {
struct Workspace;
class ThreadPool;
}

//! Immutable problem over fixed targets. Variables x: the nodes, segment-major, then node, then joint:
//! x[(s * nodes + k) * dof + j] [rad]. Thread-safe; scratch lives in a Workspace per thread.
class Problem {
public:
    Problem(const Robot& robot, const Eigen::Ref<const RowMatrixXd>& targets, ProblemOptions options);
    ~Problem();
    Problem(const Problem&) = delete;
    Problem& operator=(const Problem&) = delete;

    const Robot& robot() const { return robot_; }
    const ProblemOptions& options() const { return options_; }
    const RowMatrixXd& targets() const { return targets_; }
    bool has_time_term() const { return options_.segment_times.size() > 0; }
    //! The limits the time term uses (the robot's, scaled); empty without the time term.
    const AxisLimits& limits() const { return limits_; }
    int dof() const { return robot_.dof(); }
    int num_segments() const { return static_cast<int>(targets_.rows()) - 1; }
    int num_variables() const { return num_segments() * options_.nodes * dof(); }
    int variables_per_segment() const { return options_.nodes * dof(); }
    //! The segment keeps its straight joint-space line (ProblemOptions::fixed_segments).
    bool is_fixed(int segment) const { return fixed_[static_cast<size_t>(segment)] != 0; }
    //! Segments not fixed.
    int num_free_segments() const;
    //! TCP positions evaluated per call: (stations - 1) * density + pieces.
    long samples_per_evaluation() const;

    //! Nodes evenly on the straight joint-space line between each segment's targets [rad].
    Eigen::VectorXd initial_nodes() const;
    //! Node box: the robot's joint limits, repeated per node; a fixed segment's nodes: the initial nodes [rad].
    Eigen::VectorXd lower_bounds() const;
    Eigen::VectorXd upper_bounds() const;

    //! J at x; with grad non-null also dJ/dx (size num_variables()). Allocates a workspace.
    Evaluation evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* grad = nullptr) const;
    //! J of one segment of a PerSegment problem from that segment's nodes only (variables_per_segment()).
    //! J is the sum of these over segments. Throws for Global.
    Evaluation evaluate_segment(int segment, const Eigen::Ref<const Eigen::VectorXd>& xs,
                                Eigen::Ref<Eigen::VectorXd> grad, bool want_grad, detail::Workspace& ws) const;
    //! Whole-path evaluation with a caller-owned workspace (no allocation after the first call).
    Evaluation evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> grad,
                        bool want_grad, detail::Workspace& ws) const;

    //! The same evaluation with the pieces (segments of a PerSegment problem) spread over the threads of
    //! `pool`, `ws` holding one workspace per thread (pool size): the same bits for any thread count.
    Evaluation evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> grad, bool want_grad,
                        std::vector<std::unique_ptr<detail::Workspace>>& ws, detail::ThreadPool& pool) const;

    //! Every station (targets and nodes) in path order, with the segment each starts [rad].
    RowMatrixXd stations(const Eigen::Ref<const Eigen::VectorXd>& x) const;
    //! The sampled path the length is measured on, segment by segment; each segment's first and last
    //! rows are its targets. `segment_of_row` receives the segment of each row, `u` the parameter
    //! (u = s + fraction of segment s).
    RowMatrixXd samples(const Eigen::Ref<const Eigen::VectorXd>& x, std::vector<int>* segment_of_row = nullptr,
                        std::vector<double>* u = nullptr) const;

    std::unique_ptr<detail::Workspace> make_workspace() const;

private:
    void init_time_term();
    Evaluation evaluate_piece(int piece, const double* x, double* grad, detail::Workspace& ws) const;
    //! Throws unless x (and grad, when wanted) have num_variables() entries.
    void check_sizes(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<Eigen::VectorXd>& grad,
                     bool want_grad) const;
    //! The sum of no piece; piece p's evaluation added to a sum (in piece order, for the same bits).
    Evaluation empty_total() const;
    void accumulate(Evaluation& total, const Evaluation& piece, int p) const;

    const Robot robot_;
    RowMatrixXd targets_;
    ProblemOptions options_;
    std::vector<char> fixed_;  // per segment: 1 = fixed
    // Hermite basis at t = i / density, i = 0..density: value and second derivative.
    Eigen::VectorXd h00_, h10_, h01_, h11_, d00_, d10_, d01_, d11_;
    // Thomas factorisation of the natural-cubic velocity system for one piece.
    Eigen::VectorXd thomas_c_, thomas_inv_;
    // Time term: Hermite basis of p' (e) and p'' (f) at t = i / time_density; the limits; per segment and
    // sample (segment-major, (nodes + 1) * time_density + 1 each) the law's factors:
    // q' = a p', q'' = a^2 p'' + c p'.
    Eigen::VectorXd e00_, e10_, e01_, e11_, f00_, f10_, f01_, f11_;
    AxisLimits limits_;
    RowMatrixXd inv_v_, inv_a_;  // per segment and joint: 1 / the term's speed and acceleration limits
    Eigen::VectorXd inv_tcp_;    // per segment: 1 / the TCP speed cap [s/m]; 0: none
    Eigen::VectorXd law_a_, law_c_;
    Eigen::VectorXd law_time_;  // time the law spends in each segment [s]
};

namespace detail {
//! Per-thread scratch of a Problem: sized once, reused by every evaluation.
struct Workspace {
    RowMatrixXd S, V, gS, gV, Q, gQ, J, W;
    RowMatrixX3d P;
    Eigen::VectorXd seg_lengths;
    //! Also compute the terms whose weight is 0 (travel, smoothness), for reports; the hot path skips them.
    bool report_all = false;
};
}  // namespace detail

}  // namespace pathopt
