// Configuration keys of the IM module. See include/obstab/im/config.hpp.
#include "obstab/im/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fields.hpp"
#include "obstab/error.hpp"

#include "obstab/im/plausibility.hpp"

namespace obstab::im {
namespace {

// The Table I motor and its rated rotor flux: the reference of the derived gains (each rule is
// the paper's value times ratios of this motor's quantities to Table I's, so that Table I gives
// the paper's values exactly).
const MotorParameters& table_i() {
  static const MotorParameters m;
  return m;
}

// The keys the user set (--config, --set) from which `key` is derived, through derived keys that
// keep their rule's value: " (from im.U_N = 1e+308)", or "" when there are none.
std::string user_inputs_of(const io::Config& c, const std::string& key) {
  std::vector<std::string> found, todo{key};
  std::vector<std::string> seen;
  while (!todo.empty()) {
    const std::string k = todo.back();
    todo.pop_back();
    if (std::find(seen.begin(), seen.end(), k) != seen.end()) continue;
    seen.push_back(k);
    const io::KeySpec* spec = c.schema().find(k);
    if (spec == nullptr) continue;
    if (k != key && c.user_set(k)) {
      const std::string value = spec->type == io::ValueType::real      ? format_value(c.get_double(k))
                                : spec->type == io::ValueType::integer ? std::to_string(c.get_int(k))
                                : spec->type == io::ValueType::boolean ? (c.get_bool(k) ? "true" : "false")
                                                                       : c.get_string(k);
      found.push_back(k + " = " + value);
      continue;
    }
    if (spec->derived() && c.origin(k) == "derived")
      for (const std::string& in : spec->derivation->inputs) todo.push_back(in);
  }
  std::string out;
  for (const std::string& f : found) out += (out.empty() ? "" : ", ") + f;
  return out.empty() ? out : " (from " + out + ")";
}

// Of the keys a and b, the one the user set; when both or neither are, prefer_a decides.
const char* culprit(const io::Config& c, const char* a, const char* b, bool prefer_a) {
  if (c.user_set(a) != c.user_set(b)) return c.user_set(a) ? a : b;
  return prefer_a ? a : b;
}

// The cross-field rules of the motor that depend on which key was given, naming the key the user
// typed: the leakage split of im.L_m and im.L_sigma (when im.L_s and im.L_r are derived) and the
// rated speed below the synchronous speed. "" when they hold (or a field rule fails: validate()).
std::string motor_input_message(const io::Config& c) {
  const double L_m = c.get_double("im.L_m"), L_sigma = c.get_double("im.L_sigma");
  if (!c.has("im.L_s") && L_m > 0 && L_sigma > 0 && std::isfinite(L_m) && std::isfinite(L_sigma)) {
    const double L = split_leakage(L_m, L_sigma, parse_leakage_split(c.get_string("im.leakage_split"))).L_s;
    if (!std::isfinite(L)) {
      const char* key = culprit(c, "im.L_m", "im.L_sigma", L_m >= L_sigma);
      return rule_message(
          key, c.get_double(key),
          "too large: the derived im.L_s = im.L_r = (L_sigma + sqrt(L_sigma^2 + 4 L_m^2)) / 2 "
          "overflows double precision (H)");
    }
    if (!(L_m < L)) {
      const char* key = culprit(c, "im.L_sigma", "im.L_m", true);
      const char* other = key == std::string("im.L_m") ? "im.L_sigma" : "im.L_m";
      return rule_message(key, c.get_double(key),
                          std::string(key == std::string("im.L_m") ? "too large" : "too small") +
                              " against " + other + " = " + format_value(c.get_double(other)) +
                              ": the derived im.L_s = im.L_r round to im.L_m, so sigma = 1 - L_m^2/(L_s L_r) "
                              "is 0 in double precision; it must be > 0 (H)");
    }
  }
  const MotorParameters m = read_motor(c);
  if (!io::fields::check_fields(detail::motor_fields(), m, detail::kFieldStyle).empty()) return "";
  const double sync_rpm = 60.0 * m.f_N / m.pole_pairs();
  if (m.poles >= 2 && m.poles % 2 == 0 && !(m.rated_rpm < sync_rpm) && !c.user_set("im.rated_rpm")) {
    const char* key = culprit(c, "im.poles", "im.f_N", true);
    if (c.user_set(key)) {
      const std::string value =
          key == std::string("im.poles") ? std::to_string(m.poles) : format_value(m.f_N);
      return std::string(key) + " = " + value +
             ": gives the synchronous speed 60 f_N/(poles/2) = " + format_value(sync_rpm) +
             " r/min, which must be > im.rated_rpm = " + format_value(m.rated_rpm) + " (r/min)";
    }
  }
  return "";
}

MotorParameters valid_motor(const io::Config& c) {
  const MotorParameters m = read_motor(c);
  throw_if_invalid(m.validate());
  return m;
}

}  // namespace

namespace detail {

double derived_rotor_flux(const io::Config& c) { return rated_rotor_flux(valid_motor(c)); }

// Paper 002's speed adaptation, K_P = 5, K_I = 6000, acts on |lambda_r|^2 G'22(s) (10). Above the
// observer poles G'22(s) ~ 1/(c s), so the open loop L(s) = |lambda_r|^2 G'22 (K_P + K_I/s) crosses
// over near w_sp = K_P |lambda_r|^2 / c (Table I: 5 x 0.43338^2 / 6.1673 mH = 152.3 rad/s = 0.404 x
// 2 pi 60 Hz) with its PI zero at K_I / K_P = 1200 rad/s = 3.18 x 2 pi 60 Hz. The derived gains keep
// both in proportion to the motor's rated frequency (the observer poles follow the speed).
double derived_speed_K_P(const io::Config& c) {
  const MotorParameters m = valid_motor(c);
  const double flux_ratio = rated_rotor_flux(table_i()) / c.get_double("im.rotor_flux");
  return SpeedLoopOptions{}.K_P *
         ((m.f_N / table_i().f_N) * (m.c() / table_i().c()) * (flux_ratio * flux_ratio));
}

double derived_speed_K_I(const io::Config& c) {
  const SpeedLoopOptions paper;
  return c.get_double("im.speed.K_P") * (paper.K_I / paper.K_P) * (c.get_double("im.f_N") / table_i().f_N);
}

double derived_wn_min(const io::Config& c) {
  return ObserverOptions{}.wn_min * (c.get_double("im.f_N") / table_i().f_N);
}

}  // namespace detail

const char* const kRotorFluxRule =
    "rated voltage at rated speed and slip: sqrt(2/3) U_N / |u_s/|lambda_r|| (im::rated_rotor_flux; Table I: "
    "0.43338 Vs)";
const char* const kSpeedKpRule =
    "paper's K_P = 5 scaled to keep the loop crossover K_P |lambda_r|^2 / c = 0.404 x 2 pi f_N: "
    "K_P = 5 (f_N / 60 Hz) (c / 6.1673 mH) (0.43338 Vs / |lambda_r|)^2, c = sigma L_s L_r / L_m";
const char* const kSpeedKiRule =
    "paper's PI zero K_I / K_P = 1200 rad/s scaled to 3.18 x 2 pi f_N: K_I = 1200 K_P (f_N / 60 Hz)";
const char* const kWnMinRule =
    "1/6 of the rated frequency as for Table I: wn_min = 2 pi 10 Hz x (f_N / 60 Hz)";

void register_config(io::Schema& s) {
  // The keys of the three structs, from their field lists (src/im/fields.hpp).
  io::fields::add_fields(s, detail::motor_fields());
  io::fields::add_fields(s, detail::observer_fields());
  io::fields::add_fields(s, detail::speed_loop_fields());
  s.add_exclusion("im.L_sigma", {"im.L_s", "im.L_r"}, "give either im.L_sigma or im.L_s and im.L_r");
  s.set_default_source("im", "paper 002 Table I");
  s.set_default_source("im.leakage_split", "obstab assumption: Table I gives sigma L_s only");
  s.set_default_source("im.observer", "paper 002 Section III");
  s.set_default_source("im.observer.pole1_re", "obstab example poles");
  s.set_default_source("im.observer.pole1_im", "obstab example poles");
  s.set_default_source("im.observer.pole2_re", "obstab example poles");
  s.set_default_source("im.observer.pole2_im", "obstab example poles");
  s.add_motor_family("im", "paper 002",
                     {"im.R_s", "im.R_r", "im.L_m", "im.L_sigma", "im.L_s", "im.L_r", "im.poles", "im.f_N",
                      "im.U_N", "im.I_N", "im.rated_rpm", "im.P_N"});
  const auto poles_method = [](const io::Config& c) { return c.get_string("im.observer.method") == "poles"; };
  for (const char* k :
       {"im.observer.pole1_re", "im.observer.pole1_im", "im.observer.pole2_re", "im.observer.pole2_im"})
    s.mark_paper_value("im", k, poles_method);
  s.add_check("im.L_s and im.L_r given together", [](const io::Config& c) -> std::string {
    if (c.has("im.L_s") != c.has("im.L_r"))
      return std::string(c.has("im.L_s") ? "im.L_s" : "im.L_r") + " = " +
             io::format_value(c.get_double(c.has("im.L_s") ? "im.L_s" : "im.L_r")) +
             ": give im.L_s and im.L_r together (or neither, to derive them from im.L_sigma)";
    return "";
  });
  s.add_check("im motor parameters", [](const io::Config& c) -> std::string {
    if (c.has("im.L_s") != c.has("im.L_r")) return "";  // reported by the check above
    const std::string why = motor_input_message(c);
    return why.empty() ? read_motor(c).validate() : why;
  });
  s.add_check("im speed loop", [](const io::Config& c) -> std::string {
    const std::string why = read_speed_loop(c).validate();
    if (why.empty() || c.user_set("im.speed.K_P")) return why;
    // A derived gain that underflows to 0 (a huge rotor flux): name the keys it was derived from.
    const std::size_t colon = why.find(": ");
    const std::string from = user_inputs_of(c, "im.speed.K_P");
    return colon == std::string::npos || from.empty() ? why : why.substr(0, colon) + from + why.substr(colon);
  });
  register_plausibility(s);
}

MotorParameters read_motor(const io::Config& c) {
  MotorParameters m;
  io::fields::read_fields(c, detail::motor_fields(), m);  // all but the optional L_s, L_r
  if (c.has("im.L_s") && c.has("im.L_r")) {
    m.L_s = c.get_double("im.L_s");
    m.L_r = c.get_double("im.L_r");
  } else {
    const auto l = split_leakage(m.L_m, c.get_double("im.L_sigma"),
                                 parse_leakage_split(c.get_string("im.leakage_split")));
    m.L_s = l.L_s;
    m.L_r = l.L_r;
  }
  return m;
}

ObserverOptions read_observer(const io::Config& c) {
  ObserverOptions o;
  io::fields::read_fields(c, detail::observer_fields(), o);
  return o;
}

SpeedLoopOptions read_speed_loop(const io::Config& c) {
  SpeedLoopOptions s;
  io::fields::read_fields(c, detail::speed_loop_fields(), s);
  return s;
}

double read_rotor_flux(const io::Config& c) { return c.get_double("im.rotor_flux"); }

namespace {
bool same(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }
}  // namespace

bool is_paper_motor(const io::Config& config) {
  const MotorParameters m = read_motor(config);
  const MotorParameters t;  // Table I, equal leakage split
  return same(m.R_s, t.R_s) && same(m.R_r, t.R_r) && same(m.L_m, t.L_m) && same(m.L_s, t.L_s) &&
         same(m.L_r, t.L_r) && m.poles == t.poles && same(m.f_N, t.f_N) && same(m.U_N, t.U_N) &&
         same(m.I_N, t.I_N) && same(m.rated_rpm, t.rated_rpm) && same(m.P_N, t.P_N);
}

std::string motor_summary(const MotorParameters& m) {
  return fmt::format(
      "R_s = {:.4g} Ohm, R_r = {:.4g} Ohm, L_m = {:.4g} mH, L_s = {:.4g} mH, L_r = {:.4g} mH, {} poles, "
      "U_N = {:.4g} V, f_N = {:.4g} Hz, I_N = {:.4g} A, {:.4g} r/min, P_N = {:.4g} W",
      m.R_s, m.R_r, m.L_m * 1e3, m.L_s * 1e3, m.L_r * 1e3, m.poles, m.U_N, m.f_N, m.I_N, m.rated_rpm, m.P_N);
}

std::string motor_identity(const io::Config& config) {
  return is_paper_motor(config) ? "paper 002, Table I"
                                : "your motor (" + motor_summary(read_motor(config)) + ")";
}

}  // namespace obstab::im
