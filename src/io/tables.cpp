#include "obstab/io/tables.hpp"

#include <fmt/compile.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <deque>
#include <exception>
#include <iterator>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string_view>
#include <system_error>
#include <thread>
#include <utility>

#include "binary_formats.hpp"
#include "obstab/error.hpp"
#include "obstab/io/arrays.hpp"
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

// A finite double in the shortest form that reads back exactly (fmt's "{}").
// The longest such form, "-2.2250738585072014e-308", has 24 characters.
std::size_t format_double(char (&number)[32], double value) {
  return static_cast<std::size_t>(fmt::format_to(number, FMT_COMPILE("{}"), value) - number);
}
void append_double(std::string& out, double value) {
  char number[32];
  out.append(number, format_double(number, value));
}

// The same in JSON, where a number without '.' or an exponent would read back as an integer:
// "1" becomes "1.0".
void append_json_double(std::string& out, double value) {
  const std::size_t start = out.size();
  append_double(out, value);
  if (out.find_first_of(".e", start) == std::string::npos) out += ".0";
}

[[noreturn]] void throw_non_finite(const Table::Column& column, std::size_t row, double value) {
  throw NonFiniteError(
      fmt::format("refusing to write a non-finite value ({}) in column '{}', row {} (rows count from 0)",
                  std::isnan(value) ? "NaN" : (value > 0 ? "+Inf" : "-Inf"), column.name, row));
}

void check_consistent(const Table& table) {
  const std::string why = table.validate();
  if (!why.empty()) throw std::logic_error("obstab::io::Table: " + why);
}

}  // namespace

Format parse_format(const std::string& text) {
  if (text == "csv") return Format::csv;
  if (text == "json") return Format::json;
  if (text == "npy") return Format::npy;
  if (text == "mat") return Format::mat;
  throw FieldError("io::parse_format::text", text, "must be csv, json, npy or mat");
}

const char* to_string(Format format) {
  switch (format) {
    case Format::csv:
      return "csv";
    case Format::json:
      return "json";
    case Format::npy:
      return "npy";
    case Format::mat:
      return "mat";
  }
  return "csv";
}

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

void Table::add_row(const Cell* cells, std::size_t count) {
  if (count != columns_.size()) {
    throw std::logic_error(
        fmt::format("obstab::io::Table: row of {} cells for {} columns", count, columns_.size()));
  }
  // Check every cell first so that a bad row leaves the table unchanged.
  for (std::size_t i = 0; i < count; ++i) {
    const auto& v = cells[i].value();
    const bool ok = std::visit(
        Overload{[&v](const std::vector<double>&) { return !std::holds_alternative<std::string>(v); },
                 [&v](const std::vector<std::int64_t>&) { return std::holds_alternative<std::int64_t>(v); },
                 [&v](const std::vector<std::string>&) { return std::holds_alternative<std::string>(v); }},
        columns_[i].data);
    if (!ok) {
      throw std::logic_error("obstab::io::Table: cell of the wrong type for column '" + columns_[i].name +
                             "'");
    }
  }
  for (std::size_t i = 0; i < count; ++i) {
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
      return fmt::format("column '{}' has {} rows, column '{}' has {}", c.name, m, columns_.front().name, n);
    }
  }
  return "";
}

namespace {

// The first non-finite value of a strict column, thrown before anything is written, so that a
// refused table leaves nothing behind on any output (also a pipe or terminal, which cannot be
// taken back).
void check_strict_columns(const Table& table) {
  for (const Table::Column& c : table.data()) {
    if (c.nullable) continue;
    if (const auto* d = std::get_if<std::vector<double>>(&c.data)) {
      for (std::size_t i = 0; i < d->size(); ++i) {
        if (!std::isfinite((*d)[i])) throw_non_finite(c, i, (*d)[i]);
      }
    }
  }
}

// Formats a table into a bounded buffer and hands it to sink(const char*, size_t) whenever it
// fills: the memory used for the text is a fixed chunk, whatever the size of the table.
template <class Sink>
class ChunkWriter {
 public:
  explicit ChunkWriter(Sink& sink) : sink_(sink) { buffer_.reserve(kChunk + 256); }
  void put(char c) {
    buffer_.push_back(c);
    maybe_flush();
  }
  void put(std::string_view s) {
    buffer_.append(s.data(), s.size());
    maybe_flush();
  }
  void put_double(double v) {
    append_double(buffer_, v);
    maybe_flush();
  }
  void put_json_double(double v) {
    append_json_double(buffer_, v);
    maybe_flush();
  }
  template <class... Args>
  void put_format(fmt::format_string<Args...> f, Args&&... args) {
    fmt::format_to(std::back_inserter(buffer_), f, std::forward<Args>(args)...);
    maybe_flush();
  }
  void flush() {
    if (!buffer_.empty()) sink_(buffer_.data(), buffer_.size());
    buffer_.clear();
  }

 private:
  static constexpr std::size_t kChunk = std::size_t{1} << 20;
  void maybe_flush() {
    if (buffer_.size() >= kChunk) flush();
  }
  Sink& sink_;
  std::string buffer_;
};

template <class Sink>
void format_csv(const Table& table, Sink& sink) {
  check_consistent(table);
  check_strict_columns(table);
  const auto& cols = table.data();
  ChunkWriter<Sink> w(sink);
  for (std::size_t j = 0; j < cols.size(); ++j) {
    if (j) w.put(',');
    w.put(csv_field(cols[j].name));
  }
  w.put('\n');
  const std::size_t rows = table.rows();
  for (std::size_t i = 0; i < rows; ++i) {
    for (std::size_t j = 0; j < cols.size(); ++j) {
      if (j) w.put(',');
      std::visit(Overload{[&](const std::vector<double>& d) {
                            if (std::isfinite(d[i])) w.put_double(d[i]);  // else: empty field
                          },
                          [&](const std::vector<std::int64_t>& d) { w.put_format("{}", d[i]); },
                          [&](const std::vector<std::string>& d) { w.put(csv_field(d[i])); }},
                 cols[j].data);
    }
    w.put('\n');
  }
  w.flush();
}

// The JSON of dump_json(table_to_json(table)), byte for byte, without building the document:
// doubles as append_json_double, strings through nlohmann's escaping.
template <class Sink>
void format_json(const Table& table, Sink& sink) {
  check_consistent(table);
  check_strict_columns(table);
  ChunkWriter<Sink> w(sink);
  w.put('{');
  bool first_column = true;
  for (const Table::Column& c : table.data()) {
    if (!first_column) w.put(',');
    first_column = false;
    w.put(nlohmann::json(c.name).dump());
    w.put(":[");
    std::visit(Overload{[&](const std::vector<double>& d) {
                          for (std::size_t i = 0; i < d.size(); ++i) {
                            if (i) w.put(',');
                            if (!std::isfinite(d[i])) {
                              w.put("null");
                            } else {
                              w.put_json_double(d[i]);
                            }
                          }
                        },
                        [&](const std::vector<std::int64_t>& d) {
                          for (std::size_t i = 0; i < d.size(); ++i) {
                            if (i) w.put(',');
                            w.put_format("{}", d[i]);
                          }
                        },
                        [&](const std::vector<std::string>& d) {
                          for (std::size_t i = 0; i < d.size(); ++i) {
                            if (i) w.put(',');
                            w.put(nlohmann::json(d[i]).dump());
                          }
                        }},
               c.data);
    w.put(']');
  }
  w.put("}\n");
  w.flush();
}

struct StringSink {
  std::string text;
  void operator()(const char* data, std::size_t size) { text.append(data, size); }
};

struct OutputSink {
  OutputFile& out;
  void operator()(const char* data, std::size_t size) { out.write(std::string_view(data, size)); }
};

}  // namespace

std::string to_csv(const Table& table) {
  StringSink sink;
  format_csv(table, sink);
  return std::move(sink.text);
}

Array Array::matrix(std::string name, std::size_t rows, std::size_t cols, std::vector<double> row_major) {
  Array a;
  a.name = std::move(name);
  a.rows = rows;
  a.cols = cols;
  a.values = std::move(row_major);
  return a;
}

Array Array::list(std::string name, std::vector<std::string> strings) {
  Array a;
  a.name = std::move(name);
  a.rows = strings.size();
  a.cols = 1;
  a.strings = std::move(strings);
  a.text = true;
  return a;
}

void write_arrays(const std::vector<Array>& arrays, Format format, OutputFile& out) {
  if (format != Format::npy && format != Format::mat)
    throw std::logic_error(std::string("write_arrays: format ") + to_string(format) + " is not npy or mat");
  for (const Array& a : arrays) {
    if (a.text) continue;
    if (a.values.size() != a.rows * a.cols)
      throw std::logic_error("write_arrays: array '" + a.name + "' has " + std::to_string(a.values.size()) +
                             " values for " + std::to_string(a.rows) + " x " + std::to_string(a.cols));
    for (std::size_t k = 0; k < a.values.size(); ++k)
      if (!std::isfinite(a.values[k]))
        throw NonFiniteError(fmt::format("array '{}' row {} column {}: value {} is not finite", a.name,
                                         k / a.cols + 1, k % a.cols + 1, a.values[k]));
  }
  if (format == Format::npy)
    detail::write_npz_arrays(arrays, out);
  else
    detail::write_mat_arrays(arrays, out);
}

void write_table(const Table& table, Format format, OutputFile& out) {
  OutputSink sink{out};
  switch (format) {
    case Format::csv:
      format_csv(table, sink);
      return;
    case Format::json:
      format_json(table, sink);
      return;
    case Format::npy:
    case Format::mat: {
      check_consistent(table);
      check_strict_columns(table);
      // A missing value of a nullable column (NaN or +-Inf, an empty CSV field) is NaN.
      const auto missing_inf = [](const Table::Column& c) {
        const auto* d = std::get_if<std::vector<double>>(&c.data);
        return c.nullable && d && std::any_of(d->begin(), d->end(), [](double v) { return std::isinf(v); });
      };
      const bool copy = std::any_of(table.data().begin(), table.data().end(), missing_inf);
      Table nan_table;
      if (copy) {
        for (const Table::Column& c : table.data()) {
          std::visit(Overload{[&](const std::vector<double>& d) {
                                std::vector<double> v = d;
                                if (c.nullable)
                                  for (double& x : v)
                                    if (std::isinf(x)) x = std::numeric_limits<double>::quiet_NaN();
                                nan_table.add_column(c.name, std::move(v), c.nullable);
                              },
                              [&](const auto& d) { nan_table.add_column(c.name, d); }},
                     c.data);
        }
      }
      const Table& t = copy ? nan_table : table;
      if (format == Format::npy) {
        detail::write_npy(t, out);
      } else {
        detail::write_mat(t, out);
      }
      return;
    }
  }
}

// ---------------------------------------------------------------------------------- TableWriter

namespace {
constexpr std::size_t kWriterChunk = std::size_t{1} << 20;

Table empty_like(const Table& columns) {
  Table t;
  for (const Table::Column& c : columns.data()) {
    std::visit(Overload{[&](const std::vector<double>&) { t.add_double_column(c.name, c.nullable); },
                        [&](const std::vector<std::int64_t>&) { t.add_int_column(c.name); },
                        [&](const std::vector<std::string>&) { t.add_string_column(c.name); }},
               c.data);
  }
  return t;
}

// A checked cell of a CSV row waiting to be formatted: a value of a double column (also from an
// int cell), an integer, or the index of a string.
struct CsvSlot {
  enum Kind : std::uint8_t { real, integer, text };
  double d = 0;
  std::int64_t i = 0;
  Kind kind = real;
};

// The CSV text of checked rows. A double cell whose value equals the previous row's value in the
// same column, or is its exact negation (the other pole of a complex-conjugate pair), reuses that
// cell's text instead of formatting it again: the speed columns repeat over a locus point's
// branches, re and |p| over a pair, im flips its sign.
class CsvRowFormatter {
 public:
  explicit CsvRowFormatter(const std::vector<Table::Column>& columns)
      : columns_(columns), last_(columns.size()) {}

  // One row of checked cells and its newline; a string cell's text is strings[slot.i].
  void append(std::string& out, const CsvSlot* row, const std::vector<std::string>& strings) {
    const std::size_t n = columns_.size();
    for (std::size_t j = 0; j < n; ++j) {
      if (j) out += ',';
      const CsvSlot& v = row[j];
      if (v.kind == CsvSlot::real) {
        append_double_cell(out, j, v.d);
      } else if (v.kind == CsvSlot::integer) {
        char number[24];
        out.append(number, static_cast<std::size_t>(fmt::format_to(number, FMT_COMPILE("{}"), v.i) - number));
      } else {
        out += csv_field(strings[static_cast<std::size_t>(v.i)]);
      }
    }
    out += '\n';
  }

 private:
  struct Last {
    std::uint64_t bits = 0;
    bool valid = false;
    std::size_t size = 0;
    char text[32];
  };

  void append_double_cell(std::string& out, std::size_t j, double d) {
    if (!std::isfinite(d)) return;  // a nullable column's empty field (strict columns are checked before)
    Last& last = last_[j];
    std::uint64_t bits;
    std::memcpy(&bits, &d, sizeof bits);
    constexpr std::uint64_t sign = std::uint64_t{1} << 63;
    if (last.valid && bits == last.bits) {
      out.append(last.text, last.size);
      return;
    }
    if (last.valid && bits == (last.bits ^ sign)) {  // -x: the same digits with the sign toggled
      if (last.text[0] == '-') {
        std::memmove(last.text, last.text + 1, --last.size);
      } else {
        std::memmove(last.text + 1, last.text, last.size++);
        last.text[0] = '-';
      }
      last.bits = bits;
      out.append(last.text, last.size);
      return;
    }
    last.size = format_double(last.text, d);
    last.bits = bits;
    last.valid = true;
    out.append(last.text, last.size);
  }

  const std::vector<Table::Column>& columns_;
  std::vector<Last> last_;
};

// Rows of a CSV table are checked as they are added, kept in blocks of kBlockRows and formatted
// on a second thread once the first block is full (the sweep that produces them keeps its
// thread), chunk by chunk into the output. Shorter tables are formatted by finish().
constexpr std::size_t kBlockRows = 4096;
constexpr std::size_t kBlocksInFlight = 2;
}  // namespace

struct TableWriter::RowBlock {
  std::vector<CsvSlot> slots;  // columns x rows
  std::vector<std::string> strings;
  void clear() {
    slots.clear();
    strings.clear();
  }
};

struct TableWriter::CsvPipeline {
  explicit CsvPipeline(const std::vector<Table::Column>& columns) : formatter(columns) {}
  CsvRowFormatter formatter;
  RowBlock block;  // the rows being added
  std::size_t block_rows = 0;

  std::mutex mutex;
  std::condition_variable changed;
  std::deque<RowBlock> full;    // blocks waiting to be formatted, in row order
  std::vector<RowBlock> spare;  // formatted blocks, cleared, for reuse
  bool closing = false;         // no more blocks: format what is queued, then end
  bool abandon = false;         // end now (the writer is destroyed unfinished)
  std::exception_ptr error;     // a failed write of the formatting thread
  std::thread worker;
};

TableWriter::TableWriter(const Table& columns, Format format, const std::string& path)
    : columns_(empty_like(columns)), format_(format), out_(path) {
  if (format_ != Format::csv) return;
  chunk_.reserve(kWriterChunk + 4096);
  const auto& cols = columns_.data();
  for (std::size_t j = 0; j < cols.size(); ++j) {
    if (j) chunk_ += ',';
    chunk_ += csv_field(cols[j].name);
  }
  chunk_ += '\n';
  csv_ = std::make_unique<CsvPipeline>(cols);
  csv_->block.slots.reserve(kBlockRows * cols.size());
}

TableWriter::~TableWriter() {
  if (csv_ && csv_->worker.joinable()) {
    {
      const std::lock_guard<std::mutex> lock(csv_->mutex);
      csv_->abandon = true;
    }
    csv_->changed.notify_all();
    csv_->worker.join();
  }
}

void TableWriter::flush_chunk() {
  if (!chunk_.empty()) out_.write(chunk_);
  chunk_.clear();
}

void TableWriter::add_row(const Cell* cells, std::size_t count) {
  if (format_ == Format::csv) {
    check_csv_row(cells, count);
    CsvPipeline& p = *csv_;
    const auto& cols = columns_.data();
    for (std::size_t j = 0; j < count; ++j) {
      const auto& v = cells[j].value();
      CsvSlot slot;
      if (const auto* d = std::get_if<double>(&v)) {
        slot.d = *d;
      } else if (const auto* i = std::get_if<std::int64_t>(&v)) {
        if (std::holds_alternative<std::vector<double>>(cols[j].data)) {
          slot.d = static_cast<double>(*i);
        } else {
          slot.i = *i;
          slot.kind = CsvSlot::integer;
        }
      } else {
        slot.i = static_cast<std::int64_t>(p.block.strings.size());
        slot.kind = CsvSlot::text;
        p.block.strings.push_back(std::get<std::string>(v));
      }
      p.block.slots.push_back(slot);
    }
    if (++p.block_rows == kBlockRows) hand_over_block();
  } else {
    columns_.add_row(cells, count);
  }
  ++rows_;
}

void TableWriter::check_csv_row(const Cell* cells, std::size_t count) const {
  const auto& cols = columns_.data();
  if (count != cols.size()) {
    throw std::logic_error(
        fmt::format("obstab::io::TableWriter: row of {} cells for {} columns", count, cols.size()));
  }
  for (std::size_t j = 0; j < count; ++j) {
    const auto& v = cells[j].value();
    const Table::Column& c = cols[j];
    const bool ok = std::visit(Overload{[&](const std::vector<double>&) {
                                          if (const auto* d = std::get_if<double>(&v)) {
                                            if (!std::isfinite(*d) && !c.nullable)
                                              throw_non_finite(c, rows_, *d);
                                            return true;
                                          }
                                          return std::holds_alternative<std::int64_t>(v);
                                        },
                                        [&](const std::vector<std::int64_t>&) {
                                          return std::holds_alternative<std::int64_t>(v);
                                        },
                                        [&](const std::vector<std::string>&) {
                                          return std::holds_alternative<std::string>(v);
                                        }},
                               c.data);
    if (!ok)
      throw std::logic_error("obstab::io::TableWriter: cell of the wrong type for column '" + c.name + "'");
  }
}

void TableWriter::format_block(const RowBlock& block) {
  const std::size_t n = columns_.columns();
  for (std::size_t at = 0; at < block.slots.size(); at += n) {
    csv_->formatter.append(chunk_, block.slots.data() + at, block.strings);
    if (chunk_.size() >= kWriterChunk) flush_chunk();
  }
}

void TableWriter::format_blocks() {  // the formatting thread
  CsvPipeline& p = *csv_;
  std::unique_lock<std::mutex> lock(p.mutex);
  for (;;) {
    p.changed.wait(lock, [&] { return p.abandon || p.closing || !p.full.empty(); });
    if (p.abandon || p.full.empty()) return;  // abandoned, or closing with nothing left
    RowBlock block = std::move(p.full.front());
    p.full.pop_front();
    lock.unlock();
    p.changed.notify_all();  // room for the next block
    try {
      format_block(block);
    } catch (...) {
      lock.lock();
      p.error = std::current_exception();
      p.changed.notify_all();
      return;
    }
    block.clear();
    lock.lock();
    p.spare.push_back(std::move(block));
  }
}

void TableWriter::hand_over_block() {
  CsvPipeline& p = *csv_;
  if (!p.worker.joinable()) {
    try {
      p.worker = std::thread([this] { format_blocks(); });
    } catch (const std::system_error&) {  // no thread to be had: format here
      format_block(p.block);
      p.block.clear();
      p.block_rows = 0;
      return;
    }
  }
  RowBlock next;
  {
    std::unique_lock<std::mutex> lock(p.mutex);
    p.changed.wait(lock, [&] { return p.error || p.full.size() < kBlocksInFlight; });
    if (p.error) std::rethrow_exception(p.error);
    p.full.push_back(std::move(p.block));
    if (!p.spare.empty()) {
      next = std::move(p.spare.back());
      p.spare.pop_back();
    }
  }
  p.changed.notify_all();
  if (next.slots.capacity() == 0) next.slots.reserve(kBlockRows * columns_.columns());
  p.block = std::move(next);
  p.block_rows = 0;
}

void TableWriter::finish() {
  if (format_ == Format::csv) {
    CsvPipeline& p = *csv_;
    if (p.worker.joinable()) {
      {
        const std::lock_guard<std::mutex> lock(p.mutex);
        p.closing = true;
      }
      p.changed.notify_all();
      p.worker.join();
      if (p.error) std::rethrow_exception(p.error);
    }
    format_block(p.block);
    p.block.clear();
    p.block_rows = 0;
    flush_chunk();
  } else {
    write_table(columns_, format_, out_);
  }
  out_.commit();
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

namespace {
// nlohmann's compact dump(), with the doubles as append_json_double.
template <class J>
void dump_compact(const J& j, std::string& out) {
  using Type = nlohmann::json::value_t;
  switch (j.type()) {
    case Type::object: {
      out += '{';
      bool first = true;
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (!first) out += ',';
        first = false;
        out += nlohmann::json(it.key()).dump();
        out += ':';
        dump_compact(it.value(), out);
      }
      out += '}';
      return;
    }
    case Type::array: {
      out += '[';
      for (std::size_t i = 0; i < j.size(); ++i) {
        if (i) out += ',';
        dump_compact(j[i], out);
      }
      out += ']';
      return;
    }
    case Type::number_float:
      append_json_double(out, j.template get<double>());
      return;
    default:  // strings, integers, booleans, null: as nlohmann writes them
      out += j.dump();
      return;
  }
}
}  // namespace

JsonStream& JsonStream::raw(std::string_view text) {
  buffer_.append(text.data(), text.size());
  maybe_flush();
  return *this;
}
JsonStream& JsonStream::string(const std::string& text) { return raw(nlohmann::json(text).dump()); }
JsonStream& JsonStream::number(double value) {
  if (!std::isfinite(value))
    throw NonFiniteError(fmt::format("refusing to write a non-finite value ({}) in a JSON document",
                                     std::isnan(value) ? "NaN" : (value > 0 ? "+Inf" : "-Inf")));
  append_json_double(buffer_, value);
  maybe_flush();
  return *this;
}
JsonStream& JsonStream::integer(long long value) {
  fmt::format_to(std::back_inserter(buffer_), "{}", value);
  maybe_flush();
  return *this;
}
void JsonStream::finish() {
  if (!buffer_.empty()) out_.write(buffer_);
  buffer_.clear();
}
void JsonStream::maybe_flush() {
  if (buffer_.size() >= kChunk) finish();
}

std::string dump_json(const Json& j) {
  check_json_finite(j, "");
  std::string out;
  dump_compact(j, out);
  return out + "\n";
}
std::string dump_json(const nlohmann::json& j) {
  check_json_finite(j, "");
  std::string out;
  dump_compact(j, out);
  return out + "\n";
}
}  // namespace detail

std::string to_json(const Table& table) {
  StringSink sink;
  format_json(table, sink);
  return std::move(sink.text);
}

std::string format_table(const Table& table, Format format) {
  return format == Format::csv ? to_csv(table) : to_json(table);
}

}  // namespace obstab::io
