// bench_fk: honest bookkeeping of the in-process benchmark (no speed is asserted).
#include <gtest/gtest.h>

#include "pathopt/pathopt.hpp"

namespace pathopt {
namespace {

TEST(BenchFk, ReportsPositiveTimingsAndTheirRatio) {
    for (const Robot& r : {Robot::irb140(), Robot::irb140_paper()}) {
        const BenchResult b = bench_fk(r, 2000, 3, 42);
        EXPECT_EQ(b.items, 2000) << r.name();
        EXPECT_GT(b.fast_ns, 0.0) << r.name();
        EXPECT_GT(b.baseline_ns, 0.0) << r.name();
        EXPECT_DOUBLE_EQ(b.ratio, b.baseline_ns / b.fast_ns) << r.name();
    }
}

TEST(BenchFk, FastPathAgreesWithKdl) {
    for (const Robot& r : {Robot::irb140(), Robot::irb140_paper()}) {
        const BenchResult b = bench_fk(r, 5000, 1, 7);
        EXPECT_GE(b.max_abs_diff, 0.0) << r.name();
        EXPECT_LT(b.max_abs_diff, 1e-12) << r.name();
    }
}

TEST(BenchFk, NonPositiveSizesThrow) {
    const Robot r = Robot::irb140();
    EXPECT_THROW(bench_fk(r, 0, 1, 1), Error);
    EXPECT_THROW(bench_fk(r, 10, 0, 1), Error);
}

}  // namespace
}  // namespace pathopt
