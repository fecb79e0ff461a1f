#include "obstab/io/tables.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <system_error>

#include "obstab/error.hpp"
#include "table_json.hpp"

namespace obstab::io {
namespace {

template <class... Ts>
struct Overload : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overload(Ts...) -> Overload<Ts...>;

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

[[noreturn]] void throw_non_finite(const Table::Column& column, std::size_t row, double value) {
  throw NonFiniteError(fmt::format(
      "refusing to write a non-finite value ({}) in column '{}', row {} (rows count from 0)",
      std::isnan(value) ? "NaN" : (value > 0 ? "+Inf" : "-Inf"), column.name, row));
}

void check_consistent(const Table& table) {
  const std::string why = table.validate();
  if (!why.empty()) throw std::logic_error("obstab::io::Table: " + why);
}

}  // namespace

Format parse_format(const std::string& text) {
  if (text == "csv") return Format::Csv;
  if (text == "json") return Format::Json;
  throw InputError("--format = " + text + ": must be csv or json");
}

const char* to_string(Format format) { return format == Format::Csv ? "csv" : "json"; }

Table& Table::add(Column column) {
  if (column.name.empty()) throw std::logic_error("obstab::io::Table: empty column name");
  for (const Column& c : columns_) {
    if (c.name == column.name) {
      throw std::logic_error("obstab::io::Table: duplicate column '" + column.name + "'");
    }
  }
  columns_.push_back(std::move(column));
  return *this;
}

Table& Table::add_double_column(const std::string& name, bool nullable) {
  return add({name, std::vector<double>{}, nullable});
}
Table& Table::add_int_column(const std::string& name) {
  return add({name, std::vector<std::int64_t>{}, false});
}
Table& Table::add_string_column(const std::string& name) {
  return add({name, std::vector<std::string>{}, false});
}
Table& Table::add_column(const std::string& name, std::vector<double> values, bool nullable) {
  return add({name, std::move(values), nullable});
}
Table& Table::add_column(const std::string& name, std::vector<std::int64_t> values) {
  return add({name, std::move(values), false});
}
Table& Table::add_column(const std::string& name, std::vector<std::string> values) {
  return add({name, std::move(values), false});
}

void Table::add_row(std::initializer_list<Cell> cells) { add_row(std::vector<Cell>(cells)); }

void Table::add_row(const std::vector<Cell>& cells) {
  if (cells.size() != columns_.size()) {
    throw std::logic_error(fmt::format("obstab::io::Table: row of {} cells for {} columns",
                                       cells.size(), columns_.size()));
  }
  // Check every cell first so that a bad row leaves the table unchanged.
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& v = cells[i].value();
    const bool ok = std::visit(
        Overload{[&v](const std::vector<double>&) { return !std::holds_alternative<std::string>(v); },
                 [&v](const std::vector<std::int64_t>&) { return std::holds_alternative<std::int64_t>(v); },
                 [&v](const std::vector<std::string>&) { return std::holds_alternative<std::string>(v); }},
        columns_[i].data);
    if (!ok) {
      throw std::logic_error("obstab::io::Table: cell of the wrong type for column '" +
                             columns_[i].name + "'");
    }
  }
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& v = cells[i].value();
    std::visit(Overload{[&v](std::vector<double>& d) {
                          d.push_back(std::holds_alternative<double>(v)
                                          ? std::get<double>(v)
                                          : static_cast<double>(std::get<std::int64_t>(v)));
                        },
                        [&v](std::vector<std::int64_t>& d) { d.push_back(std::get<std::int64_t>(v)); },
                        [&v](std::vector<std::string>& d) { d.push_back(std::get<std::string>(v)); }},
               columns_[i].data);
  }
}

std::size_t Table::rows() const {
  if (columns_.empty()) return 0;
  return std::visit([](const auto& d) { return d.size(); }, columns_.front().data);
}

std::string Table::validate() const {
  const std::size_t n = rows();
  for (const Column& c : columns_) {
    const std::size_t m = std::visit([](const auto& d) { return d.size(); }, c.data);
    if (m != n) {
      return fmt::format("column '{}' has {} rows, column '{}' has {}", c.name, m,
                         columns_.front().name, n);
    }
  }
  return "";
}

std::string to_csv(const Table& table) {
  check_consistent(table);
  const auto& cols = table.data();
  std::string out;
  for (std::size_t j = 0; j < cols.size(); ++j) out += (j ? "," : "") + csv_field(cols[j].name);
  out += "\n";
  for (std::size_t i = 0; i < table.rows(); ++i) {
    for (std::size_t j = 0; j < cols.size(); ++j) {
      if (j) out += ",";
      std::visit(Overload{[&](const std::vector<double>& d) {
                            if (!std::isfinite(d[i])) {
                              if (!cols[j].nullable) throw_non_finite(cols[j], i, d[i]);
                              return;  // empty field
                            }
                            out += fmt::format("{:.17g}", d[i]);
                          },
                          [&](const std::vector<std::int64_t>& d) { out += std::to_string(d[i]); },
                          [&](const std::vector<std::string>& d) { out += csv_field(d[i]); }},
                 cols[j].data);
    }
    out += "\n";
  }
  return out;
}

namespace detail {
Json table_to_json(const Table& table) {
  check_consistent(table);
  Json out = Json::object();
  for (const Table::Column& c : table.data()) {
    Json array = Json::array();
    std::visit(Overload{[&](const std::vector<double>& d) {
                          for (std::size_t i = 0; i < d.size(); ++i) {
                            if (std::isfinite(d[i])) {
                              array.push_back(d[i]);
                            } else if (c.nullable) {
                              array.push_back(nullptr);
                            } else {
                              throw_non_finite(c, i, d[i]);
                            }
                          }
                        },
                        [&](const std::vector<std::int64_t>& d) {
                          for (auto v : d) array.push_back(v);
                        },
                        [&](const std::vector<std::string>& d) {
                          for (const auto& v : d) array.push_back(v);
                        }},
               c.data);
    out[c.name] = std::move(array);
  }
  return out;
}

namespace {
template <class J>
void check_finite_impl(const J& j, const std::string& where) {
  if (j.is_number_float()) {
    const double v = j.template get<double>();
    if (!std::isfinite(v)) {
      throw NonFiniteError(fmt::format("refusing to write a non-finite value ({}) at JSON {}",
                                       std::isnan(v) ? "NaN" : (v > 0 ? "+Inf" : "-Inf"),
                                       where.empty() ? "/" : where));
    }
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) check_finite_impl(it.value(), where + "/" + it.key());
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) check_finite_impl(j[i], where + "/" + std::to_string(i));
  }
}
}  // namespace

void check_json_finite(const Json& j, const std::string& where) { check_finite_impl(j, where); }
void check_json_finite(const nlohmann::json& j, const std::string& where) { check_finite_impl(j, where); }

std::string dump_json(const Json& j) {
  check_json_finite(j, "");
  return j.dump() + "\n";
}
std::string dump_json(const nlohmann::json& j) {
  check_json_finite(j, "");
  return j.dump() + "\n";
}
}  // namespace detail

std::string to_json(const Table& table) { return detail::dump_json(detail::table_to_json(table)); }

std::string format_table(const Table& table, Format format) {
  return format == Format::Csv ? to_csv(table) : to_json(table);
}

void write_file_atomic(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const auto fail = [&path](const std::string& why) {
    throw InputError("--out " + path + ": cannot write (" + why + ")");
  };
  if (path.empty()) fail("empty file name");
  std::error_code ec;
  if (fs::is_directory(path, ec)) fail("is a directory");
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string temp = (dir / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
  std::vector<char> name(temp.begin(), temp.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) fail(std::generic_category().message(errno));
  temp = name.data();
  const auto cleanup_fail = [&](const std::string& why) {
    ::unlink(temp.c_str());
    fail(why);
  };
  // mkstemp creates the file 0600; give it the usual permissions (0666 & ~umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  if (::fchmod(fd, 0666 & ~mask) != 0) {
    const int err = errno;
    ::close(fd);
    cleanup_fail(std::generic_category().message(err));
  }
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      cleanup_fail(std::generic_category().message(err));
    }
    written += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) cleanup_fail(std::generic_category().message(errno));
  if (std::rename(temp.c_str(), path.c_str()) != 0) cleanup_fail(std::generic_category().message(errno));
}

void write_output(const std::string& content, const std::string& path) {
  if (path.empty() || path == "-") {
    std::cout << content;
    std::cout.flush();
    if (!std::cout) throw InputError("--out -: cannot write to stdout");
    return;
  }
  write_file_atomic(path, content);
}

}  // namespace obstab::io
