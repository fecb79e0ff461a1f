#pragma once
// Options shared by the pmsm commands (private to src/cli/; defined in pmsm_commands.cpp).
#include "cli.hpp"

namespace obstab::cli {

// --current (p.u. of I_B on the MTPA locus, >= 0) and --torque-sign (1 or -1): the operating point
// of a PMSM linear model.
void add_mtpa_point_options(CLI::App& cmd, double& current, int& torque_sign);

// The frequency band of the broken-loop analyses (pmsm bode, pmsm margins, the check margin
// requirements), rad/s. The loops have up to two integrators at s = 0 (|L| ~ 1/w^2): below
// kMinLoopFrequency |L| leaves the double range.
constexpr double kMinLoopFrequency = 1e-6;
constexpr double kMaxLoopFrequency = 1e12;

}  // namespace obstab::cli
