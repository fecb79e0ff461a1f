// `obstab merge OUT SHARD...`: the output of a grid command from its --shard K/N files
// (shard.hpp), byte for byte what the command writes without --shard.
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "obstab/io/output.hpp"
#include "shard.hpp"

namespace obstab::cli {

namespace {

constexpr const char* kShardTag = "# obstab-shard ";

struct ShardFile {
  std::string path;
  nlohmann::json meta;
  std::string header;       // the CSV header line, with its newline
  std::streamoff body = 0;  // where the rows start
  std::size_t rows = 0;     // rows found
};

// The first line (the metadata) and the header of a shard, and its rows counted.
ShardFile read_shard(const std::string& path) {
  ShardFile f;
  f.path = path;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path + ": cannot read the shard (" +
                     std::error_code(errno, std::generic_category()).message() + ")");
  std::string line;
  if (!std::getline(in, line) || line.rfind(kShardTag, 0) != 0)
    throw InputError(path + ": not a shard (no '" + std::string(kShardTag) +
                     "' first line: write shards with --shard K/N)");
  f.meta = nlohmann::json::parse(line.substr(std::string(kShardTag).size()), nullptr, false);
  const char* fields[] = {"shard",  "k",     "n",   "command", "grid",
                          "points", "begin", "end", "rows",    "config_hash"};
  bool ok = f.meta.is_object();
  for (const char* key : fields) ok = ok && f.meta.contains(key);
  ok = ok && f.meta["k"].is_number_integer() && f.meta["n"].is_number_integer() &&
       f.meta["points"].is_number_unsigned() && f.meta["begin"].is_number_unsigned() &&
       f.meta["end"].is_number_unsigned() && f.meta["rows"].is_number_unsigned() &&
       f.meta["config_hash"].is_string() && f.meta["command"].is_string();
  if (!ok) throw InputError(path + ": the '" + std::string(kShardTag) + "' line is not a shard's metadata");
  const long k = f.meta["k"], n = f.meta["n"];
  const std::size_t points = f.meta["points"];
  if (!(k >= 1 && k <= n && static_cast<std::size_t>(n) <= points) ||
      shard_range(k, n, points) != std::make_pair<std::size_t, std::size_t>(f.meta["begin"], f.meta["end"]))
    throw InputError(path + ": shard " + f.meta["shard"].dump() + " with points [" + f.meta["begin"].dump() +
                     ", " + f.meta["end"].dump() + ") of " + std::to_string(points) +
                     ": not the range of --shard K/N");
  if (!std::getline(in, line) || in.eof())
    throw InputError(path + ": the shard ends before its CSV header (truncated?)");
  f.header = line + "\n";
  f.body = in.tellg();
  char buffer[1 << 16];
  bool last_newline = true;
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    const std::streamsize got = in.gcount();
    for (std::streamsize i = 0; i < got; ++i)
      if (buffer[i] == '\n') ++f.rows;
    last_newline = buffer[got - 1] == '\n';
  }
  if (!last_newline || f.rows != f.meta["rows"].get<std::size_t>())
    throw InputError(fmt::format("{}: {} rows{}, its metadata says {} (truncated or edited?)", path, f.rows,
                                 last_newline ? "" : " and a partial one",
                                 f.meta["rows"].get<std::size_t>()));
  return f;
}

void merge(const std::string& out_path, const std::vector<std::string>& paths) {
  std::vector<ShardFile> shards;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (out_path != "-" && std::filesystem::exists(out_path, ec) &&
        std::filesystem::equivalent(out_path, p, ec))
      throw InputError(
          fmt::format("OUT = {}: is the shard {} (write the merged output to another file)", out_path, p));
    shards.push_back(read_shard(p));
  }
  const ShardFile& first = shards.front();
  const long n = first.meta["n"];
  std::map<long, const ShardFile*> by_k;
  for (const ShardFile& s : shards) {
    for (const char* key : {"command", "grid", "points", "n", "config_hash"})
      if (s.meta[key] != first.meta[key])
        throw InputError(fmt::format("{}: a shard of another run ({} {}, not {} as {})", s.path, key,
                                     s.meta[key].dump(), first.meta[key].dump(), first.path));
    if (s.header != first.header)
      throw InputError(
          fmt::format("{}: a shard of another run (its CSV header differs from {})", s.path, first.path));
    const long k = s.meta["k"];
    const auto [at, inserted] = by_k.emplace(k, &s);
    if (!inserted)
      throw InputError(fmt::format("{}: shard {}/{} again (also {})", s.path, k, n, at->second->path));
  }
  for (long k = 1; k <= n; ++k)
    if (!by_k.count(k)) {
      const auto [b, e] = shard_range(k, n, first.meta["points"].get<std::size_t>());
      throw InputError(fmt::format("shard {}/{} (points [{}, {})) missing: not among the {} files given", k,
                                   n, b, e, shards.size()));
    }
  io::OutputFile out(out_path);
  out.write(first.header);
  std::vector<char> buffer(1 << 20);
  for (const auto& [k, s] : by_k) {
    std::ifstream in(s->path, std::ios::binary);
    in.seekg(s->body);
    while (in.read(buffer.data(), static_cast<std::streamsize>(buffer.size())) || in.gcount() > 0)
      out.write(std::string_view(buffer.data(), static_cast<std::size_t>(in.gcount())));
    if (in.bad()) throw InputError(s->path + ": cannot read the shard");
  }
  out.commit();
}

}  // namespace

void register_merge_command(Cli& cli) {
  struct Opts {
    std::string out;
    std::vector<std::string> shards;
  };
  auto o = std::make_shared<Opts>();
  CLI::App& cmd = cli.add_command(
      cli.app(), "merge",
      "join the CSV shards of a grid command run with --shard K/N into the output the command writes "
      "without --shard (byte for byte), after checking that they are all the shards of one run",
      Output::text, [o](Context&) { merge(o->out, o->shards); });
  cmd.add_option("OUT", o->out, "the merged output (replaced if it exists, as --out does; - = stdout)")
      ->required();
  cmd.add_option("SHARD", o->shards, "the shard files, in any order (each exactly once)")->required();
}

}  // namespace obstab::cli
