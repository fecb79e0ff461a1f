#pragma once
// Internal to obstab (library and the obstab command): JSON helpers shared by io/tables.cpp and
// src/cli/. Not installed: nlohmann_json is not a public dependency of the library.
#include <nlohmann/json.hpp>
#include <string>

#include "obstab/io/tables.hpp"

namespace obstab::io::detail {

// JSON documents keep the insertion order of their keys (columns in column order, fields in the
// order a command adds them).
using Json = nlohmann::ordered_json;

// The column-oriented JSON object of a table (see io/tables.hpp). Throws NonFiniteError.
Json table_to_json(const Table& table);
// Throws NonFiniteError naming the JSON pointer of the first NaN or Inf in j.
void check_json_finite(const Json& j, const std::string& where);
void check_json_finite(const nlohmann::json& j, const std::string& where);
// check_json_finite, then the compact form of j.dump() with every double in the shortest form that
// reads back exactly (fmt's "{}", with ".0" added where that would read as an integer), then a
// newline.
std::string dump_json(const Json& j);
std::string dump_json(const nlohmann::json& j);

}  // namespace obstab::io::detail
