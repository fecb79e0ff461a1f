#include "obstab/sim/time_series.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "obstab/error.hpp"

namespace obstab::sim {

TimeSeries::TimeSeries(std::vector<std::string> column_names) : names_(std::move(column_names)) {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i].empty()) throw InputError(fmt::format("column {}: name must not be empty", i));
    for (std::size_t j = 0; j < i; ++j)
      if (names_[j] == names_[i])
        throw InputError(fmt::format("column {} = \"{}\": name repeated", i, names_[i]));
  }
  data_.resize(names_.size());
}

void TimeSeries::reserve(std::size_t n) {
  for (auto& c : data_) c.reserve(n);
}

void TimeSeries::add_row(const double* values) {
  for (std::size_t i = 0; i < data_.size(); ++i) data_[i].push_back(values[i]);
}

void TimeSeries::add_row(const std::vector<double>& values) {
  if (values.size() != names_.size())
    throw InputError(
        fmt::format("row size = {}: must equal the number of columns ({})", values.size(), names_.size()));
  add_row(values.data());
}

std::size_t TimeSeries::column_index(const std::string& name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it == names_.end()) throw InputError(fmt::format("column = \"{}\": no such column", name));
  return static_cast<std::size_t>(it - names_.begin());
}

bool TimeSeries::has_column(const std::string& name) const {
  return std::find(names_.begin(), names_.end(), name) != names_.end();
}

const std::vector<double>& TimeSeries::column(const std::string& name) const {
  return data_[column_index(name)];
}

std::size_t TimeSeries::row_at_time(double t) const {
  if (data_.empty()) return 0;
  const auto& time = has_column("t") ? column("t") : data_.front();
  return static_cast<std::size_t>(std::lower_bound(time.begin(), time.end(), t) - time.begin());
}

}  // namespace obstab::sim
