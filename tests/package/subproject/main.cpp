// A program on one layer of obstab added with add_subdirectory: obstab::io only (configuration
// schema, TOML through the library, CSV tables), and the version header.
#include <iostream>
#include <obstab/error.hpp>
#include <obstab/io/config.hpp>
#include <obstab/io/tables.hpp>
#include <obstab/version.hpp>
#include <string>
#include <vector>

int main() {
  obstab::io::Schema schema;
  schema.add_double("drive.U_N", 400.0, "V", "> 0", "rated voltage");
  obstab::io::Config config(schema);
  config.merge_toml("[drive]\nU_N = 230\n", "subproject.toml");
  bool rejected = false;
  try {
    config.set("drive.U_N=0");
  } catch (const obstab::InputError& e) {
    rejected = std::string(e.what()).find("drive.U_N = 0: must be > 0 (V)") != std::string::npos;
  }
  obstab::io::Table table;
  table.add_column("U_N", std::vector<double>{config.get_double("drive.U_N")});
  const std::string csv = obstab::io::to_csv(table);
  const bool ok = rejected && csv == "U_N\n230\n" && std::string(OBSTAB_VERSION).size() >= 5;
  std::cout << "obstab " << OBSTAB_VERSION << " subproject: " << (ok ? "ok" : "FAILED") << "\n";
  return ok ? 0 : 1;
}
