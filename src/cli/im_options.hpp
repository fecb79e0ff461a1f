#pragma once
// The observer-gain and parameter-mismatch options of the im commands (private to src/cli/;
// defined in im_commands.cpp).
#include <string>
#include <vector>

#include "cli.hpp"
#include "mismatch.hpp"
#include "obstab/core/stability.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/nonlinear.hpp"
#include "obstab/im/observer_gains.hpp"
#include "speeds.hpp"

namespace obstab::cli {

// --method/--k/--zeta/--wn-min: override im.observer.* for one command.
struct MethodOptions {
  std::string method;
  double k = 0.0, zeta = 0.0, wn_min = 0.0;
  CLI::Option *method_opt = nullptr, *k_opt = nullptr, *zeta_opt = nullptr, *wn_min_opt = nullptr;
};

void add_method_options(CLI::App& cmd, MethodOptions& m);
// im.observer.* of the configuration with the options applied, validated; warns about options of
// another method.
im::ObserverOptions observer_from(Context& ctx, const MethodOptions& m);

// ---- parameter mismatch of the IM observer ----
// Keys im.R_s, im.R_r, im.L_m, im.L_sigma, im.L_s, im.L_r (im.L_sigma not with im.L_s, im.L_r).
// The observer's copy of a key's quantity is (1 + REL) x the motor's; an im.L_m error keeps the
// leakage inductances L_s - L_m and L_r - L_m of the inductances not given; an im.L_sigma error
// (sigma L_s) keeps L_m and the ratio L_s / L_r.
const MismatchSpec& im_mismatch_spec();
const std::vector<MismatchKey<im::MotorParameters>>& im_mismatch_keys();
// The observer's parameters; InputError "--mismatch: <as typed>: gives the observer's <rule>" when
// they are not a valid motor.
im::MotorParameters im_observer_parameters(const im::MotorParameters& motor, const Mismatch& m,
                                           const std::string& option = "--mismatch");

// --mismatch KEY=REL (repeatable).
struct MismatchOption {
  std::vector<std::string> typed;
  CLI::Option* opt = nullptr;
  bool given() const { return opt != nullptr && opt->count() > 0; }
};
void add_mismatch_option(CLI::App& cmd, MismatchOption& m);

// The equilibrium of motor + mismatched observer: continued from the exact observer's in
// kContinuationSteps steps of the parameters (im::NewtonOptions::continuation_steps).
constexpr int kContinuationSteps = 8;
im::NewtonOptions loop_newton_options();

// The closed loop of motor + mismatched observer at one point (im::linearize_loop) and its verdict
// from the eigenvalues of the 5-state error system (the motor's own poles, the other four of the
// 9-state loop, do not depend on the observer). determined = false without an equilibrium (why:
// the message).
struct LoopPoint {
  // found: the equilibrium connected to the exact observer's; lost: the continuation from the
  // exact observer's ends before the given parameters (no equilibrium near the true state: the
  // estimate cannot stay there, not stable); not_isolated: the exact observer has no isolated
  // equilibrium (omega_e = 0) or Newton's method failed for it.
  enum class Equilibrium { found, lost, not_isolated };
  Equilibrium equilibrium = Equilibrium::not_isolated;
  bool determined = false;
  core::SpectrumVerdict verdict{};
  im::LoopLinearization lin;
  std::string why;
};
LoopPoint evaluate_loop(const im::ClosedLoopModel& point, const im::MotorParameters& observer,
                        double marginal_tolerance);
// "equilibrium": the steady-state estimation errors of a linearization.
Json equilibrium_json(const im::LoopLinearization& lin, const im::MotorParameters& motor);
Json mismatch_json(const Mismatch& m);

// The speed range of im poles, critical, map and robust: --speed-rpm-min/-max or --speed-pu-min/-max,
// by default minus to plus the motor's synchronous speed.
void add_speed_range_options(CLI::App& cmd, SpeedRange& speeds);
SpeedRange::Resolved resolve_speed_range(const SpeedRange& speeds, const SpeedConversion& c,
                                         const std::string& points_option, long points);

// `im robust` (robust_commands.cpp), in the group `im`.
void register_im_robust_command(Cli& cli, CLI::App& group);

}  // namespace obstab::cli
