// `obstab pmsm ss` and `obstab im ss`: the linear model of an adaptation loop broken at its input,
// A, B, C, D with named states, inputs and outputs, as JSON, NumPy .npz or MATLAB .mat
// (docs/cli.md, "State-space export").
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "im_options.hpp"
#include "obstab/core/state_space.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/config.hpp"
#include "obstab/pmsm/analysis.hpp"
#include "obstab/pmsm/config.hpp"
#include "pmsm_options.hpp"
#include "speeds.hpp"

namespace obstab::cli {
namespace {

Json matrix_json(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    Json row = Json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j) + 0.0);  // + 0.0: no -0
    rows.push_back(row);
  }
  return rows;
}

io::Array matrix_array(const std::string& name, const Eigen::MatrixXd& m) {
  std::vector<double> v;
  v.reserve(static_cast<std::size_t>(m.size()));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) v.push_back(m(i, j) + 0.0);
  return io::Array::matrix(name, static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols()),
                           std::move(v));
}

// JSON: the operating point (doc), then the names and the matrices. npy / mat: the matrices and
// the name lists only.
// A non-finite entry (an overflow on inputs that are each in range) is a failed computation (exit 1).
void write_state_space(Context& ctx, Json doc, const core::RealStateSpace& s) {
  for (const auto& [name, m] :
       {std::pair<const char*, const Eigen::MatrixXd*>{"A", &s.A}, {"B", &s.B}, {"C", &s.C}, {"D", &s.D}})
    for (Eigen::Index i = 0; i < m->rows(); ++i)
      for (Eigen::Index j = 0; j < m->cols(); ++j)
        if (!std::isfinite((*m)(i, j)))
          throw io::NonFiniteError(
              fmt::format("ss: {}[{}][{}] = {} is not finite (overflow; are the inputs in range?){}", name, i,
                          j, format_value((*m)(i, j)),
                          ctx.inputs().empty() ? "" : " (with " + ctx.inputs() + ")"));
  if (ctx.format() == io::Format::json) {
    doc["state_names"] = s.state_names;
    doc["input_names"] = s.input_names;
    doc["output_names"] = s.output_names;
    doc["A"] = matrix_json(s.A);
    doc["B"] = matrix_json(s.B);
    doc["C"] = matrix_json(s.C);
    doc["D"] = matrix_json(s.D);
    ctx.write(doc);
    return;
  }
  ctx.write_arrays({matrix_array("A", s.A), matrix_array("B", s.B), matrix_array("C", s.C),
                    matrix_array("D", s.D), io::Array::list("state_names", s.state_names),
                    io::Array::list("input_names", s.input_names),
                    io::Array::list("output_names", s.output_names)});
}

constexpr const char* kLoopNote =
    "closing the loop with unit negative feedback (u = -y) gives the closed loop; L(s) = C (sI - A)^-1 B + D";

}  // namespace

// After register_pmsm_commands and register_im_commands (the groups exist).
void register_ss_commands(Cli& cli) {
  // ------------------------------------------------------------------ pmsm ss
  {
    CLI::App* group = cli.app().get_subcommand("pmsm");
    struct Opts {
      std::string loop = "speed";
      SpeedOption speed;
      double current = 1.0;
      int torque_sign = 1;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        *group, "ss",
        "state space A, B, C, D of a loop broken at its adaptation input (speed, PM flux or R_s) at one "
        "operating point",
        Output::arrays, [o](Context& ctx) {
          const GivenSpeed given = o->speed.required();
          pmsm::AnalysisSetup s;
          s.motor = pmsm::read_motor(ctx.config());
          s.tuning = pmsm::read_observer_tuning(ctx.config());
          require_finite("--current", o->current);
          if (o->current < 0)
            throw InputError(fmt::format("--current = {}: must be >= 0 (p.u.)", o->current));
          require_current_in_range("--current", o->current);
          s.current_pu = o->current;
          s.torque_sign = o->torque_sign;
          const pmsm::BrokenLoop where = pmsm::parse_broken_loop(o->loop);
          s.loop = pmsm::closed_loop_of(where);
          if (s.loop == pmsm::Loop::resistance && !s.motor.salient())
            throw InputError(fmt::format(
                "pmsm.L_q = {}: must differ from pmsm.L_d = {} for --loop resistance (K_eps = 0 in (13): HF "
                "signal injection gives no position information on a non-salient motor) (H)",
                s.motor.L_q, s.motor.L_d));
          throw_if_invalid(s.validate());
          const SpeedConversion c = SpeedConversion::of(s.motor);
          const double speed_pu = given.in(SpeedUnit::pu, c);
          const double speed_rpm = given.in(SpeedUnit::rpm, c);
          const core::RealStateSpace ss =
              pmsm::broken_loop_state_space(pmsm::ClosedLoopBuilder(s).model(speed_pu), where);
          Json doc;
          doc["loop"] = o->loop;
          doc["speed_pu"] = speed_pu;
          doc["speed_rpm"] = speed_rpm;
          doc["current_pu"] = s.current_pu;
          doc["torque_sign"] = s.torque_sign;
          doc["feedback"] = kLoopNote;
          if (where == pmsm::BrokenLoop::resistance && s.current_pu == 0.0)
            ctx.warn(
                "R_s is unobservable at no load: k_R0 = 0 in (36), the R_s adaptation has no effect (B and C "
                "do not couple)");
          write_state_space(ctx, std::move(doc), ss);
        });
    cmd.add_option("--loop", o->loop,
                   "where the loop is broken: speed (speed adaptation (8) of the observer of [18]), flux "
                   "(PM-flux adaptation of (38)) or resistance (R_s adaptation of (39))")
        ->check(one_of({"speed", "flux", "resistance"}))
        ->capture_default_str();
    o->speed.add_options(cmd, "speed", "required, in one of the three forms", "--speed", SpeedUnit::pu);
    add_mtpa_point_options(cmd, o->current, o->torque_sign);
  }

  // ------------------------------------------------------------------ im ss
  {
    CLI::App* group = cli.app().get_subcommand("im");
    struct Opts {
      std::string loop = "speed";
      MethodOptions m;
      SpeedOption speed;
      double slip = 0.0;
      CLI::Option* slip_opt = nullptr;
    };
    auto o = std::make_shared<Opts>();
    CLI::App& cmd = cli.add_command(
        *group, "ss",
        "state space A, B, C, D of the speed loop (10) broken at the speed estimate, at one operating point",
        Output::arrays, [o](Context& ctx) {
          require_finite("--slip", o->slip);
          im::ClosedLoopModel model;
          model.motor = im::read_motor(ctx.config());
          model.observer = observer_from(ctx, o->m);
          model.speed = im::read_speed_loop(ctx.config());
          model.rotor_flux = im::read_rotor_flux(ctx.config());
          const double rpm = o->speed.resolve(model.motor.rated_rpm, SpeedUnit::rpm)
                                 .in(SpeedUnit::rpm, SpeedConversion::of(model.motor));
          model.omega_r = model.motor.rpm_to_electrical(rpm);
          // as im map: beyond kMaxSpeedPu rated electrical frequencies the model loses its precision
          const double slip_limit = kMaxSpeedPu * model.motor.rated_omega_e();
          if (!(std::abs(o->slip) <= slip_limit))
            throw InputError(
                fmt::format("--slip = {}: must be within +-{} rad/s ({} times the rated electrical "
                            "frequency 2 pi f_N of this motor; beyond it the model loses its precision)",
                            o->slip_opt->results().at(0), format_value(slip_limit), kMaxSpeedPu));
          model.omega_slip = o->slip;
          const core::RealStateSpace ss = im::speed_loop_state_space(model);
          Json doc;
          doc["loop"] = o->loop;
          doc["speed_rpm"] = rpm;
          doc["omega_r"] = model.omega_r + 0.0;
          doc["slip"] = model.omega_slip + 0.0;
          doc["omega_e"] = model.omega_e() + 0.0;
          doc["method"] = im::to_string(model.observer.method);
          doc["feedback"] = kLoopNote;
          write_state_space(ctx, std::move(doc), ss);
        });
    cmd.add_option("--loop", o->loop, "where the loop is broken: speed (the speed adaptation (8))")
        ->check(one_of({"speed"}))
        ->capture_default_str();
    cli.uses_paper_values(cmd, {"im.observer"});
    add_method_options(cmd, o->m);
    o->speed.add_options(cmd, "rotor speed", "default im.rated_rpm");
    o->slip_opt = cmd.add_option("--slip", o->slip, "slip frequency w_e - w_r (electrical rad/s)")
                      ->check(finite_number())
                      ->capture_default_str();
  }
}

}  // namespace obstab::cli
