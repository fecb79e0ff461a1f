#pragma once
// Named matrices and string lists written as a NumPy .npz archive or a MATLAB .mat file (the
// state-space export of `obstab pmsm ss` and `obstab im ss`):
//
//   std::vector<obstab::io::Array> v{obstab::io::Array::matrix("A", 2, 2, {1, 2, 3, 4}),
//                                    obstab::io::Array::list("state_names", {"x1", "x2"})};
//   obstab::io::OutputFile out("model.npz");
//   obstab::io::write_arrays(v, obstab::io::Format::npy, out);
//   out.commit();
//
// NumPy: one member "<name>.npy" per array (numpy.load(path)["A"]): a matrix '<f8' of shape
// (rows, cols), a list '<U<n>' of shape (count,); always an .npz, also for a single array.
// MATLAB: one variable per array, a matrix rows x cols double, a list a count x 1 cell array of
// char row vectors; MAT version 5. The doubles are written as they are (bit for bit).
#include <cstddef>
#include <string>
#include <vector>

#include "obstab/io/output.hpp"
#include "obstab/io/tables.hpp"

namespace obstab::io {

struct Array {
  std::string name;                  // a MATLAB variable name: a letter, then letters, digits, _
  std::size_t rows = 0, cols = 0;    // a matrix's shape (a list: count x 1)
  std::vector<double> values;        // a matrix, row-major (rows * cols values)
  std::vector<std::string> strings;  // a list
  bool text = false;                 // a list rather than a matrix

  static Array matrix(std::string name, std::size_t rows, std::size_t cols, std::vector<double> row_major);
  static Array list(std::string name, std::vector<std::string> strings);
};

// Writes the arrays in format (npy or mat; std::logic_error for csv and json, and for a matrix
// whose value count is not rows * cols). A non-finite value throws NonFiniteError naming the array
// before the first byte is written. The caller commits out.
void write_arrays(const std::vector<Array>& arrays, Format format, OutputFile& out);

}  // namespace obstab::io
