#pragma once
// Internal to obstab (library and the obstab command): JSON helpers shared by io/tables.cpp and
// src/cli/. Not installed: nlohmann_json is not a public dependency of the library.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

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

// A JSON document written to out while it is produced, in chunks of about 1 MB, for documents too
// large to build as a Json first: the caller writes the punctuation and keys (raw) and the
// numbers, which come out as dump_json writes them (number: shortest form with ".0" where it
// would read as an integer). The caller checks that every number is finite before the first one
// (number() throws NonFiniteError, but earlier chunks may have gone out) and commits out after
// finish().
class JsonStream {
 public:
  explicit JsonStream(OutputFile& out) : out_(out) { buffer_.reserve(kChunk + 256); }
  JsonStream& raw(std::string_view text);
  JsonStream& string(const std::string& text);  // quoted and escaped as nlohmann writes it
  JsonStream& number(double value);
  JsonStream& integer(long long value);
  void finish();  // writes what is buffered

 private:
  static constexpr std::size_t kChunk = std::size_t{1} << 20;
  void maybe_flush();
  OutputFile& out_;
  std::string buffer_;
};

}  // namespace obstab::io::detail
