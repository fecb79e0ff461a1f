#include "obstab/version.hpp"

namespace obstab {
const char* version() { return OBSTAB_VERSION; }
}  // namespace obstab
