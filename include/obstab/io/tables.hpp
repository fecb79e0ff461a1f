#pragma once
// Column tables written as CSV or JSON, and atomic output files (docs/architecture.md, "CLI and
// output").
//
//   obstab::io::Table t;
//   t.add_double_column("speed_pu").add_int_column("branch").add_double_column("re");
//   t.add_row({0.5, 0, -12.5});
//   obstab::io::write_output(obstab::io::format_table(t, obstab::io::Format::csv), "poles.csv");
//
// CSV: a header row of the column names, then one line per row; doubles in the shortest form that
// reads back as the same double (fmt's "{}": 0.1, 1e-05, 2.5e+20, 1); strings quoted only when they
// contain , " or a newline.
// NumPy (Format::npy): a table of one column is one .npy array, any other an .npz archive of one
// .npy array per column, named by the column (numpy.load(path)["speed_pu"]); doubles '<f8',
// integers '<i8', strings '<U<n>'. MATLAB (Format::mat, through libmatio): one variable per column,
// n x 1 double, n x 1 int64 or an n x 1 cell array of char; MAT version 5 (7.3 where a variable
// exceeds 2 GB). In both, a nullable column's missing values are NaN; a strict column refuses
// NaN and Inf as in CSV; the values are the same doubles the CSV of the table reads back as.
// JSON: one object of column arrays, {"speed_pu": [...], "branch": [...], "re": [...]}, in
// column order; doubles in the same shortest form, with ".0" added where it would otherwise read
// as an integer (1.0, -0.0).
//
// Non-finite values: a double column is either strict (the default: NaN or +-Inf make
// format_table throw NonFiniteError naming column and row, so nothing is written) or nullable
// (declared with nullable = true; NaN and +-Inf are written as JSON null and as an empty CSV
// field, and the column's documentation must say what a missing value means).
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "obstab/io/output.hpp"

namespace obstab::io {

enum class Format { csv, json, npy, mat };

// "csv", "json", "npy", "mat"; anything else throws InputError("--format = xml: must be csv, json,
// npy or mat").
Format parse_format(const std::string& text);
const char* to_string(Format format);

// A value refused by a strict column: not a user-input error (the CLI exits with code 1).
class NonFiniteError : public std::runtime_error {
 public:
  explicit NonFiniteError(const std::string& message) : std::runtime_error(message) {}
};

// One table cell for add_row: a double, an integer or a string.
class Cell {
 public:
  Cell(double v) : value_(v) {}                                         // NOLINT: implicit on purpose
  Cell(int v) : value_(static_cast<std::int64_t>(v)) {}                 // NOLINT
  Cell(long v) : value_(static_cast<std::int64_t>(v)) {}                // NOLINT
  Cell(long long v) : value_(static_cast<std::int64_t>(v)) {}           // NOLINT
  Cell(unsigned long v) : value_(static_cast<std::int64_t>(v)) {}       // NOLINT
  Cell(unsigned long long v) : value_(static_cast<std::int64_t>(v)) {}  // NOLINT
  Cell(const char* v) : value_(std::string(v)) {}                       // NOLINT
  Cell(std::string v) : value_(std::move(v)) {}                         // NOLINT
  const std::variant<double, std::int64_t, std::string>& value() const { return value_; }

 private:
  std::variant<double, std::int64_t, std::string> value_;
};

// Where rows go as they are produced: the sweeps feed a RowSink, one row at a time, and never
// hold the whole table. One cell per column, in column order; an int cell is accepted by a
// double column; std::logic_error on a count or type mismatch.
class RowSink {
 public:
  virtual ~RowSink() = default;
  virtual void add_row(const Cell* cells, std::size_t count) = 0;
  void add_row(std::initializer_list<Cell> cells) { add_row(cells.begin(), cells.size()); }
  void add_row(const std::vector<Cell>& cells) { add_row(cells.data(), cells.size()); }
};

class Table : public RowSink {
 public:
  using Data = std::variant<std::vector<double>, std::vector<std::int64_t>, std::vector<std::string>>;
  struct Column {
    std::string name;
    Data data;
    bool nullable = false;  // double columns only: NaN/Inf written as null / empty field
  };

  // Declares an empty column (to be filled with add_row). Names must be unique and non-empty;
  // std::logic_error otherwise. Returns *this for chaining.
  Table& add_double_column(const std::string& name, bool nullable = false);
  Table& add_int_column(const std::string& name);
  Table& add_string_column(const std::string& name);
  // Adds a whole column at once (all columns must end up with the same length).
  Table& add_column(const std::string& name, std::vector<double> values, bool nullable = false);
  Table& add_column(const std::string& name, std::vector<std::int64_t> values);
  Table& add_column(const std::string& name, std::vector<std::string> values);

  // Appends one row: one cell per column, in column order; an int cell is accepted by a double
  // column. std::logic_error on a count or type mismatch (the table is then unchanged).
  using RowSink::add_row;
  void add_row(const Cell* cells, std::size_t count) override;

  std::size_t rows() const;  // length of the first column (0 without columns)
  std::size_t columns() const { return columns_.size(); }
  const std::vector<Column>& data() const { return columns_; }
  // "" when consistent (equal column lengths), otherwise the reason.
  std::string validate() const;

 private:
  Table& add(Column column);
  std::vector<Column> columns_;
};

// The table as CSV or JSON text. Throws NonFiniteError for a non-finite value in a strict column
// and std::logic_error for an inconsistent table.
std::string to_csv(const Table& table);
std::string to_json(const Table& table);
std::string format_table(const Table& table, Format format);
// The table in any format written to out; CSV and JSON in chunks of about 1 MB (the text is
// never held whole). The non-finite check runs before the first byte is written, so a refused
// table writes nothing, also to a pipe. The caller commits out.
void write_table(const Table& table, Format format, OutputFile& out);

// A table written while its rows are produced:
//
//   obstab::io::Table columns;                        // the columns, declared without rows
//   columns.add_double_column("speed_pu").add_int_column("branch").add_double_column("re");
//   obstab::io::TableWriter w(columns, obstab::io::Format::csv, "poles.csv");  // opens the output
//   w.add_row({0.5, 0, -12.5});                       // ... as many as the sweep produces
//   w.finish();                                       // the rest, then the file appears whole
//
// CSV: every row is checked as it is added (a non-finite value in a strict column throws
// NonFiniteError at its row) and kept in a block of a few thousand rows; full blocks are
// formatted on a second thread, while the caller goes on producing rows, into chunks of about
// 1 MB that go to the output as they fill, so the memory does not grow with the number of rows
// and the text is the same as when formatted on one thread. A failed write of that thread is
// thrown by the next add_row that hands over a block, or by finish(). JSON (column arrays): the rows' values
// are kept (8 bytes a number, not their text) and written by finish(), checked before the first byte; so are
// the binary formats (npy, mat).
// Without finish() (an exception, an interrupt) a regular file is neither created nor replaced;
// standard output, a pipe or a device may already have received the first chunks of a CSV table
// of more than one chunk.
class TableWriter : public RowSink {
 public:
  // columns: the column names, types and nullability (its rows, if any, are ignored).
  // path: as for OutputFile ("" or "-" = standard output). Throws InputError when it cannot be
  // opened.
  TableWriter(const Table& columns, Format format, const std::string& path);
  ~TableWriter() override;
  TableWriter(const TableWriter&) = delete;
  TableWriter& operator=(const TableWriter&) = delete;
  using RowSink::add_row;
  void add_row(const Cell* cells, std::size_t count) override;
  std::size_t rows() const { return rows_; }
  // Writes what is left and commits the output (OutputFile::commit). Call once.
  void finish();

 private:
  struct RowBlock;     // checked rows not yet formatted
  struct CsvPipeline;  // the blocks of rows and the formatting thread
  void check_csv_row(const Cell* cells, std::size_t count) const;
  void hand_over_block();
  void format_blocks();  // the formatting thread's loop
  void format_block(const RowBlock& block);
  void flush_chunk();
  Table columns_;  // the declared columns; holds the rows too for the formats written at the end
  Format format_;
  OutputFile out_;
  std::string chunk_;  // CSV text not yet written (the formatting thread's while it runs)
  std::unique_ptr<CsvPipeline> csv_;
  std::size_t rows_ = 0;
};

// Writes content to path through an OutputFile (include/obstab/io/output.hpp): a regular file
// atomically (no partial file on failure), a device, FIFO or descriptor path in place, a
// symbolic link's target. Throws InputError when the target cannot be opened ("--out
// /no/such/dir/x.csv: cannot write (No such file or directory)") and OutputError when a write
// fails. write_output also takes "" or "-" for standard output; write_file_atomic refuses "".
void write_file_atomic(const std::string& path, const std::string& content);
void write_output(const std::string& content, const std::string& path);

}  // namespace obstab::io
