// obstab command-line tool (placeholder until the CLI skeleton lands).
#include <iostream>

#include "obstab/version.hpp"

int main() {
  std::cout << "obstab " << OBSTAB_VERSION << "\n";
  return 0;
}
