// Uses the installed obstab the way a user would: public headers only, obstab::obstab only.
#include <Eigen/Dense>
#include <iostream>
#include <obstab/error.hpp>
#include <obstab/io/config.hpp>
#include <obstab/io/tables.hpp>
#include <obstab/version.hpp>
#include <string>

int main() {
  obstab::io::Schema schema;
  schema.add_double("motor.L_d", 0.036, "H", "> 0", "d-axis inductance");
  obstab::io::Config config(schema);
  config.merge_toml("[motor]\nL_d = 0.05\n", "consumer.toml");  // toml++ through libobstab
  bool rejected = false;
  try {
    config.set("motor.L_d=-1");
  } catch (const obstab::InputError& e) {
    rejected = std::string(e.what()) == "set: motor.L_d = -1: must be > 0 (H)";
  }
  obstab::io::Table table;
  const Eigen::Vector2d x(config.get_double("motor.L_d"), 2.0);  // Eigen through obstab::obstab
  table.add_column("x", std::vector<double>{x(0), x(1)});
  const std::string csv = obstab::io::to_csv(table);  // fmt through libobstab
  const bool ok = rejected && csv == "x\n0.05\n2\n" && std::string(obstab::version()) == OBSTAB_VERSION;
  std::cout << "obstab " << OBSTAB_VERSION << " consumer: " << (ok ? "ok" : "FAILED") << "\n";
  return ok ? 0 : 1;
}
