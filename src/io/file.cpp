#include "obstab/io/file.hpp"

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <fmt/format.h>

#include "obstab/error.hpp"

namespace obstab::io {

std::string read_capped_regular_file(const std::string& path, std::size_t cap, const std::string& label,
                                     const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw FieldError(label, path, "is a directory, expected a TOML file");
  // A missing file falls through to the open below, which names the reason.
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw FieldError(label, path, "not a regular file (a device, FIFO or socket); expected a TOML file");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw FieldError(label, path,
                     "cannot read the file (" +
                         (err ? std::generic_category().message(err) : std::string("open failed")) + ")");
  }
  std::string text;
  char chunk[65536];
  while (in && text.size() <= cap) {
    in.read(chunk, sizeof chunk);
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw FieldError(label, path, "cannot read the file (read error)");
  if (text.size() > cap) {
    const std::size_t mib = 1024u * 1024u;
    const std::string in_mib = cap % mib == 0 ? fmt::format(" ({} MiB)", cap / mib) : std::string();
    throw FieldError(label, path,
                     fmt::format("the file is larger than {} bytes{}, the limit for a {}", cap, in_mib,
                                 what));
  }
  return text;
}

}  // namespace obstab::io
