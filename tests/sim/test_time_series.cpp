#include "obstab/sim/time_series.hpp"

#include <catch2/catch.hpp>

#include "obstab/error.hpp"

using obstab::sim::TimeSeries;

TEST_CASE("time series stores rows by column name and finds rows by time", "[sim][time_series]") {
  TimeSeries ts({"t", "a", "b"});
  for (int k = 0; k < 5; ++k) ts.add_row({k * 0.1, 2.0 * k, -1.0 * k});
  CHECK(ts.rows() == 5);
  CHECK(ts.columns() == 3);
  CHECK(ts.column("a")[3] == 6.0);
  CHECK(ts.at(4, "b") == -4.0);
  CHECK(ts.row_at_time(0.25) == 3);
  CHECK(ts.row_at_time(9.0) == 5);
}

TEST_CASE("time series rejects bad names and row sizes", "[sim][time_series]") {
  CHECK_THROWS_AS(TimeSeries({"t", "t"}), obstab::InputError);
  CHECK_THROWS_AS(TimeSeries({"t", ""}), obstab::InputError);
  TimeSeries ts({"t", "x"});
  CHECK_THROWS_WITH(ts.add_row({1.0}), "row size = 1: must equal the number of columns (2)");
  CHECK_THROWS_WITH(ts.column("y"), "column = \"y\": no such column");
}
