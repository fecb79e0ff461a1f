#pragma once
// The sampled-drive mechanism shared by the PMSM and induction-motor drives (one mechanism, two
// machines), structured like a real drive and like the Python library motulator:
//
//   continuous plant x' = f(t, x, u)   integrated by RK4 on `substeps` equal sub-steps of T_s,
//   zero-order hold                    u is constant on [t_k, t_k+1), t_k = k T_s,
//   optional computational delay       the reference computed from the samples at t_k is applied
//                                      on [t_k+1, t_k+2) (one sample, as in a DSP drive),
//   discrete controller                called once per sampling period with the measurements
//                                      taken at t_k.
//
// Order of one sampling period k (SampledDrive::step):
//   1. y_k = plant.measure(t_k, x_k)
//   2. u_ref_k = controller.update(t_k, y_k)
//   3. u_k = computational_delay ? u_ref_(k-1) : u_ref_k   (u_ref_(-1) = the initial input)
//   4. recorder(t_k, x_k, u_k)                     (only in run_until, every record_every samples)
//   5. plant.begin_interval(t_k) if the plant has it; x_(k+1) = RK4 over [t_k, t_k+1), u_k held
//
// Plant requirements (a class, or anything with these members):
//   using State = ...;          // e.g. Eigen::Matrix<double, 4, 1>
//   using Input = ...;          // the held (inverter output) quantity, e.g. Eigen::Vector2d
//   using Measurement = ...;    // what the controller sees
//   State derivative(double t, const State& x, const Input& u) const;   // continuous dynamics;
//                               // exogenous inputs (load torque, parameter steps) are functions
//                               // of t inside the plant. Make their steps coincide with t_k.
//   Measurement measure(double t, const State& x) const;
//   void begin_interval(double t_k);   // OPTIONAL: called before the integration over
//                               // [t_k, t_k+1). A plant with piecewise-constant exogenous inputs
//                               // (load steps, parameter steps) should sample them here and hold
//                               // them over the interval: otherwise the last RK4 stage, evaluated
//                               // at t_k+1, already sees a step that happens at t_k+1, an O(h)
//                               // error. Steps then act at sampling instants.
// Controller requirements:
//   Plant::Input update(double t_k, const Plant::Measurement& y);  // owns its own state
// Inverter limits (DC link) belong to the controller's modulator stage: update() returns the
// voltage the inverter can produce, which is also what an observer needs to know.
//
// Plant and controller are held by reference: the caller keeps them, can inspect them between
// steps (recording estimates) and can step the drive manually. The time is computed as k T_s
// (no accumulated rounding).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>

#include "obstab/sim/integrators.hpp"

namespace obstab::sim {

struct SampledDriveOptions {
  double sampling_period = 200e-6;  // T_s (s), > 0 and finite; 200 us = 5 kHz
  int substeps = 4;                 // RK4 steps of the plant per sampling period, 1..10000
  bool computational_delay = true;  // true: one-sample delay between sampling and actuation
  int record_every = 1;             // run_until records every n-th sample, >= 1
  std::string validate() const;     // "" when valid (src/sim/sampled_drive.cpp)
};

namespace detail {
template <class P, class = void>
struct has_begin_interval : std::false_type {};
template <class P>
struct has_begin_interval<P, std::void_t<decltype(std::declval<P&>().begin_interval(0.0))>> : std::true_type {
};
}  // namespace detail

template <class Plant, class Controller>
class SampledDrive {
 public:
  using State = typename Plant::State;
  using Input = typename Plant::Input;

  // Throws obstab::InputError when options are invalid.
  SampledDrive(Plant& plant, Controller& controller, State x0, Input u_initial,
               const SampledDriveOptions& options)
      : plant_(plant),
        controller_(controller),
        options_(checked(options)),
        x_(std::move(x0)),
        u_applied_(u_initial),
        u_pending_(std::move(u_initial)) {}

  // One sampling period without recording.
  void step() {
    step_impl([](double, const State&, const Input&) {});
  }

  // Steps until the time reaches t_end (the last sample taken is the one at t < t_end, so
  // run_until(1.0) from t = 0 with T_s = 1e-3 takes 1000 samples and ends at t = 1.0).
  // recorder(t_k, x_k, u_k) is called at samples k with k % record_every == 0.
  template <class Recorder>
  void run_until(double t_end, Recorder&& recorder) {
    const std::int64_t k_end = samples_until(t_end);
    while (k_ < k_end) {
      if (k_ % options_.record_every == 0) {
        step_impl(recorder);
      } else {
        step();
      }
    }
  }
  void run_until(double t_end) {
    const std::int64_t k_end = samples_until(t_end);
    while (k_ < k_end) step();
  }

  double time() const { return static_cast<double>(k_) * options_.sampling_period; }
  std::int64_t sample_index() const { return k_; }
  const State& state() const { return x_; }
  State& state() { return x_; }  // for scenario scripts that perturb the plant state
  const Input& applied_input() const { return u_applied_; }  // u on the last step taken
  const SampledDriveOptions& options() const { return options_; }
  Plant& plant() { return plant_; }
  Controller& controller() { return controller_; }

 private:
  static const SampledDriveOptions& checked(const SampledDriveOptions& o);

  std::int64_t samples_until(double t_end) const {
    // Number of samples with t_k < t_end (a relative guard absorbs rounding of t_end / T_s).
    const double n = t_end / options_.sampling_period;
    auto k = static_cast<std::int64_t>(std::ceil(n - 1e-9 * std::max(1.0, std::abs(n))));
    return k < 0 ? 0 : k;
  }

  template <class Recorder>
  void step_impl(Recorder&& recorder) {
    const double T_s = options_.sampling_period;
    const double t_k = static_cast<double>(k_) * T_s;
    const auto y = plant_.measure(t_k, x_);
    Input u_ref = controller_.update(t_k, y);
    if (options_.computational_delay) {
      u_applied_ = std::move(u_pending_);
      u_pending_ = std::move(u_ref);
    } else {
      u_applied_ = std::move(u_ref);
    }
    recorder(t_k, static_cast<const State&>(x_), static_cast<const Input&>(u_applied_));
    if constexpr (detail::has_begin_interval<Plant>::value) plant_.begin_interval(t_k);
    const Input& u = u_applied_;
    const Plant& plant = plant_;
    auto f = [&plant, &u](double t, const State& x) { return State(plant.derivative(t, x, u)); };
    x_ = rk4_integrate(f, t_k, x_, t_k + T_s, options_.substeps);
    ++k_;
  }

  Plant& plant_;
  Controller& controller_;
  SampledDriveOptions options_;
  State x_;
  Input u_applied_;
  Input u_pending_;
  std::int64_t k_ = 0;
};

// Validates once at construction (throws obstab::InputError with the validate() message).
void throw_if_invalid_sampled_drive_options(const SampledDriveOptions& options);

template <class Plant, class Controller>
const SampledDriveOptions& SampledDrive<Plant, Controller>::checked(const SampledDriveOptions& o) {
  throw_if_invalid_sampled_drive_options(o);
  return o;
}

}  // namespace obstab::sim
