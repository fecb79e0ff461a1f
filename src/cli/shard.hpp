#pragma once
// Sharded grid runs (--shard K/N) and the progress of long grid runs (private to src/cli/).
//
// A grid command numbers its points row-major over its axes (index = i * n2 + j for a speed x
// second-axis map) and, with --shard K/N, computes and writes only the points
// [floor((K-1) M / N), floor(K M / N)) of the M points: the N shards cover the grid exactly once
// for any N <= M. A shard is a CSV file that starts with one line
//
//   # obstab-shard {"shard":"2/7","k":2,"n":7,"command":"pmsm map","grid":[["speed_pu",101],...],
//                   "points":M,"begin":b,"end":e,"rows":r,"config_hash":"fnv1a64:...","options":...}
//
// followed by exactly the header and the rows that the unsharded command writes for those
// points; `obstab merge OUT SHARD...` (merge_commands.cpp) checks the shards and writes the
// unsharded output byte for byte. Without --shard nothing changes.
//
// Wiring a command (the grid's axes in row-major order, after the command's own checks):
//
//   auto shard = std::make_shared<Shard>();
//   ... [shard](Context& ctx) {
//         shard->resolve(ctx, {{"speed_pu", speeds.size()}, {"current_pu", currents.size()}});
//         for (i, j) if (shard->contains(i * n2 + j)) compute ...
//         const auto out = shard->stream(ctx, columns);   // instead of ctx.stream(columns)
//         ... out->add_row(...) for the points of the shard ...; out->finish();
//       }
//   shard->add_option(cmd);
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"
#include "obstab/io/output.hpp"

namespace obstab::cli {

// K/N parsed from the text of --shard (1 <= K <= N); InputError "--shard = <typed>: <rule>".
struct ShardId {
  long k = 1, n = 1;
};
ShardId parse_shard(const std::string& typed);
// The points [begin, end) of shard k of n over m points: floor((k-1) m / n), floor(k m / n).
std::pair<std::size_t, std::size_t> shard_range(long k, long n, std::size_t m);
// FNV-1a, 64 bits, as 16 hex digits.
std::string fnv1a64_hex(const std::string& bytes);

// The rows of a command's table: the unsharded CSV stream (Context::stream), or a shard's rows
// collected and written at finish() behind the "# obstab-shard" line.
// The rows of a shard go to a temporary file (in TMPDIR, else /tmp) as they come; finish() writes
// the output (opened at the start), the metadata line and then that file's text.
class ShardStream : public io::RowSink {
 public:
  ShardStream() = default;
  ShardStream(const ShardStream&) = delete;
  ShardStream& operator=(const ShardStream&) = delete;
  ~ShardStream() override;
  using io::RowSink::add_row;
  void add_row(const io::Cell* cells, std::size_t count) override;
  void finish();

 private:
  friend class Shard;
  std::unique_ptr<io::TableWriter> writer_;  // the rows: to the output, or unsharded to the temporary
  std::string temp_;                         // sharded: the temporary file ("" unsharded)
  std::string meta_;                         // sharded: the metadata object without "rows"
  std::unique_ptr<io::OutputFile> out_;      // sharded: the output
};

class Shard {
 public:
  // Adds --shard K/N to cmd (and remembers cmd: its options go into the configuration hash).
  void add_option(CLI::App& cmd);
  bool given() const { return !typed_.empty(); }
  // Checks --shard against the grid (axes in row-major order; N <= the number of points) and the
  // format (CSV only); without --shard the whole grid. Throws InputError.
  void resolve(const Context& ctx, std::vector<std::pair<std::string, std::size_t>> axes);
  std::size_t begin() const { return begin_; }
  std::size_t end() const { return end_; }
  std::size_t points() const { return points_; }
  bool contains(std::size_t index) const { return index >= begin_ && index < end_; }
  // The writer of the command's rows (see ShardStream).
  std::unique_ptr<ShardStream> stream(Context& ctx, const io::Table& columns) const;
  // The canonical text hashed as config_hash: the command, its options (given or default, except
  // --shard and --out) and the effective configuration (Config::to_toml without comment lines).
  std::string canonical(const Context& ctx) const;

 private:
  std::string typed_;
  CLI::App* cmd_ = nullptr;
  ShardId id_;
  std::vector<std::pair<std::string, std::size_t>> axes_;
  std::size_t points_ = 0, begin_ = 0, end_ = 0;
};

// Progress of a long grid run on stderr: on a terminal a percentage with the ETA, redrawn at most
// once per second; when stderr is not a terminal one line at each 10 %; nothing with --quiet or
// for a run of fewer than kProgressMinPoints points. advance() may be called from any thread.
constexpr std::size_t kProgressMinPoints = 100'000;
class Progress {
 public:
  Progress(const Context& ctx, std::string label, std::size_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void advance(std::size_t done = 1);

 private:
  void report(std::size_t done);
  std::string label_;
  std::size_t total_ = 0;
  bool active_ = false, terminal_ = false;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
  std::atomic<int> tenths_{0};  // 10 % steps printed (not a terminal)
  std::chrono::steady_clock::time_point start_, last_;
  bool drawn_ = false;
};

// A map over `rows` x `cols` points computed by part(row_begin, row_end) (a StabilityMap of those
// rows) and joined: in one part for a short run, in about 100 parts with progress otherwise. The
// points are independent, so the map is the one part(0, rows) gives.
core::StabilityMap map_in_parts(const Context& ctx, const std::string& label, std::size_t rows,
                                std::size_t cols,
                                const std::function<core::StabilityMap(std::size_t, std::size_t)>& part);

}  // namespace obstab::cli
