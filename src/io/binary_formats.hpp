#pragma once
// Internal to the library: the binary table formats of io::write_table (io/tables.hpp).
#include "obstab/io/arrays.hpp"
#include "obstab/io/output.hpp"
#include "obstab/io/tables.hpp"

namespace obstab::io::detail {

// NumPy: a table of one column as one .npy array, otherwise an .npz archive (a stored,
// uncompressed zip) of "<column>.npy" members. Doubles '<f8', integers '<i8', strings '<U<n>'
// (fixed width n = the longest string in code points). The caller has checked the table.
void write_npy(const Table& table, OutputFile& out);
// MATLAB: one variable per column (n x 1 double, n x 1 int64, or an n x 1 cell array of char
// row vectors), MAT version 5, or 7.3 (HDF5) where a variable would exceed version 5's 2 GB.
// Written by libmatio into a ScratchFile, then copied to out.
void write_mat(const Table& table, OutputFile& out);
// io::write_arrays (obstab/io/arrays.hpp) in the two formats; the caller has checked the arrays.
void write_npz_arrays(const std::vector<Array>& arrays, OutputFile& out);
void write_mat_arrays(const std::vector<Array>& arrays, OutputFile& out);

}  // namespace obstab::io::detail
