// NumPy (.npy / .npz) and MATLAB (.mat, through libmatio) tables. See include/obstab/io/tables.hpp.
#include "binary_formats.hpp"

#include <dlfcn.h>
#include <fmt/format.h>
#include <matio.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "obstab/io/output.hpp"

namespace obstab::io::detail {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the .npy writer stores the doubles and integers as they are in memory ('<f8', '<i8')");

template <class... Ts>
struct Overload : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overload(Ts...) -> Overload<Ts...>;

// ---- CRC-32 of zip (polynomial 0xEDB88320, reflected), table-driven

std::array<std::uint32_t, 256> crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

class Crc32 {
 public:
  void add(const void* data, std::size_t size) {
    static const std::array<std::uint32_t, 256> table = crc_table();
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) c_ = table[(c_ ^ p[i]) & 0xFFU] ^ (c_ >> 8);
  }
  std::uint32_t value() const { return c_ ^ 0xFFFFFFFFU; }

 private:
  std::uint32_t c_ = 0xFFFFFFFFU;
};

// ---- one column as a .npy file: the header text, then the data bytes

// UTF-8 to code points (a byte that does not start a valid sequence becomes U+FFFD).
std::u32string utf32(const std::string& s) {
  std::u32string out;
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    std::size_t extra = 0;
    char32_t c = 0;
    if (b < 0x80) {
      c = b;
    } else if ((b >> 5) == 0x6) {
      extra = 1, c = b & 0x1FU;
    } else if ((b >> 4) == 0xE) {
      extra = 2, c = b & 0x0FU;
    } else if ((b >> 3) == 0x1E) {
      extra = 3, c = b & 0x07U;
    } else {
      out += U'\uFFFD';
      ++i;
      continue;
    }
    bool ok = i + extra < s.size();
    for (std::size_t k = 1; ok && k <= extra; ++k) {
      const auto n = static_cast<unsigned char>(s[i + k]);
      ok = (n >> 6) == 0x2;
      c = (c << 6) | (n & 0x3FU);
    }
    if (!ok) {
      out += U'\uFFFD';
      ++i;
      continue;
    }
    out += c;
    i += extra + 1;
  }
  return out;
}

struct NpyColumn {
  std::string header;          // magic, version, length, the dict, padding, '\n'
  const void* data = nullptr;  // little-endian array bytes
  std::size_t size = 0;        // bytes at data
  std::vector<char32_t> text;  // a string column's fixed-width code points (data points here)
};

// shape: the tuple's contents, "7," for a 1-D array of 7, "2, 3" for 2 x 3.
std::string npy_header_shape(const std::string& descr, const std::string& shape) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" + shape + "), }";
  // Format 1.0: 6 magic bytes, 2 version bytes, a 2-byte little-endian length, then the dict
  // padded with spaces and ended by '\n' so that the data starts at a multiple of 64 bytes.
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  if (dict.size() > 65535) throw std::runtime_error("npy: header too long");
  std::string h = "\x93NUMPY";
  h += '\x01';
  h += '\x00';
  h += static_cast<char>(dict.size() & 0xFFU);
  h += static_cast<char>((dict.size() >> 8) & 0xFFU);
  return h + dict;
}
std::string npy_header(const std::string& descr, std::size_t rows) {
  return npy_header_shape(descr, std::to_string(rows) + ",");
}

NpyColumn npy_strings(const std::vector<std::string>& d) {
  NpyColumn n;
  std::vector<std::u32string> points;
  points.reserve(d.size());
  std::size_t width = 1;  // numpy has no zero-width strings
  for (const std::string& s : d) {
    points.push_back(utf32(s));
    width = std::max(width, points.back().size());
  }
  n.text.assign(d.size() * width, U'\0');
  for (std::size_t i = 0; i < d.size(); ++i)
    std::copy(points[i].begin(), points[i].end(), n.text.begin() + static_cast<std::ptrdiff_t>(i * width));
  n.header = npy_header("<U" + std::to_string(width), d.size());
  n.data = n.text.data();
  n.size = n.text.size() * sizeof(char32_t);
  return n;
}

NpyColumn npy_column(const Table::Column& c) {
  NpyColumn n;
  std::visit(Overload{[&](const std::vector<double>& d) {
                        n.header = npy_header("<f8", d.size());
                        n.data = d.data();
                        n.size = d.size() * sizeof(double);
                      },
                      [&](const std::vector<std::int64_t>& d) {
                        n.header = npy_header("<i8", d.size());
                        n.data = d.data();
                        n.size = d.size() * sizeof(std::int64_t);
                      },
                      [&](const std::vector<std::string>& d) { n = npy_strings(d); }},
             c.data);
  return n;
}

void put16(std::string& s, std::uint32_t v) {
  s += static_cast<char>(v & 0xFFU);
  s += static_cast<char>((v >> 8) & 0xFFU);
}
void put32(std::string& s, std::uint32_t v) {
  put16(s, v & 0xFFFFU);
  put16(s, v >> 16);
}

// Writes data in pieces of at most 1 MB (a large column is not handed to write() whole).
void write_chunked(OutputFile& out, const void* data, std::size_t size) {
  const auto* p = static_cast<const char*>(data);
  constexpr std::size_t kChunk = std::size_t{1} << 20;
  for (std::size_t done = 0; done < size; done += kChunk)
    out.write(std::string_view(p + done, std::min(kChunk, size - done)));
}

// A zip archive of stored (uncompressed) members, as numpy.savez writes, one member at a time.
// Times are fixed at 1980-01-01 00:00 (the zip epoch) so that the same data give the same bytes.
class ZipWriter {
 public:
  explicit ZipWriter(OutputFile& out) : out_(out) {}
  // A member "<what>.npy" of the npy header and data; `what` names it in an error.
  void add(const std::string& what, const NpyColumn& n) {
    const std::string name = what + ".npy";
    const std::uint64_t size = n.header.size() + n.size;
    if (size > 0xFFFFFFFEULL || offset_ > 0xFFFFFFFEULL)
      throw std::runtime_error(
          fmt::format("npz: column '{}' does not fit a zip archive without zip64 (4 GiB)", what));
    Crc32 crc;
    crc.add(n.header.data(), n.header.size());
    crc.add(n.data, n.size);
    std::string local;
    put32(local, 0x04034b50U);
    put16(local, 20);  // version needed: 2.0
    put16(local, 0);   // flags
    put16(local, 0);   // method: stored
    put16(local, kDosTime);
    put16(local, kDosDate);
    put32(local, crc.value());
    put32(local, static_cast<std::uint32_t>(size));
    put32(local, static_cast<std::uint32_t>(size));
    put16(local, static_cast<std::uint32_t>(name.size()));
    put16(local, 0);  // extra field length
    local += name;
    put32(central_, 0x02014b50U);
    put16(central_, 20);  // made by: 2.0
    put16(central_, 20);
    put16(central_, 0);
    put16(central_, 0);
    put16(central_, kDosTime);
    put16(central_, kDosDate);
    put32(central_, crc.value());
    put32(central_, static_cast<std::uint32_t>(size));
    put32(central_, static_cast<std::uint32_t>(size));
    put16(central_, static_cast<std::uint32_t>(name.size()));
    put16(central_, 0);  // extra
    put16(central_, 0);  // comment
    put16(central_, 0);  // disk
    put16(central_, 0);  // internal attributes
    put32(central_, 0);  // external attributes
    put32(central_, static_cast<std::uint32_t>(offset_));
    central_ += name;
    out_.write(local);
    out_.write(n.header);
    write_chunked(out_, n.data, n.size);
    offset_ += local.size() + size;
    ++members_;
  }
  // The central directory and its end record.
  void finish() {
    if (members_ > 0xFFFF || offset_ > 0xFFFFFFFEULL)
      throw std::runtime_error("npz: the table does not fit a zip archive without zip64");
    std::string end;
    put32(end, 0x06054b50U);
    put16(end, 0);
    put16(end, 0);
    put16(end, static_cast<std::uint32_t>(members_));
    put16(end, static_cast<std::uint32_t>(members_));
    put32(end, static_cast<std::uint32_t>(central_.size()));
    put32(end, static_cast<std::uint32_t>(offset_));
    put16(end, 0);  // comment length
    out_.write(central_);
    out_.write(end);
  }

 private:
  static constexpr std::uint32_t kDosDate = (0U << 9) | (1U << 5) | 1U, kDosTime = 0;
  OutputFile& out_;
  std::string central_;
  std::uint64_t offset_ = 0;
  std::size_t members_ = 0;
};

}  // namespace

void write_npy(const Table& table, OutputFile& out) {
  const auto& cols = table.data();
  if (cols.size() == 1) {
    const NpyColumn n = npy_column(cols.front());
    out.write(n.header);
    write_chunked(out, n.data, n.size);
    return;
  }
  // .npz: one member "<column>.npy" per column
  ZipWriter zip(out);
  for (const Table::Column& c : cols) zip.add(c.name, npy_column(c));
  zip.finish();
}

void write_npz_arrays(const std::vector<Array>& arrays, OutputFile& out) {
  ZipWriter zip(out);
  for (const Array& a : arrays) {
    if (a.text) {
      zip.add(a.name, npy_strings(a.strings));
      continue;
    }
    NpyColumn n;
    n.header = npy_header_shape("<f8", std::to_string(a.rows) + ", " + std::to_string(a.cols));
    n.data = a.values.data();
    n.size = a.values.size() * sizeof(double);
    zip.add(a.name, n);
  }
  zip.finish();
}

namespace {

bool matlab_name(const std::string& s) {
  if (s.empty() || s.size() > 63) return false;
  if (!((s[0] >= 'A' && s[0] <= 'Z') || (s[0] >= 'a' && s[0] <= 'z'))) return false;
  for (char c : s)
    if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'))
      return false;
  return true;
}

// ---- libmatio, loaded on the first MAT write
// libmatio is opened with dlopen when a MAT file is written, not linked: its dependencies (HDF5
// and, through it, libcurl, GnuTLS, Kerberos, LDAP: about 35 shared libraries) took about two
// thirds of the start-up time of every obstab process, whatever its output format.
// OBSTAB_MATIO_SONAME is the soname of the libmatio found at configure time (CMakeLists.txt).
struct Matio {
  decltype(&::Mat_CreateVer) CreateVer = nullptr;
  decltype(&::Mat_Close) Close = nullptr;
  decltype(&::Mat_VarCreate) VarCreate = nullptr;
  decltype(&::Mat_VarFree) VarFree = nullptr;
  decltype(&::Mat_VarWrite) VarWrite = nullptr;
  std::string error;  // why it could not be loaded (empty when loaded)
};

template <class F>
void resolve(void* handle, const char* symbol, F& f, std::string& error) {
  f = reinterpret_cast<F>(dlsym(handle, symbol));
  if (!f && error.empty()) error = std::string("no symbol ") + symbol + " in " OBSTAB_MATIO_SONAME;
}

Matio load_matio() {
  Matio m;
  void* handle = dlopen(OBSTAB_MATIO_SONAME, RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    m.error = why ? why : "dlopen(" OBSTAB_MATIO_SONAME ") failed";
    return m;
  }
  resolve(handle, "Mat_CreateVer", m.CreateVer, m.error);
  resolve(handle, "Mat_Close", m.Close, m.error);
  resolve(handle, "Mat_VarCreate", m.VarCreate, m.error);
  resolve(handle, "Mat_VarFree", m.VarFree, m.error);
  resolve(handle, "Mat_VarWrite", m.VarWrite, m.error);
  return m;  // the handle stays open for the life of the process
}

// The loaded library (throws std::runtime_error naming the library when it cannot be loaded).
const Matio& matio() {
  static const Matio m = load_matio();
  if (!m.error.empty())
    throw std::runtime_error("mat: cannot load libmatio (" OBSTAB_MATIO_SONAME "): " + m.error);
  return m;
}

struct MatFile {
  mat_t* mat = nullptr;
  ~MatFile() {
    if (mat) matio().Close(mat);
  }
};
struct MatVar {
  matvar_t* var = nullptr;
  ~MatVar() {
    if (var) matio().VarFree(var);
  }
};

// An n x 1 cell array of char row vectors (UTF-8); the cell owns its elements. nullptr when
// libmatio cannot create the cell itself.
matvar_t* mat_strings(const std::string& name, const std::vector<std::string>& d) {
  std::vector<matvar_t*> cells(d.size(), nullptr);
  for (std::size_t i = 0; i < d.size(); ++i) {
    std::size_t sdims[2] = {1, d[i].size()};
    cells[i] = matio().VarCreate(nullptr, MAT_C_CHAR, MAT_T_UTF8, 2, sdims, const_cast<char*>(d[i].data()),
                                 0);  // copied
    if (!cells[i]) {
      for (matvar_t* m : cells) matio().VarFree(m);
      throw std::runtime_error("mat: libmatio cannot create a string of column '" + name + "'");
    }
  }
  std::size_t dims[2] = {d.size(), 1};
  matvar_t* var = matio().VarCreate(name.c_str(), MAT_C_CELL, MAT_T_CELL, 2, dims, cells.data(), 0);
  if (!var)
    for (matvar_t* m : cells) matio().VarFree(m);
  return var;
}

}  // namespace

void write_mat_arrays(const std::vector<Array>& arrays, OutputFile& out) {
  for (const Array& a : arrays)
    if (!matlab_name(a.name))
      throw std::runtime_error("mat: array '" + a.name + "' is not a MATLAB variable name");
  ScratchFile scratch;
  {
    MatFile file;
    file.mat = matio().CreateVer(scratch.path().c_str(), nullptr, MAT_FT_MAT5);
    if (!file.mat) throw std::runtime_error("mat: libmatio cannot create " + scratch.path());
    for (const Array& a : arrays) {
      MatVar v;
      std::vector<double> column_major;
      if (a.text) {
        v.var = mat_strings(a.name, a.strings);
      } else {
        column_major.resize(a.values.size());
        for (std::size_t i = 0; i < a.rows; ++i)
          for (std::size_t j = 0; j < a.cols; ++j) column_major[j * a.rows + i] = a.values[i * a.cols + j];
        std::size_t dims[2] = {a.rows, a.cols};
        v.var = matio().VarCreate(a.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, column_major.data(),
                                  MAT_F_DONT_COPY_DATA);
      }
      if (!v.var) throw std::runtime_error("mat: libmatio cannot create the variable '" + a.name + "'");
      if (matio().VarWrite(file.mat, v.var, MAT_COMPRESSION_NONE) != 0)
        throw std::runtime_error("mat: libmatio failed writing the variable '" + a.name + "'");
    }
    const int closed = matio().Close(file.mat);
    file.mat = nullptr;
    if (closed != 0) throw std::runtime_error("mat: libmatio failed closing " + scratch.path());
  }
  scratch.copy_to(out);
}

void write_mat(const Table& table, OutputFile& out) {
  // Version 5 unless a variable exceeds its 2 GB limit; then 7.3 (HDF5), where libmatio has it.
  std::uint64_t largest = 0;
  for (const Table::Column& c : table.data()) {
    if (!matlab_name(c.name))
      throw std::runtime_error("mat: column '" + c.name + "' is not a MATLAB variable name");
    largest =
        std::max<std::uint64_t>(largest,
                                std::visit(
                                    [](const auto& d) {
                                      std::uint64_t bytes = 0;
                                      for (const auto& v : d) {
                                        if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::string>)
                                          bytes += v.size() + 64;
                                        else
                                          bytes += sizeof v;
                                      }
                                      return bytes;
                                    },
                                    c.data));
  }
  const bool v73 = largest > 0x7FFFFFFFULL - 4096;
  ScratchFile scratch;
  {
    MatFile file;
    file.mat = matio().CreateVer(scratch.path().c_str(), nullptr, v73 ? MAT_FT_MAT73 : MAT_FT_MAT5);
    if (!file.mat) {
      throw std::runtime_error(
          v73 ? "mat: a variable exceeds 2 GB and this libmatio cannot write MAT 7.3 (no HDF5)"
              : "mat: libmatio cannot create " + scratch.path());
    }
    for (const Table::Column& c : table.data()) {
      MatVar v;
      std::visit(Overload{[&](const std::vector<double>& d) {
                            std::size_t dims[2] = {d.size(), 1};
                            v.var = matio().VarCreate(c.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                                      const_cast<double*>(d.data()), MAT_F_DONT_COPY_DATA);
                          },
                          [&](const std::vector<std::int64_t>& d) {
                            std::size_t dims[2] = {d.size(), 1};
                            v.var =
                                matio().VarCreate(c.name.c_str(), MAT_C_INT64, MAT_T_INT64, 2, dims,
                                                  const_cast<std::int64_t*>(d.data()), MAT_F_DONT_COPY_DATA);
                          },
                          [&](const std::vector<std::string>& d) { v.var = mat_strings(c.name, d); }},
                 c.data);
      if (!v.var) throw std::runtime_error("mat: libmatio cannot create the variable '" + c.name + "'");
      if (matio().VarWrite(file.mat, v.var, MAT_COMPRESSION_NONE) != 0)
        throw std::runtime_error("mat: libmatio failed writing the variable '" + c.name + "'");
    }
    const int closed = matio().Close(file.mat);
    file.mat = nullptr;
    if (closed != 0) throw std::runtime_error("mat: libmatio failed closing " + scratch.path());
  }
  scratch.copy_to(out);
}

}  // namespace obstab::io::detail
