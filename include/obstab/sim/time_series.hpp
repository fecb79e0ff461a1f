#pragma once
// A column table of simulated signals: fixed column names, one row per recorded sample.
// Stored column-major (one std::vector<double> per column) so a column is a contiguous series.
#include <cstddef>
#include <string>
#include <vector>

namespace obstab::sim {

class TimeSeries {
 public:
  TimeSeries() = default;
  // Throws obstab::InputError when a name is empty or repeated.
  explicit TimeSeries(std::vector<std::string> column_names);

  const std::vector<std::string>& column_names() const { return names_; }
  std::size_t columns() const { return names_.size(); }
  std::size_t rows() const { return data_.empty() ? 0 : data_.front().size(); }
  void reserve(std::size_t rows);

  // Appends one row; `values` must point to columns() doubles (in column order).
  void add_row(const double* values);
  // Appends one row; throws obstab::InputError when values.size() != columns().
  void add_row(const std::vector<double>& values);

  // Column by name or index; throws obstab::InputError for an unknown name.
  const std::vector<double>& column(const std::string& name) const;
  const std::vector<double>& column(std::size_t index) const { return data_.at(index); }
  std::size_t column_index(const std::string& name) const;  // throws for an unknown name
  bool has_column(const std::string& name) const;
  double at(std::size_t row, const std::string& name) const { return column(name).at(row); }

  // Index of the first row whose time column ("t", or the first column) is >= t; rows() if none.
  std::size_t row_at_time(double t) const;

 private:
  std::vector<std::string> names_;
  std::vector<std::vector<double>> data_;
};

}  // namespace obstab::sim
