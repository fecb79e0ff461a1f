#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "obstab/core/state_space.hpp"

using obstab::core::ComplexStateSpace;
using obstab::core::FixedStateSpace;
using obstab::core::RealStateSpace;

namespace {
RealStateSpace two_state() {
  RealStateSpace s;
  s.A = Eigen::MatrixXd::Identity(2, 2);
  s.B = Eigen::MatrixXd::Ones(2, 1);
  s.C = Eigen::MatrixXd::Ones(1, 2);
  s.D = Eigen::MatrixXd::Zero(1, 1);
  return s;
}
}  // namespace

TEST_CASE("a consistent state space validates and reports its dimensions", "[core][state_space]") {
  RealStateSpace s = two_state();
  s.state_names = {"i_d", "i_q"};
  s.input_names = {"u_d"};
  s.output_names = {"y"};
  CHECK(s.validate().empty());
  CHECK(s.n_states() == 2);
  CHECK(s.n_inputs() == 1);
  CHECK(s.n_outputs() == 1);
}

TEST_CASE("validate names the offending field and the rule", "[core][state_space]") {
  RealStateSpace s = two_state();
  s.B = Eigen::MatrixXd::Ones(3, 1);
  CHECK(s.validate() == "state_space.B rows = 3: must equal the number of states 2");
  s = two_state();
  s.A = Eigen::MatrixXd::Ones(2, 3);
  CHECK(s.validate() == "state_space.A = 2x3: must be square");
  s = two_state();
  s.C = Eigen::MatrixXd::Ones(1, 3);
  CHECK(s.validate() == "state_space.C cols = 3: must equal the number of states 2");
  s = two_state();
  s.D = Eigen::MatrixXd::Zero(2, 1);
  CHECK(s.validate() == "state_space.D = 2x1: must be 1x1 (outputs x inputs)");
  s = two_state();
  s.state_names = {"only_one"};
  CHECK(s.validate() == "state_space.state_names count = 1: must be 0 or 2");
  s = two_state();
  s.A(1, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK(s.validate() == "state_space.A: every entry must be finite");
  s = two_state();
  s.A.resize(0, 0);
  CHECK_FALSE(s.validate().empty());
}

TEST_CASE("complex state space validates complex finiteness", "[core][state_space]") {
  ComplexStateSpace c = obstab::core::to_complex(two_state());
  CHECK(c.validate().empty());
  c.A(0, 0) = std::complex<double>(0.0, 1.0);
  CHECK(c.validate().empty());
  c.D(0, 0) = std::complex<double>(0.0, std::numeric_limits<double>::infinity());
  CHECK(c.validate() == "state_space.D: every entry must be finite");
}

TEST_CASE("fixed-size state space converts to the dynamic one unchanged", "[core][state_space]") {
  FixedStateSpace<double, 2, 1, 1> f;
  f.A << 0, 1, -2, -3;
  f.B << 0, 1;
  f.C << 1, 0;
  f.D << 0;
  const RealStateSpace d = f.to_dynamic();
  CHECK(d.validate().empty());
  CHECK(d.A == Eigen::MatrixXd(f.A));
  CHECK(d.B == Eigen::MatrixXd(f.B));
}
