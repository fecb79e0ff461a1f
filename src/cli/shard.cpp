// --shard K/N and the progress of long grid runs (shard.hpp).
#include "shard.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include <fmt/format.h>

#include "obstab/io/output.hpp"

namespace obstab::cli {

ShardId parse_shard(const std::string& typed) {
  const auto bad = [&](const std::string& rule) { return InputError("--shard = " + typed + ": " + rule); };
  const std::string form = "must be K/N with integers 1 <= K <= N (e.g. 2/8)";
  const std::size_t slash = typed.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 >= typed.size()) throw bad(form);
  const auto number = [&](const std::string& digits) {
    if (digits.empty() || digits.size() > 12 || digits.find_first_not_of("0123456789") != std::string::npos)
      throw bad(form);
    return std::stol(digits);
  };
  ShardId id;
  id.k = number(typed.substr(0, slash));
  id.n = number(typed.substr(slash + 1));
  if (id.n < 1) throw bad("N must be >= 1");
  if (id.k < 1) throw bad("K must be >= 1 (shards are numbered from 1)");
  if (id.k > id.n) throw bad("K must be <= N");
  return id;
}

std::pair<std::size_t, std::size_t> shard_range(long k, long n, std::size_t m) {
  // (k - 1) m and k m stay below 2^63 for m <= kMaxStreamedPoints and n <= m.
  const auto at = [&](long j) {
    return static_cast<std::size_t>(static_cast<unsigned long long>(j) * m /
                                    static_cast<unsigned long long>(n));
  };
  return {at(k - 1), at(k)};
}

std::string fnv1a64_hex(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

ShardStream::~ShardStream() {
  writer_.reset();
  if (!temp_.empty()) std::remove(temp_.c_str());
}

void ShardStream::add_row(const io::Cell* cells, std::size_t count) { writer_->add_row(cells, count); }

void ShardStream::finish() {
  writer_->finish();
  if (temp_.empty()) return;
  std::string meta = meta_;
  meta.insert(meta.size() - 1, fmt::format(",\"rows\":{}", writer_->rows()));
  io::OutputFile& out = *out_;
  out.write("# obstab-shard " + meta + "\n");
  std::ifstream in(temp_, std::ios::binary);
  std::vector<char> buffer(1 << 20);
  while (in.read(buffer.data(), static_cast<std::streamsize>(buffer.size())) || in.gcount() > 0)
    out.write(std::string_view(buffer.data(), static_cast<std::size_t>(in.gcount())));
  if (in.bad()) throw io::OutputError(temp_, "cannot read back the shard's rows");
  out.commit();
}

void Shard::add_option(CLI::App& cmd) {
  cmd_ = &cmd;
  cmd.add_option("--shard", typed_,
                 "K/N: compute and write only shard K of N (1-based) of the grid's points, in row-major "
                 "order, as a CSV shard for `obstab merge`")
      ->type_name("K/N");
}

namespace {
// "pmsm map": the names from below the root down to cmd.
std::string command_path(const CLI::App* cmd) {
  std::string path;
  for (const CLI::App* a = cmd; a && a->get_parent(); a = a->get_parent())
    path = a->get_name() + (path.empty() ? "" : " " + path);
  return path;
}
}  // namespace

std::string Shard::canonical(const Context& ctx) const {
  std::string text = "obstab shard 1\ncommand: " + command_path(cmd_) + "\n";
  for (const CLI::Option* opt : cmd_->get_options()) {
    const std::string& name = opt->get_name();
    if (name == "--shard" || name == "--out" || name == "--help" || name.empty()) continue;
    text += name + "=";
    if (opt->count() > 0) {
      for (const std::string& r : opt->results()) text += r + ";";
    } else {
      text += "default:" + opt->get_default_str();
    }
    text += "\n";
  }
  std::istringstream toml(ctx.config().to_toml());
  for (std::string line; std::getline(toml, line);)
    if (!line.empty() && line[0] != '#') text += line + "\n";
  return text;
}

void Shard::resolve(const Context& ctx, std::vector<std::pair<std::string, std::size_t>> axes) {
  axes_ = std::move(axes);
  points_ = 1;
  for (const auto& axis : axes_) points_ *= axis.second;
  if (!given()) {
    begin_ = 0;
    end_ = points_;
    return;
  }
  id_ = parse_shard(typed_);
  if (static_cast<unsigned long long>(id_.n) > points_)
    throw InputError(fmt::format("--shard = {}: N must be <= the {} points of the grid", typed_, points_));
  if (ctx.format() != io::Format::csv)
    throw InputError(
        fmt::format("--shard = {}: only with --format csv (obstab merge joins CSV shards)", typed_));
  std::tie(begin_, end_) = shard_range(id_.k, id_.n, points_);
}

std::unique_ptr<ShardStream> Shard::stream(Context& ctx, const io::Table& columns) const {
  auto s = std::make_unique<ShardStream>();
  if (!given()) {
    s->writer_ = ctx.stream(columns);
    return s;
  }
  s->out_ = std::make_unique<io::OutputFile>(ctx.out_path());  // opened now: a bad --out fails first
  std::string dir = "/tmp";
  if (const char* tmp = std::getenv("TMPDIR"); tmp && *tmp) dir = tmp;
  std::string name = dir + "/obstab-shard-XXXXXX";
  const int fd = ::mkstemp(name.data());
  if (fd < 0)
    throw InputError(fmt::format("--shard = {}: cannot create a temporary file in {} (TMPDIR) ({})", typed_,
                                 dir, std::strerror(errno)));
  ::close(fd);
  s->temp_ = name;
  s->writer_ = std::make_unique<io::TableWriter>(columns, io::Format::csv, name);
  const std::string command = command_path(cmd_);
  Json grid = Json::array();
  for (const auto& [name, n] : axes_) grid.push_back(Json::array({name, n}));
  const std::string canon = canonical(ctx);
  Json meta;
  meta["shard"] = fmt::format("{}/{}", id_.k, id_.n);
  meta["k"] = id_.k;
  meta["n"] = id_.n;
  meta["command"] = command;
  meta["grid"] = grid;
  meta["points"] = points_;
  meta["begin"] = begin_;
  meta["end"] = end_;
  meta["config_hash"] = "fnv1a64:" + fnv1a64_hex(canon);
  s->meta_ = meta.dump();
  return s;
}

Progress::Progress(const Context& ctx, std::string label, std::size_t total)
    : label_(std::move(label)), total_(total) {
  active_ = !ctx.quiet() && total_ >= kProgressMinPoints;
  terminal_ = ::isatty(STDERR_FILENO) == 1;
  start_ = last_ = std::chrono::steady_clock::now();
}

Progress::~Progress() {
  if (active_ && terminal_ && drawn_) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::cerr << "\r\033[K" << std::flush;  // the bar is gone when the run ends
  }
}

void Progress::advance(std::size_t done) {
  if (!active_) return;
  report(done_ += done);
}

void Progress::report(std::size_t done) {
  if (terminal_) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::seconds(1) || done >= total_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (now - last_ < std::chrono::seconds(1)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double fraction = static_cast<double>(done) / static_cast<double>(total_);
    const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0.0;
    std::cerr << fmt::format("\r{}: {:3.0f} % ({} of {} points), ETA {:.0f} s\033[K", label_, 100 * fraction,
                             done, total_, eta)
              << std::flush;
    drawn_ = true;
    return;
  }
  // one line each time a multiple of 10 % is reached (the done count alone decides: no timing)
  const int tenths = static_cast<int>(done * 10 / total_);
  if (tenths <= tenths_.load()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  while (tenths_ < tenths) {
    ++tenths_;
    std::cerr << fmt::format("{}: {} % ({} of {} points)\n", label_, tenths_ * 10, total_ * tenths_ / 10,
                             total_);
  }
}

core::StabilityMap map_in_parts(const Context& ctx, const std::string& label, std::size_t rows,
                                std::size_t cols,
                                const std::function<core::StabilityMap(std::size_t, std::size_t)>& part) {
  if (rows * cols < kProgressMinPoints || ctx.quiet()) return part(0, rows);
  Progress progress(ctx, label, rows * cols);
  const std::size_t step = std::max<std::size_t>(1, rows / 100);
  core::StabilityMap map;
  map.max_real_part.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t lo = 0; lo < rows; lo += step) {
    const std::size_t hi = std::min(rows, lo + step);
    const core::StabilityMap m = part(lo, hi);
    map.p1.insert(map.p1.end(), m.p1.begin(), m.p1.end());
    map.p2 = m.p2;
    map.verdict.insert(map.verdict.end(), m.verdict.begin(), m.verdict.end());
    map.max_real_part.middleRows(static_cast<Eigen::Index>(lo), static_cast<Eigen::Index>(hi - lo)) =
        m.max_real_part;
    progress.advance((hi - lo) * cols);
  }
  return map;
}

}  // namespace obstab::cli
