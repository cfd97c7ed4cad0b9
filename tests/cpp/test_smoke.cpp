#include <gtest/gtest.h>
#include "pathopt/pathopt.hpp"
#include <iostream>
using namespace pathopt;
TEST(Smoke, Irb140Home) {
  auto r = Robot::irb140();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  std::cout << r.tcp_position(q).transpose() << "\n" << r.tcp_position_kdl(q).transpose() << "\n";
  auto p = Robot::irb140_paper();
  std::cout << p.tcp_position(q).transpose() << "\n" << p.tcp_position_kdl(q).transpose() << "\n";
  auto b = bench_fk(r, 100000, 5, 1);
  std::cout << b.fast_ns << " " << b.baseline_ns << " " << b.ratio << " " << b.max_abs_diff << "\n";
  b = bench_fk(p, 100000, 5, 1);
  std::cout << b.fast_ns << " " << b.baseline_ns << " " << b.ratio << " " << b.max_abs_diff << "\n";
}
