#include "pathopt/timing.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "pathopt/error.hpp"

namespace pathopt {

AxisLimits axis_limits(const Robot& robot, double vel_scale, double acc_scale) {
    if (robot.max_velocity().size() == 0)
        throw Error("robot '" + robot.name() + "' has no max_velocity (axis speeds): a path cannot be timed", "max_velocity");
    if (!(vel_scale > 0.0 && vel_scale <= 1.0))
        throw Error("vel_scale must be in (0, 1], got " + std::to_string(vel_scale), "vel_scale");
    if (!(acc_scale > 0.0 && acc_scale <= 1.0))
        throw Error("acc_scale must be in (0, 1], got " + std::to_string(acc_scale), "acc_scale");
    return {robot.max_velocity() * vel_scale, robot.max_acceleration() * acc_scale};
}

MoveJProfile movej_profile(const Eigen::Ref<const Eigen::VectorXd>& delta, const AxisLimits& limits) {
    const Eigen::Index n = delta.size();
    if (limits.velocity.size() != n || limits.acceleration.size() != n)
        throw Error("movej_profile: " + std::to_string(n) + " joints but limits for " +
                    std::to_string(limits.velocity.size()));
    MoveJProfile p;
    for (Eigen::Index j = 0; j < n; ++j) {
        const double d = std::abs(delta[j]), v = limits.velocity[j], a = limits.acceleration[j];
        if (!(d > 0.0)) continue;
        double t, ramp;
        if (d >= v * v / a) { t = d / v + v / a; ramp = v / a; }   // trapezoid: reaches full speed
        else { t = 2.0 * std::sqrt(d / a); ramp = t / 2; }         // triangle
        if (t > p.duration) { p.duration = t; p.ramp = ramp; p.bottleneck = static_cast<int>(j); }
    }
    return p;
}

Eigen::VectorXd movej_times(const Eigen::Ref<const RowMatrixXd>& targets, const AxisLimits& limits) {
    const Eigen::Index S = std::max<Eigen::Index>(targets.rows() - 1, 0);
    Eigen::VectorXd t(S);
    for (Eigen::Index s = 0; s < S; ++s)
        t[s] = movej_profile((targets.row(s + 1) - targets.row(s)).transpose(), limits).duration;
    return t;
}

TrapezoidLaw::TrapezoidLaw(double ramp_fraction) : r_(ramp_fraction), c_(1.0 / (1.0 - ramp_fraction)) {
    if (!(r_ > 0.0 && r_ <= 0.5)) throw Error("ramp fraction must be in (0, 1/2], got " + std::to_string(r_));
}

double TrapezoidLaw::position(double tau) const {
    tau = std::clamp(tau, 0.0, 1.0);
    if (tau < r_) return 0.5 * c_ * tau * tau / r_;
    if (tau > 1.0 - r_) return 1.0 - 0.5 * c_ * (1.0 - tau) * (1.0 - tau) / r_;
    return c_ * (tau - 0.5 * r_);
}

double TrapezoidLaw::rate(double tau) const {
    tau = std::clamp(tau, 0.0, 1.0);
    if (tau < r_) return c_ * tau / r_;
    if (tau > 1.0 - r_) return c_ * (1.0 - tau) / r_;
    return c_;
}

double TrapezoidLaw::curvature(double tau) const {
    if (tau <= r_) return c_ / r_;
    if (tau >= 1.0 - r_) return -c_ / r_;
    return 0.0;
}

double TrapezoidLaw::inverse(double f) const {
    f = std::clamp(f, 0.0, 1.0);
    const double fr = 0.5 * c_ * r_;  // path fraction at the end of the first ramp
    if (f <= fr) return std::sqrt(2.0 * r_ * f / c_);
    if (f >= 1.0 - fr) return 1.0 - std::sqrt(2.0 * r_ * (1.0 - f) / c_);
    return f / c_ + 0.5 * r_;
}

}  // namespace pathopt
