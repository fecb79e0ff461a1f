#pragma once
// Reading the text of an input file named by the user (a configuration, a scenario).
#include <cstddef>
#include <string>

namespace obstab::io {

/// The contents of the regular file at path, at most cap bytes. label is the field that holds the
/// path (e.g. "io::Config::merge_file::path") and what the file is ("configuration file"); every
/// error is a FieldError(label, path, reason):
///  - a directory, or another file that is not regular (a device reads without end, a FIFO without
///    a writer blocks on open; the type is checked without opening the file);
///  - a file that cannot be opened or read (the system's reason);
///  - a file larger than cap bytes (read in chunks, at most cap + 1 bytes, also if it grows).
std::string read_capped_regular_file(const std::string& path, std::size_t cap, const std::string& label,
                                     const std::string& what);

}  // namespace obstab::io
