// Tests of include/obstab/io/output.hpp: what each kind of --out target becomes, write errors,
// file-name limits and the signal cleanup. Device nodes are made by the test in its own
// directory (mknod needs root; without it those sections warn and are skipped), never /dev.
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "obstab/error.hpp"
#include "obstab/io/output.hpp"
#include "obstab/io/tables.hpp"

namespace fs = std::filesystem;
using obstab::io::Format;
using obstab::io::OutputError;
using obstab::io::OutputFile;
using obstab::io::Table;

namespace {

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A fresh directory, removed at scope exit.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / name) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(path), fs::directory_iterator()));
  }
};

void write_whole(const std::string& path, const std::string& content) {
  OutputFile out(path);
  out.write(content);
  out.commit();
}

}  // namespace

TEST_CASE("output: a regular file is replaced atomically and keeps its permission bits", "[io][output]") {
  TempDir dir("obstab_test_output_regular");
  const fs::path target = dir.path / "out.csv";
  write_whole(target.string(), "old\n");
  ::chmod(target.c_str(), 0640);
  {
    OutputFile out(target.string());
    CHECK_FALSE(out.in_place());
    out.write("new ");
    out.write("content\n");
    CHECK(slurp(target) == "old\n");  // untouched until commit
    out.commit();
  }
  CHECK(slurp(target) == "new content\n");
  CHECK((fs::status(target).permissions() & fs::perms::all) ==
        (fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read));
  CHECK(dir.entries() == 1);

  // Without commit (an exception on the way) neither the target nor a temporary changes.
  {
    OutputFile out(target.string());
    out.write("half");
  }
  CHECK(slurp(target) == "new content\n");
  CHECK(dir.entries() == 1);
  {
    OutputFile out((dir.path / "fresh.csv").string());
    out.write("x");
  }
  CHECK_FALSE(fs::exists(dir.path / "fresh.csv"));
  CHECK(dir.entries() == 1);
}

TEST_CASE("output: a symbolic link is followed and stays a link", "[io][output]") {
  TempDir dir("obstab_test_output_links");
  fs::create_directories(dir.path / "data");
  write_whole((dir.path / "data" / "real.json").string(), "old\n");
  fs::create_symlink("data/real.json", dir.path / "link.json");         // relative
  fs::create_symlink(dir.path / "link.json", dir.path / "link2.json");  // chain, absolute
  write_whole((dir.path / "link2.json").string(), "through two links\n");
  CHECK(fs::is_symlink(dir.path / "link.json"));
  CHECK(fs::is_symlink(dir.path / "link2.json"));
  CHECK(slurp(dir.path / "data" / "real.json") == "through two links\n");
  CHECK(std::distance(fs::directory_iterator(dir.path / "data"), fs::directory_iterator()) == 1);

  // A dangling link: its target is created, the link kept.
  fs::create_symlink("data/new.json", dir.path / "dangling.json");
  write_whole((dir.path / "dangling.json").string(), "created\n");
  CHECK(fs::is_symlink(dir.path / "dangling.json"));
  CHECK(slurp(dir.path / "data" / "new.json") == "created\n");

  // A loop of links is refused as bad input, and nothing is created.
  fs::create_symlink("loop_b", dir.path / "loop_a");
  fs::create_symlink("loop_a", dir.path / "loop_b");
  const std::size_t before = dir.entries();
  CHECK_THROWS_AS(OutputFile((dir.path / "loop_a").string()), obstab::InputError);
  CHECK(dir.entries() == before);
}

TEST_CASE("output: a FIFO is written in place for its reader", "[io][output]") {
  TempDir dir("obstab_test_output_fifo");
  const fs::path fifo = dir.path / "pipe";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  std::string received;
  std::thread reader([&] { received = slurp(fifo); });
  {
    OutputFile out(fifo.string());
    CHECK(out.in_place());
    for (int i = 0; i < 1000; ++i) out.write("0123456789\n");
    out.commit();
  }
  reader.join();
  CHECK(received.size() == 11000);
  CHECK(fs::is_fifo(fifo));
  CHECK(dir.entries() == 1);
}

TEST_CASE("output: descriptor paths write to the open descriptor", "[io][output]") {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  for (const std::string prefix : {"/dev/fd/", "/proc/self/fd/"}) {
    {
      OutputFile out(prefix + std::to_string(fds[1]));
      CHECK(out.in_place());
      out.write("via " + prefix + "\n");
      out.commit();
    }
    char buffer[64] = {};
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    REQUIRE(n > 0);
    CHECK(std::string(buffer, static_cast<std::size_t>(n)) == "via " + prefix + "\n");
  }
  ::close(fds[0]);
  ::close(fds[1]);
}

TEST_CASE("output: write errors name the output (broken pipe)", "[io][output]") {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  ::close(fds[0]);
  const auto old = ::signal(SIGPIPE, SIG_IGN);
  OutputFile out("/dev/fd/" + std::to_string(fds[1]));
  CHECK_THROWS_MATCHES(out.write("x"), OutputError,
                       Catch::Matchers::Message("output /dev/fd/" + std::to_string(fds[1]) +
                                                ": write failed (Broken pipe)"));
  ::signal(SIGPIPE, old);
  ::close(fds[1]);
}

TEST_CASE("output: character devices are written in place, never replaced", "[io][output]") {
  TempDir dir("obstab_test_output_devices");
  const fs::path null_node = dir.path / "null";
  const fs::path full_node = dir.path / "full";
  if (::mknod(null_node.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0 ||
      ::mknod(full_node.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) {
    WARN("mknod not permitted here: device-node cases skipped");
    return;
  }
  {
    OutputFile out(null_node.string());
    CHECK(out.in_place());
    out.write(std::string(100000, 'x'));
    out.commit();
  }
  CHECK(fs::is_character_file(null_node));
  {
    OutputFile out(full_node.string());
    CHECK_THROWS_MATCHES(out.write("x"), OutputError,
                         Catch::Matchers::Message("output " + full_node.string() +
                                                  ": write failed (No space left on device)"));
  }
  CHECK(fs::is_character_file(full_node));
  CHECK(dir.entries() == 2);
}

TEST_CASE("output: a file name at the file-system limit works", "[io][output]") {
  TempDir dir("obstab_test_output_long");
  const long name_max = ::pathconf(dir.path.c_str(), _PC_NAME_MAX);
  REQUIRE(name_max >= 14);
  const std::string leaf(static_cast<std::size_t>(name_max), 'n');
  write_whole((dir.path / leaf).string(), "long\n");
  write_whole((dir.path / leaf).string(), "longer\n");
  CHECK(slurp(dir.path / leaf) == "longer\n");
  CHECK(dir.entries() == 1);
}

TEST_CASE("output: bad targets are input errors and create nothing", "[io][output]") {
  TempDir dir("obstab_test_output_bad");
  const std::string missing = (dir.path / "no_such_dir" / "x.csv").string();
  CHECK_THROWS_MATCHES(OutputFile(missing), obstab::InputError,
                       Catch::Matchers::Message("io::OutputFile::path = " + missing +
                                                ": cannot write (No such file or directory)"));
  CHECK_THROWS_MATCHES(OutputFile(dir.path.string()), obstab::InputError,
                       Catch::Matchers::Message("io::OutputFile::path = " + dir.path.string() +
                                                ": cannot write (is a directory)"));
  CHECK(dir.entries() == 0);
}

TEST_CASE("output: SIGINT, SIGTERM and SIGHUP remove the temporary and end the process by the signal",
          "[io][output]") {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    TempDir dir("obstab_test_output_signal");
    const fs::path target = dir.path / "result.csv";
    std::cout.flush();
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      obstab::io::install_output_signal_cleanup();
      OutputFile out(target.string());
      out.write("partial\n");
      ::raise(sig);
      ::_exit(0);  // not reached
    }
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    CHECK(WIFSIGNALED(status));
    CHECK(WTERMSIG(status) == sig);
    CHECK(dir.entries() == 0);
  }
}

TEST_CASE("output: creating the temporary leaves the signal mask as it was", "[io][output]") {
  // Interrupts are held back only while the temporary is created and registered (an interrupt in
  // between left it behind); afterwards the mask is the caller's again, blocked or not.
  TempDir dir("obstab_test_output_mask");
  sigset_t before, after;
  ::pthread_sigmask(SIG_SETMASK, nullptr, &before);
  {
    OutputFile out((dir.path / "a.csv").string());
    ::pthread_sigmask(SIG_SETMASK, nullptr, &after);
    CHECK(sigismember(&after, SIGINT) == sigismember(&before, SIGINT));
    CHECK(sigismember(&after, SIGTERM) == sigismember(&before, SIGTERM));
    CHECK(sigismember(&after, SIGHUP) == sigismember(&before, SIGHUP));
  }
  // A SIGINT pending while the temporary is made arrives once it is registered: the temporary
  // is removed and the process ends by the signal.
  std::cout.flush();
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    obstab::io::install_output_signal_cleanup();
    sigset_t interrupt;
    sigemptyset(&interrupt);
    sigaddset(&interrupt, SIGINT);
    ::pthread_sigmask(SIG_BLOCK, &interrupt, nullptr);
    ::raise(SIGINT);  // pending
    OutputFile out((dir.path / "b.csv").string());
    out.write("partial\n");
    ::pthread_sigmask(SIG_UNBLOCK, &interrupt, nullptr);  // delivered here
    ::_exit(0);                                           // not reached
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGINT);
  CHECK(dir.entries() == 0);
}

namespace {

// The shortest decimal that reads back as x, laid out as the documented format (fmt's "{}"):
// the fewest significant digits p for which "%.{p-1}e" reads back exactly; written in fixed
// notation when the decimal exponent E is in [-4, 16), otherwise as d[.ddd]e+XX / e-XX.
std::string shortest_reference(double x) {
  char buffer[64];
  int p = 1;
  for (; p <= 17; ++p) {
    std::snprintf(buffer, sizeof buffer, "%.*e", p - 1, x);
    if (std::strtod(buffer, nullptr) == x) break;
  }
  std::string text(buffer);
  const bool negative = text[0] == '-';
  if (negative) text.erase(0, 1);
  const auto e = text.find('e');
  const int exponent = std::stoi(text.substr(e + 1));
  std::string digits = text.substr(0, e);
  digits.erase(std::remove(digits.begin(), digits.end(), '.'), digits.end());
  while (digits.size() > 1 && digits.back() == '0') digits.pop_back();  // "%.0e" of 0 is "0e+00"
  const int n = static_cast<int>(digits.size());
  std::string out;
  if (exponent >= -4 && exponent < 16) {
    if (exponent >= n - 1) {
      out = digits + std::string(static_cast<std::size_t>(exponent - n + 1), '0');
    } else if (exponent >= 0) {
      out = digits.substr(0, static_cast<std::size_t>(exponent + 1)) + "." +
            digits.substr(static_cast<std::size_t>(exponent + 1));
    } else {
      out = "0." + std::string(static_cast<std::size_t>(-exponent - 1), '0') + digits;
    }
  } else {
    out = digits.substr(0, 1) + (n > 1 ? "." + digits.substr(1) : std::string()) + "e" +
          (exponent < 0 ? "-" : "+") + (std::abs(exponent) < 10 ? "0" : "") +
          std::to_string(std::abs(exponent));
  }
  return (negative ? "-" : "") + out;
}

std::string json_reference(double x) {
  std::string s = shortest_reference(x);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

TEST_CASE("output: doubles are the shortest text that reads back exactly", "[io][output][tables]") {
  // Hand-checked: 0.1 is the double 0.1000000000000000055511151231257827; one digit reads it back.
  CHECK(shortest_reference(0.1) == "0.1");
  CHECK(shortest_reference(1e-5) == "1e-05");
  CHECK(shortest_reference(123456789012345678.0) == "1.2345678901234568e+17");
  CHECK(shortest_reference(1e15) == "1000000000000000");
  CHECK(shortest_reference(-0.0) == "-0");
  CHECK(shortest_reference(5e-324) == "5e-324");
  Table t;
  t.add_column("x", std::vector<double>{0.1, 1e-5, 123456789012345678.0, 1e15, -0.0, 1.0, 1.0 / 3.0});
  CHECK(obstab::io::to_csv(t) ==
        "x\n0.1\n1e-05\n1.2345678901234568e+17\n1000000000000000\n-0\n1\n0.3333333333333333\n");
  CHECK(obstab::io::to_json(t) ==
        "{\"x\":[0.1,1e-05,1.2345678901234568e+17,1000000000000000.0,-0.0,1.0,0.3333333333333333]}\n");
}

TEST_CASE("output: streamed CSV and JSON equal the shortest-form references, across chunks",
          "[io][output][tables]") {
  // Reference paths independent of the chunked formatter: shortest_reference (printf digits and
  // the documented layout) for the doubles, the JSON text assembled here with nlohmann's string
  // escaping.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-310, 308);
  const std::vector<double> specials = {0.0,
                                        -0.0,
                                        1.0,
                                        -1.0,
                                        0.1,
                                        1e21,
                                        1e-300,
                                        4.9e-324,
                                        std::numeric_limits<double>::max(),
                                        123456789012345678.0};
  const std::size_t n = 60000;  // about 3 MB of CSV: several 1 MB chunks
  std::vector<double> x(n), y(n);
  std::vector<std::int64_t> k(n);
  std::vector<std::string> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = i < specials.size() ? specials[i] : mantissa(rng) * std::pow(10.0, exponent(rng));
    if (!std::isfinite(x[i])) x[i] = 0.5;
    y[i] = i % 7 == 3 ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(i) / 3.0;
    k[i] = static_cast<std::int64_t>(i) * 1000003 - 5000000000LL;
    s[i] = i % 5 == 0 ? "a,\"b\"" : (i % 5 == 1 ? "\xc3\xa9t\xc3\xa9" : "plain");
  }
  Table t;
  t.add_column("x", x).add_column("y", y, /*nullable=*/true).add_column("k", k).add_column("s", s);

  std::string csv = "x,y,k,s\n";
  std::string jx, jy, jk, js;
  for (std::size_t i = 0; i < n; ++i) {
    csv += shortest_reference(x[i]);
    csv += ',';
    if (std::isfinite(y[i])) csv += shortest_reference(y[i]);
    csv += "," + std::to_string(k[i]) + ",";
    csv += i % 5 == 0 ? "\"a,\"\"b\"\"\"" : s[i];
    csv += '\n';
    const char* sep = i ? "," : "";
    jx += sep + json_reference(x[i]);
    jy += sep + (std::isfinite(y[i]) ? json_reference(y[i]) : std::string("null"));
    jk += sep + std::to_string(k[i]);
    js += sep + nlohmann::json(s[i]).dump();
  }
  const std::string json = "{\"x\":[" + jx + "],\"y\":[" + jy + "],\"k\":[" + jk + "],\"s\":[" + js + "]}\n";
  CHECK(obstab::io::to_csv(t) == csv);
  CHECK(obstab::io::to_json(t) == json);
  // and every JSON double reads back as itself
  const auto parsed = nlohmann::json::parse(json);
  for (std::size_t i = 0; i < n; ++i) REQUIRE(parsed["x"][i].get<double>() == x[i]);

  TempDir dir("obstab_test_output_tables");
  for (const Format f : {Format::csv, Format::json}) {
    const fs::path path = dir.path / (f == Format::csv ? "t.csv" : "t.json");
    OutputFile out(path.string());
    obstab::io::write_table(t, f, out);
    out.commit();
    CHECK(slurp(path) == (f == Format::csv ? csv : json));
  }

  // A strict column with a NaN: refused before the first byte, also on a pipe.
  Table bad;
  bad.add_column("v", std::vector<double>{1.0, std::nan("")});
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  {
    OutputFile out("/dev/fd/" + std::to_string(fds[1]));
    CHECK_THROWS_AS(obstab::io::write_table(bad, Format::csv, out), obstab::io::NonFiniteError);
  }
  ::close(fds[1]);
  char c = 0;
  CHECK(::read(fds[0], &c, 1) == 0);  // nothing reached the reader
  ::close(fds[0]);
}

TEST_CASE("output: a TableWriter fed row by row writes the table's CSV and JSON, across chunks",
          "[io][output][tables]") {
  // Two paths: the same rows into a whole Table (to_csv / to_json) and one by one into a
  // TableWriter, whose CSV goes out in 1 MB chunks (formatted on a second thread) while the rows
  // arrive.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  Table columns;
  columns.add_double_column("x")
      .add_double_column("y", /*nullable=*/true)
      .add_int_column("k")
      .add_string_column("s");
  Table whole = columns;
  TempDir dir("obstab_test_table_writer");
  const fs::path csv = dir.path / "t.csv", json = dir.path / "t.json";
  obstab::io::TableWriter wc(columns, Format::csv, csv.string()), wj(columns, Format::json, json.string());
  const std::size_t n = 50000;  // about 2.5 MB of CSV
  for (std::size_t i = 0; i < n; ++i) {
    const double x = mantissa(rng) * std::pow(10.0, exponent(rng));
    const double y = i % 9 == 4 ? std::numeric_limits<double>::infinity() : static_cast<double>(i) / 7.0;
    const long k = static_cast<long>(i) * 7919 - 100000;
    const std::string s = i % 4 == 0 ? "a,\"b\"" : "plain";
    whole.add_row({x, y, k, s});
    wc.add_row({x, y, k, s});
    wj.add_row({x, y, k, s});
    // The rows not yet formatted are at most four blocks of 4096 (the one being filled, two
    // queued, one being formatted): by the last row more than 1 MB has gone to the temporary,
    // and the target appears only at finish().
    if (i == n - 1) {
      CHECK_FALSE(fs::exists(csv));
      std::uintmax_t written = 0;
      for (const auto& e : fs::directory_iterator(dir.path))
        if (e.path().filename().string().rfind(".t.csv.tmp.", 0) == 0) written = fs::file_size(e.path());
      CHECK(written >= (std::size_t{1} << 20));
    }
  }
  CHECK(wc.rows() == n);
  wc.finish();
  wj.finish();
  CHECK(slurp(csv) == obstab::io::to_csv(whole));
  CHECK(slurp(json) == obstab::io::to_json(whole));
  CHECK(dir.entries() == 2);

  // A strict column refuses a non-finite value at its row; the regular file is never created.
  const fs::path bad = dir.path / "bad.csv";
  {
    obstab::io::TableWriter w(columns, Format::csv, bad.string());
    for (int i = 0; i < 30000; ++i) w.add_row({1.0 / 3.0 + i, 0.0, i, "row"});  // > 1 MB: chunks written
    CHECK_THROWS_WITH(w.add_row({std::nan(""), 0.0, 1, "x"}),
                      Catch::Matchers::Contains("column 'x', row 30000"));
  }
  CHECK_FALSE(fs::exists(bad));
  CHECK(dir.entries() == 2);
  // Wrong cells are programming errors.
  obstab::io::TableWriter w(columns, Format::csv, (dir.path / "w.csv").string());
  CHECK_THROWS_AS(w.add_row({1.0, 2.0, 3}), std::logic_error);
  CHECK_THROWS_AS(w.add_row({"text", 2.0, 3, "s"}), std::logic_error);
  CHECK_THROWS_AS(w.add_row({1.0, 2.0, 3.5, "s"}), std::logic_error);
}

TEST_CASE("output: a TableWriter's repeated and negated values read back as the whole table's",
          "[io][output][tables]") {
  // The CSV writer reuses the previous row's text of a column for an equal value and toggles its
  // sign for the exact negation. Reference: to_csv of the same rows, which formats every cell.
  Table columns;
  columns.add_double_column("a", /*nullable=*/true).add_double_column("b").add_int_column("k");
  Table whole = columns;
  TempDir dir("obstab_test_table_writer_reuse");
  const fs::path csv = dir.path / "r.csv";
  obstab::io::TableWriter w(columns, Format::csv, csv.string());
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> a = {0.0,     -0.0, 0.0,  1.5,  -1.5, -1.5,    1.5,      inf,  1.5,  -1.5, 1e-300,
                                 -1e-300, 2.0,  -inf, -2.0, 2.0,  1.0 / 3, -1.0 / 3, -0.0, -0.0, 0.0};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  for (std::size_t i = 0; i < 3 * 4096 + 17; ++i) {  // several blocks: the formatting thread runs
    const double x = a[i % a.size()];
    double y = u(rng);
    if (i % 3 == 1) y = -y;  // exact negations of a fresh value
    const long k = static_cast<long>(i % 7) - 3;
    whole.add_row({x, i % 5 == 0 ? static_cast<double>(k) : y, k});
    if (i % 5 == 0) {
      w.add_row({x, k, k});  // an int cell in a double column
    } else {
      w.add_row({x, y, k});
    }
  }
  w.finish();
  CHECK(slurp(csv) == obstab::io::to_csv(whole));
}

TEST_CASE("output: a write error of the CSV formatting thread reaches the caller", "[io][output][tables]") {
  TempDir dir("obstab_test_table_writer_error");
  const fs::path full_node = dir.path / "full";
  if (::mknod(full_node.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) {
    WARN("mknod not permitted here: /dev/full case skipped");
    return;
  }
  Table columns;
  columns.add_double_column("x").add_string_column("s");
  const auto fill = [&](obstab::io::TableWriter& w) {
    for (int i = 0; i < 100000; ++i) w.add_row({1.0 / 3.0 + i, "a row of text"});  // > 1 MB
    w.finish();
  };
  obstab::io::TableWriter w(columns, Format::csv, full_node.string());
  CHECK_THROWS_MATCHES(fill(w), OutputError,
                       Catch::Matchers::Message("output " + full_node.string() +
                                                ": write failed (No space left on device)"));
  CHECK(fs::is_character_file(full_node));
}
