#pragma once
// Internal: seeded, platform-independent normal deviates for the optimisers (not installed).
#include <cmath>
#include <cstdint>
#include <random>

namespace pathopt::detail {

//! mt19937_64 bits, 53-bit uniforms, Box-Muller: the same stream on every standard library.
class Normal {
public:
    explicit Normal(std::uint64_t seed) : rng_(seed) {}
    double uniform() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
    double operator()() {
        if (has_spare_) { has_spare_ = false; return spare_; }
        double u1;
        do { u1 = uniform(); } while (u1 <= 0.0);
        const double u2 = uniform();
        const double r = std::sqrt(-2.0 * std::log(u1)), a = 6.283185307179586 * u2;
        spare_ = r * std::sin(a);
        has_spare_ = true;
        return r * std::cos(a);
    }
private:
    std::mt19937_64 rng_;
    double spare_ = 0.0;
    bool has_spare_ = false;
};

}  // namespace pathopt::detail
