// obstab._obstab.im: the induction-motor commands of the obstab program (poles, map, critical,
// bode of G'22 and of the speed loop) on the library functions those commands call, and the IM
// predicates of obstab/testing.hpp.
#include <pybind11/stl.h>

#include <optional>

#include <fmt/format.h>

#include "bindings.hpp"
#include "cli.hpp"
#include "obstab/core/frequency_response.hpp"
#include "obstab/im/closed_loop.hpp"
#include "obstab/im/config.hpp"
#include "obstab/im/transfer.hpp"
#include "obstab/testing.hpp"
#include "range_guard.hpp"
#include "speeds.hpp"

namespace obstab::python {

im::AnalysisSetup im_setup(const io::Config& config) {
  const io::Config& c = validated(config);
  im::AnalysisSetup s;
  s.motor = im::read_motor(c);
  s.observer = im::read_observer(c);
  s.speed = im::read_speed_loop(c);
  s.rotor_flux = im::read_rotor_flux(c);
  throw_if_invalid(s.validate());
  return s;
}

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The speed grid (r/min) of the IM sweeps: default -1 .. 1 p.u. (60 f_N / p r/min), as the program.
std::vector<double> rpm_grid(const im::MotorParameters& motor, std::optional<double> lo,
                             std::optional<double> hi, long points, const std::string& points_name) {
  const cli::SpeedConversion c = cli::SpeedConversion::of(motor);
  const double min = lo.value_or(-c.rpm_per_pu()), max = hi.value_or(c.rpm_per_pu());
  cli::require_grid("speed_rpm_min", min, "speed_rpm_max", max, points_name, points, cli::kMaxGridPoints);
  for (const auto& [name, v] : {std::pair<const char*, double>{"speed_rpm_min", min}, {"speed_rpm_max", max}})
    if (std::abs(c.convert(v, cli::SpeedUnit::rpm, cli::SpeedUnit::pu)) > cli::kMaxSpeedPu)
      throw InputError(fmt::format("{} = {}: must be within +-{} p.u. ({} r/min)", name, format_value(v),
                                   format_value(cli::kMaxSpeedPu),
                                   format_value(cli::kMaxSpeedPu * c.rpm_per_pu())));
  return core::linspace(min, max, static_cast<int>(points));
}

py::dict response_dict(core::FrequencyResponse&& fr) {
  py::dict d;
  d["w_rad_s"] = to_array(std::move(fr.w));
  d["value"] = to_array(fr.value);
  d["mag_db"] = to_array(std::move(fr.mag_db));
  d["phase_deg"] = to_array(std::move(fr.phase_deg));
  return d;
}

// G'22 (9) and the speed loop (10) of the program's `im bode` at one operating point.
struct ImSpeedLoop {
  im::AnalysisSetup setup;
  im::OperatingPoint op;
  double speed_rpm = 0, marginal_tolerance = 1e-9;
  im::TransferCoefficients coefficients() const {
    return im::transfer_coefficients(setup.motor, op.omega_r,
                                     im::observer_gains(setup.motor, op.omega_r, setup.observer));
  }
};

ImSpeedLoop make_speed_loop(const io::Config& config, std::optional<double> speed_rpm, double slip) {
  ImSpeedLoop l;
  l.setup = im_setup(config);
  const double rpm = speed_rpm.value_or(l.setup.motor.rated_rpm);
  cli::require_finite("speed_rpm", rpm);
  cli::require_finite("slip", slip);
  l.speed_rpm = rpm;
  l.op.omega_r = l.setup.motor.rpm_to_electrical(rpm);
  l.op.omega_slip = slip;
  l.op.rotor_flux = l.setup.rotor_flux;
  l.marginal_tolerance = cli::stability_map_options(config).marginal_tolerance;
  return l;
}

std::vector<double> frequencies(const Array& w) {
  std::vector<double> grid = to_vector(w);
  if (grid.empty()) throw InputError("w: must have at least one frequency");
  for (double v : grid) cli::require_positive("w", v);
  return grid;
}

}  // namespace

void bind_im(py::module_& m) {
  m.def(
      "_poles",
      [](const io::Config& c, std::optional<double> lo, std::optional<double> hi, long points) {
        const im::AnalysisSetup s = im_setup(c);
        std::vector<double> rpm = rpm_grid(s.motor, lo, hi, points, "points");
        const cli::SpeedConversion conv = cli::SpeedConversion::of(s.motor);
        std::vector<double> pu(rpm.size());
        for (std::size_t i = 0; i < rpm.size(); ++i)
          pu[i] = conv.convert(rpm[i], cli::SpeedUnit::rpm, cli::SpeedUnit::pu);
        im::ObserverPoleLoci loci;
        {
          py::gil_scoped_release release;
          loci = im::observer_pole_loci(s.motor, s.observer, rpm);
        }
        py::dict d;
        d["speed_rpm"] = to_array(std::move(rpm));
        d["speed_pu"] = to_array(std::move(pu));
        d["motor"] = to_array(std::move(loci.motor));
        d["observer"] = to_array(std::move(loci.observer));
        return d;
      },
      py::arg("config"), py::arg("speed_rpm_min"), py::arg("speed_rpm_max"), py::arg("points"));

  m.def(
      "_map",
      [](const io::Config& c, std::optional<double> lo, std::optional<double> hi, long speed_points,
         std::optional<double> slip_min_given, std::optional<double> slip_max_given, long slip_points) {
        const im::AnalysisSetup s = im_setup(c);
        const std::vector<double> rpm = rpm_grid(s.motor, lo, hi, speed_points, "speed_points");
        // the program's defaults: -30 .. 30 rad/s at 60 Hz, scaled by im.f_N / 60 Hz
        const double slip_min = slip_min_given.value_or(-30.0 * s.motor.f_N / 60.0);
        const double slip_max = slip_max_given.value_or(30.0 * s.motor.f_N / 60.0);
        cli::require_grid("slip_min", slip_min, "slip_max", slip_max, "slip_points", slip_points,
                          cli::kMaxGridPoints);
        cli::require_grid_product("speed_points", speed_points, "slip_points", slip_points);
        cli::require_slip_in_range("slip_min", slip_min, s.motor);
        cli::require_slip_in_range("slip_max", slip_max, s.motor);
        im::MapOptions grid;
        grid.speed_rpm_min = rpm.front();
        grid.speed_rpm_max = rpm.back();
        grid.speed_points = static_cast<int>(speed_points);
        grid.slip_min = slip_min;
        grid.slip_max = slip_max;
        grid.slip_points = static_cast<int>(slip_points);
        const core::StabilityMapOptions mo = cli::stability_map_options(c);
        grid.marginal_tolerance = mo.marginal_tolerance;
        grid.threads = mo.threads;
        core::StabilityMap map;
        std::vector<std::int64_t> stable, critical;
        double agreement = 0;
        {
          py::gil_scoped_release release;
          map = im::stability_map(s.motor, s.observer, s.speed, s.rotor_flux, grid);
          im::ClosedLoopModel model;
          static_cast<im::AnalysisSetup&>(model) = s;
          cli::RangeGuard guard;  // the program's range guard on the unstable points
          for (std::size_t i = 0; i < map.p1.size(); ++i) {
            model.omega_r = s.motor.rpm_to_electrical(map.p1[i]);
            for (std::size_t j = 0; j < map.p2.size(); ++j) {
              core::Verdict& v = map.verdict[i * map.p2.size() + j];
              if (v != core::Verdict::unstable) continue;
              model.omega_slip = map.p2[j];
              if (!guard.resolved(im::closed_loop_matrix(model))) v = core::Verdict::undetermined;
            }
          }
          const im::CriticalConditionMap cc = im::critical_condition_map(s.motor, s.observer, map);
          agreement = cc.agreement;
          for (std::size_t k = 0; k < map.verdict.size(); ++k) {
            const core::Verdict v = map.verdict[k];
            stable.push_back(v == core::Verdict::stable ? 1 : v == core::Verdict::undetermined ? -1 : 0);
            critical.push_back(cc.holds[k] ? 1 : 0);
          }
        }
        py::dict d;
        d["speed_rpm"] = to_array(std::vector<double>(map.p1));
        d["slip"] = to_array(std::vector<double>(map.p2));
        d["max_real_part"] = to_array(std::move(map.max_real_part));
        d["stable"] = to_int_array(std::move(stable));
        d["critical_condition"] = to_int_array(std::move(critical));
        d["critical_condition_agreement"] = agreement;
        return d;
      },
      py::arg("config"), py::arg("speed_rpm_min"), py::arg("speed_rpm_max"), py::arg("speed_points"),
      py::arg("slip_min"), py::arg("slip_max"), py::arg("slip_points"));

  m.def(
      "_critical",
      [](const io::Config& c, std::optional<double> lo, std::optional<double> hi, long points) {
        const im::AnalysisSetup s = im_setup(c);
        const std::vector<double> rpm = rpm_grid(s.motor, lo, hi, points, "points");
        std::vector<double> speed, omega_r, omega_c;
        for (const im::CriticalPoint& p : im::critical_frequency_over_speed(s.motor, s.observer, rpm)) {
          speed.push_back(p.speed_rpm);
          omega_r.push_back(p.omega_r + 0.0);
          omega_c.push_back(p.omega_c + 0.0);
        }
        py::dict d;
        d["speed_rpm"] = to_array(std::move(speed));
        d["omega_r"] = to_array(std::move(omega_r));
        d["omega_c"] = to_array(std::move(omega_c));
        return d;
      },
      py::arg("config"), py::arg("speed_rpm_min"), py::arg("speed_rpm_max"), py::arg("points"));

  py::class_<ImSpeedLoop>(
      m, "SpeedLoop",
      "G'22(s) of (9) and the speed-estimation loop L(s) = |lambda_r|^2 G'22(s) (K_P + K_I/s) "
      "of (10) at one operating point (speed in mechanical r/min, slip and frequencies in "
      "electrical rad/s).")
      .def(py::init(&make_speed_loop), py::arg("config"), py::kw_only(), py::arg("speed_rpm") = py::none(),
           py::arg("slip") = 0.0)
      .def_readonly("speed_rpm", &ImSpeedLoop::speed_rpm)
      .def_property_readonly("omega_r", [](const ImSpeedLoop& l) { return l.op.omega_r; })
      .def_property_readonly("omega_e", [](const ImSpeedLoop& l) { return l.op.omega_e(); })
      .def(
          "g22_response",
          [](const ImSpeedLoop& l, const Array& w) {
            const std::vector<double> grid = frequencies(w);
            core::FrequencyResponse fr;
            {
              py::gil_scoped_release release;
              fr = im::bode_G22(l.setup.motor, l.setup.observer, l.op, grid);
            }
            return response_dict(std::move(fr));
          },
          py::arg("w"), "G'22(j w) (9) at the frequencies w (rad/s): w_rad_s, value, mag_db, phase_deg.")
      .def(
          "_analysis",
          [](const ImSpeedLoop& l, const Array& w) {
            const std::vector<double> grid = frequencies(w);
            im::SpeedLoopAnalysis a;
            {
              py::gil_scoped_release release;
              a = im::analyze_speed_loop(l.setup.motor, l.setup.observer, l.setup.speed, l.op, grid,
                                         l.marginal_tolerance);
            }
            py::dict d = response_dict(std::move(a.loop));
            d["gain_margin_db"] = a.margins.gain_margin_db;
            d["phase_crossover_w"] = a.margins.phase_crossover_w;
            d["phase_margin_deg"] = a.margins.phase_margin_deg;
            d["gain_crossover_w"] = a.margins.gain_crossover_w;
            d["closed_loop_poles"] = to_array(a.closed_loop_poles);
            d["closed_loop_stable"] = a.closed_loop_stable;
            return d;
          },
          py::arg("w"))
      .def(
          "g22_zeros",
          [](const ImSpeedLoop& l) { return to_array(im::zeros_G22(l.coefficients(), l.op.omega_e())); },
          "The zeros of G'22 (1/s), sorted by (re, im).")
      .def(
          "g22_rational",
          [](const ImSpeedLoop& l) {
            im::RealRational g = im::transfer_G22(l.setup.motor, l.coefficients(), l.op.omega_e());
            return std::make_pair(to_array(std::move(g.num)), to_array(std::move(g.den)));
          },
          "(num, den) of G'22 (9), coefficients in descending powers of s.")
      .def(
          "loop_rational",
          [](const ImSpeedLoop& l) {
            im::RealRational g = im::speed_loop(l.setup.motor, l.coefficients(), l.op.omega_e(),
                                                l.setup.rotor_flux, l.setup.speed);
            return std::make_pair(to_array(std::move(g.num)), to_array(std::move(g.den)));
          },
          "(num, den) of L(s) (10), coefficients in descending powers of s.")
      .def(
          "critical_frequency", [](const ImSpeedLoop& l) { return im::critical_frequency(l.coefficients()); },
          "w_c of (14) (electrical rad/s); condition (13) is w_e (w_e - w_c) > 0.");
}

void bind_testing_im(py::module_& m) {
  m.def("_im_phase_margin_at_least", [](const io::Config& c, double lo, double hi, int points, double pm_min,
                                        double slip, double w_min, double w_max, int w_points) {
    const im::AnalysisSetup s = im_setup(c);
    testing::CheckResult r;
    {
      py::gil_scoped_release release;
      r = testing::im_phase_margin_at_least(s, testing::Range{lo, hi, points}, pm_min, slip,
                                            testing::FrequencyBand{w_min, w_max, w_points});
    }
    return std::make_pair(r.ok, r.message);
  });
  m.def("_im_critical_frequency_zero", [](const io::Config& c, double lo, double hi, int points, double tol) {
    const im::AnalysisSetup s = im_setup(c);
    const testing::CheckResult r =
        testing::im_critical_frequency_zero(s, testing::Range{lo, hi, points}, tol);
    return std::make_pair(r.ok, r.message);
  });
  m.def("_im_map_stable", [](const io::Config& c, double lo, double hi, int points, double slip_lo,
                             double slip_hi, int slip_points, double tol) {
    const im::AnalysisSetup s = im_setup(c);
    testing::CheckResult r;
    {
      py::gil_scoped_release release;
      r = testing::im_map_stable(s, testing::Range{lo, hi, points},
                                 testing::Range{slip_lo, slip_hi, slip_points}, tol);
    }
    return std::make_pair(r.ok, r.message);
  });
}

}  // namespace obstab::python
