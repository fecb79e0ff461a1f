#pragma once
// Catch2 v2 matchers for the requirements of obstab/testing.hpp. Include after <catch2/catch.hpp>
// (obstab/testing.hpp includes this header itself when Catch2 was included first):
//
//   obstab::pmsm::AnalysisSetup drive = ...;
//   using namespace obstab::testing;
//   REQUIRE_THAT(drive, IsStableOver(0.05, 1.0).with_margin(1.0));   // (38)/(39) by drive.loop
//   REQUIRE_THAT(drive, HasDampingAtLeast(0.3, 0.2, 1.0));
//   obstab::testing::ImSetup im_drive = ...;
//   REQUIRE_THAT(im_drive, HasPhaseMarginAtLeast(45, 30, 1800));     // deg, r/min
//   REQUIRE_THAT(im_drive, HasZeroCriticalFrequency(-1800, 1800));
//   REQUIRE_THAT(im_drive, IsStableOnMap({-1800, 1800, 61}, {-20, 20, 21}));  // r/min x rad/s
//   REQUIRE(flux_loop_stable(drive, {0.05, 1.0}, 1.0));                // CheckResult, printed
//
// On failure Catch2 prints the setup (one line) and the requirement's diagnosis: the failing
// speed intervals and the worst eigenvalue / margin, as in CheckResult::message.
#ifndef CATCH_VERSION_MAJOR
#error "include <catch2/catch.hpp> before obstab/testing_catch2.hpp"
#endif
#include <functional>
#include <string>
#include <utility>

#include "obstab/testing.hpp"

namespace obstab::testing {

/// A matcher that runs a CheckResult predicate on the subject and describes its outcome.
template <class Subject>
class RequirementMatcher : public Catch::MatcherBase<Subject> {
 public:
  using Check = std::function<CheckResult(const Subject&)>;
  explicit RequirementMatcher(Check check) : check_(std::move(check)) {}
  bool match(const Subject& subject) const override {
    last_ = check_(subject);
    return last_.ok;
  }
  // Catch2 calls describe() after match(): the message of the last evaluation.
  std::string describe() const override { return "satisfies: " + last_.message; }

 protected:
  Check check_;
  mutable CheckResult last_;
};

/// (38)/(39) (by setup.loop) stable over [lo, hi] p.u.; with_margin(sigma): Re <= -sigma (1/s).
class IsStableOver : public Catch::MatcherBase<pmsm::AnalysisSetup> {
 public:
  IsStableOver(double lo_pu, double hi_pu, int points = 101) : range_{lo_pu, hi_pu, points} {}
  IsStableOver& with_margin(double sigma_min) {
    sigma_ = sigma_min;
    return *this;
  }
  bool match(const pmsm::AnalysisSetup& setup) const override {
    last_ = pmsm_loop_stable(setup, range_, sigma_);
    return last_.ok;
  }
  std::string describe() const override { return "satisfies: " + last_.message; }

 private:
  Range range_;
  double sigma_ = 0.0;
  mutable CheckResult last_;
};

/// Every eigenvalue of (38)/(39) has damping >= zeta_min over [lo, hi] p.u.
inline RequirementMatcher<pmsm::AnalysisSetup> HasDampingAtLeast(double zeta_min, double lo_pu, double hi_pu,
                                                                 int points = 101) {
  const Range range{lo_pu, hi_pu, points};
  return RequirementMatcher<pmsm::AnalysisSetup>(
      [=](const pmsm::AnalysisSetup& s) { return pmsm_damping_at_least(s, range, zeta_min); });
}

/// IM speed loop (10) phase margin >= pm_min_deg over [lo, hi] r/min at a slip (rad/s).
inline RequirementMatcher<ImSetup> HasPhaseMarginAtLeast(double pm_min_deg, double lo_rpm, double hi_rpm,
                                                         double omega_slip = 0.0, int points = 61) {
  const Range range{lo_rpm, hi_rpm, points};
  return RequirementMatcher<ImSetup>(
      [=](const ImSetup& s) { return im_phase_margin_at_least(s, range, pm_min_deg, omega_slip); });
}

/// IM critical frequency (14) zero (|w_c| <= tolerance rad/s) over [lo, hi] r/min.
inline RequirementMatcher<ImSetup> HasZeroCriticalFrequency(double lo_rpm, double hi_rpm,
                                                            double tolerance = 1e-9, int points = 101) {
  const Range range{lo_rpm, hi_rpm, points};
  return RequirementMatcher<ImSetup>(
      [=](const ImSetup& s) { return im_critical_frequency_zero(s, range, tolerance); });
}

/// No unstable or marginal point of the IM speed (r/min) x slip (rad/s) map.
inline RequirementMatcher<ImSetup> IsStableOnMap(const Range& speeds_rpm, const Range& slips) {
  return RequirementMatcher<ImSetup>([=](const ImSetup& s) { return im_map_stable(s, speeds_rpm, slips); });
}

}  // namespace obstab::testing

namespace Catch {
template <>
struct StringMaker<obstab::pmsm::AnalysisSetup> {
  static std::string convert(const obstab::pmsm::AnalysisSetup& s) { return obstab::testing::describe(s); }
};
template <>
struct StringMaker<obstab::testing::ImSetup> {
  static std::string convert(const obstab::testing::ImSetup& s) { return obstab::testing::describe(s); }
};
template <>
struct StringMaker<obstab::testing::CheckResult> {
  static std::string convert(const obstab::testing::CheckResult& r) {
    return (r.ok ? "holds: " : "FAILS: ") + r.message;
  }
};
}  // namespace Catch
