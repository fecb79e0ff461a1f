#pragma once
// The configuration schema of the four library modules that register keys (pmsm, im and the two
// drive simulations), as src/cli registers them without the CLI's own analysis.* keys.
#include "obstab/im/config.hpp"
#include "obstab/io/config.hpp"
#include "obstab/pmsm/config.hpp"
#include "obstab/sim/im_drive.hpp"
#include "obstab/sim/pmsm_config.hpp"

namespace obstab::test_support {

/// Built once; the Configs of the tests refer to it.
inline const io::Schema& module_schema() {
  static const io::Schema s = [] {
    io::Schema x;
    pmsm::register_config(x);
    im::register_config(x);
    sim::register_im_drive_config(x);
    sim::register_pmsm_drive_config(x);
    return x;
  }();
  return s;
}

}  // namespace obstab::test_support
