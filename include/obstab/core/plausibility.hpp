#pragma once
// Plausibility findings about motor data: a dimensionless quantity derived from the data (a
// per-unit impedance, a time constant times the base frequency, a ratio of rated values) compared
// with the range real motors have. The motor modules define the checks (pmsm/plausibility.hpp,
// im/plausibility.hpp); this header holds the shared finding type and the rules that decide which
// configuration key a finding names.
//
// Naming rule. A quantity usually depends on several keys (R_s / Z_B on R_s, U_N and I_N). Each
// check lists them as candidates, likeliest culprit first. Given which keys the user set
// (`changed`, e.g. Config::origin(key) != "default"):
//   - a check whose keys are all unchanged says nothing (the embedded defaults are silent);
//   - exactly one candidate changed: that one is named (one edited value explains the finding);
//   - otherwise, when a rating (U_N, I_N, f_N, poles, rated speed) is among the changed candidates
//     (the user describes another motor), an unchanged "informative" candidate (T_N, P_N, the
//     operating flux: easy to leave at the paper's value) is named;
//   - otherwise the first changed candidate.
// Without `changed` (a library call on a MotorParameters) every key counts as changed and the
// first candidate is named. A check that involves a key an earlier warning named is not reported
// (one slip of one value gives one warning, not one per quantity it distorts; the next run shows
// what remains once it is fixed), so the checks are listed single-key ones first.
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace obstab::core {

// True when the user gave the key a value; an empty function means "every key".
using ChangedKeys = std::function<bool(const std::string& key)>;

// One key a finding may name, with the hints for a quantity above / below its range.
struct PlausibilityCandidate {
  std::string key;           // "pmsm.L_d"
  double value = 0;          // its value (as the motor data hold it)
  std::string hint_high;     // hint when the quantity is above its range ("is it in mH?")
  std::string hint_low;      // hint when the quantity is below its range
  bool informative = false;  // a value easily left at the paper's default (see above)
  bool rating = false;       // a nameplate rating (U_N, I_N, f_N, poles, rated speed)
};

// One finding: "<key> = <key_value>: <quantity> = <value>, usually <low> to <high>; <hint>" for a
// warning, "<key> = <key_value>: <quantity> = <value>, must be <= <high> (<reason>); <hint>" for an
// error (low is then -inf and reason non-empty).
struct PlausibilityFinding {
  std::string key;
  double key_value = 0;
  std::string quantity;           // e.g. "L_d / L_B"
  double value = 0;               // the derived quantity
  double low = 0;                 // usual range (warning) or -inf (error)
  double high = 0;                // usual upper bound (warning) or the limit (error)
  std::string reason;             // error only: why the limit is a physical bound
  std::string hint;               // the chosen candidate's hint ("" when none)
  std::vector<std::string> keys;  // every candidate key of the check
  std::string message() const;
};

// The candidate with its two hints exchanged, for a quantity that falls as the key's value rises
// (R_s in omega_B L / R_s).
PlausibilityCandidate flipped(PlausibilityCandidate candidate);

// The candidate the naming rule picks; nullptr when no candidate changed.
const PlausibilityCandidate* pick_candidate(const std::vector<PlausibilityCandidate>& candidates,
                                            const ChangedKeys& changed);

// Collects the warnings of a sequence of range checks, applying the naming and deduplication rules.
class PlausibilityChecker {
 public:
  explicit PlausibilityChecker(ChangedKeys changed) : changed_(std::move(changed)) {}
  // Warns when value lies outside [low, high] (a non-finite value always warns).
  void range(const std::string& quantity, double value, double low, double high,
             const std::vector<PlausibilityCandidate>& candidates);
  const std::vector<PlausibilityFinding>& warnings() const { return warnings_; }

 private:
  ChangedKeys changed_;
  std::vector<PlausibilityFinding> warnings_;
  std::vector<std::string> named_;
};

// The error finding when value > limit (or is not finite), else nothing (empty key). Named by
// pick_candidate; when no candidate changed, the first is named (an error is never silent).
PlausibilityFinding limit_error(const std::string& quantity, double value, double limit,
                                const std::string& reason,
                                const std::vector<PlausibilityCandidate>& candidates,
                                const ChangedKeys& changed);

// The value of a numeric configuration key as it was set, or nothing (unknown, absent or not
// numeric); the motor modules pass one over their io::Config.
using KeyValue = std::function<std::optional<double>(const std::string& key)>;

// Replaces the finding's key_value by value_of(finding.key) when that gives a value: a derived
// field such as im.L_sigma = sigma L_s is then shown exactly as it was set.
void take_config_value(PlausibilityFinding& finding, const KeyValue& value_of);

// The findings' messages, one per finding.
std::vector<std::string> messages(const std::vector<PlausibilityFinding>& findings);

}  // namespace obstab::core
