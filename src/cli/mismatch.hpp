#pragma once
// Parameter mismatch of an observer: the options --mismatch KEY=REL (the observer's copy of a motor
// parameter is (1 + REL) times the motor's), --vary KEY=LO:HI:N (a grid of relative errors of one
// key, a map axis) and --vary KEY=+-REL (a box of relative errors, the robust margin), generic over
// the motor family: each family gives its key list (MismatchSpec) and how a relative error of each
// key changes its parameter struct (MismatchKey<P>). Private to src/cli/.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"

namespace obstab::cli {

// The keys of one motor family that an observer parameter error may name.
struct MismatchSpec {
  std::string family;             // "im": the keys are "im.<name>"
  std::vector<std::string> keys;  // in the order they are applied
  // {key, keys it may not be given with} (e.g. a derived inductance and the ones it is made of)
  std::vector<std::pair<std::string, std::vector<std::string>>> exclusions;
  std::string key_list() const;  // "im.R_s, im.R_r, ..."
};

// Relative errors by key, in the order typed.
struct Mismatch {
  std::vector<std::pair<std::string, double>> entries;
  std::vector<std::string> typed;  // the text given per entry ("im.R_s=-0.1")
  bool empty() const { return entries.empty(); }
  bool has(const std::string& key) const;
  double rel(const std::string& key) const;  // 0 when not given
  void set(const std::string& key, double rel, const std::string& typed_text);
  std::string text() const;  // "im.R_s=-0.1, im.R_r=0.2" (as typed)
};

// Parses the values of a repeatable `option` ("--mismatch"), each KEY=REL. InputError
// "<option>: <typed>: <rule>" for a malformed value, a key of another motor family, an unknown key,
// a key given twice, keys given together that exclude each other, or REL not a finite number > -1.
Mismatch parse_mismatch(const std::string& option, const std::vector<std::string>& typed,
                        const MismatchSpec& spec);

// --vary KEY=LO:HI:N: N >= 2 relative errors from LO to HI (LO < HI, both > -1, N <= 100000).
struct MismatchAxis {
  std::string key;
  double lo = 0.0, hi = 0.0;
  long points = 0;
  std::string typed;
};
MismatchAxis parse_mismatch_axis(const std::string& option, const std::string& typed,
                                 const MismatchSpec& spec);

// --vary KEY=+-REL (repeatable): the box |rel_KEY| <= REL, 0 < REL < 1.
struct MismatchBox {
  std::vector<std::pair<std::string, double>> half_widths;
  std::vector<std::string> typed;
};
MismatchBox parse_mismatch_box(const std::string& option, const std::vector<std::string>& typed,
                               const MismatchSpec& spec);

// Checks that `key` may be given together with the keys of `given` (spec.exclusions, duplicates);
// InputError "<option>: <typed>: <rule>".
void require_compatible(const std::string& option, const std::string& typed, const std::string& key,
                        const std::vector<std::string>& given, const MismatchSpec& spec);

// How a relative error of a key changes the observer's copy of the parameters P: apply(observer,
// motor, rel) with observer the copy so far (the keys before it in the list applied).
template <class P>
struct MismatchKey {
  std::string key;
  std::function<void(P& observer, const P& motor, double rel)> apply;
};

// A copy of `motor` with the relative errors of `m` applied in the order of `keys`.
template <class P>
P apply_mismatch(const P& motor, const Mismatch& m, const std::vector<MismatchKey<P>>& keys) {
  P observer = motor;
  for (const MismatchKey<P>& k : keys)
    if (m.has(k.key)) k.apply(observer, motor, m.rel(k.key));
  return observer;
}

}  // namespace obstab::cli
