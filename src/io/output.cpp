// Output targets: atomic regular files, in-place devices and pipes, signal cleanup.
// See include/obstab/io/output.hpp.
#include "obstab/io/output.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <optional>
#include <system_error>
#include <vector>

#include "obstab/error.hpp"
#include "obstab/io/tables.hpp"

namespace obstab::io {
namespace {

// ---- the registry of temporaries removed by the signal handler (async-signal-safe: lock-free
// atomics and fixed buffers only)

constexpr int kSlots = 16;
struct Slot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 holds a temporary
  char path[PATH_MAX] = {};
};
Slot g_slots[kSlots];

int register_temporary(const std::string& path) {
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_slots[i].state.compare_exchange_strong(expected, 1)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].state.store(2);
      return i;
    }
  }
  return -1;  // more than kSlots open outputs: the extra ones are not cleaned up on a signal
}

void unregister_temporary(int slot) {
  if (slot >= 0 && slot < kSlots) g_slots[slot].state.store(0);
}

extern "C" void remove_temporaries_and_reraise(int sig) {
  for (Slot& slot : g_slots) {
    if (slot.state.load() == 2) ::unlink(slot.path);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

// ---- paths

std::string shown_path(const std::string& path) { return path.empty() || path == "-" ? "stdout" : path; }

std::string error_text(int error_number) { return std::generic_category().message(error_number); }

// The descriptor a path names without opening a file: "-" and "" are 1; /dev/stdout,
// /dev/stderr, /dev/fd/N, /proc/self/fd/N and /proc/<own pid>/fd/N.
std::optional<int> descriptor_of(const std::string& path) {
  if (path.empty() || path == "-" || path == "/dev/stdout") return 1;
  if (path == "/dev/stderr") return 2;
  const auto number_after = [&path](const std::string& prefix) -> std::optional<int> {
    if (path.size() <= prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
    int n = 0;
    for (std::size_t i = prefix.size(); i < path.size(); ++i) {
      const char c = path[i];
      if (c < '0' || c > '9' || n > 100000000) return std::nullopt;
      n = n * 10 + (c - '0');
    }
    return n;
  };
  if (auto n = number_after("/dev/fd/")) return n;
  if (auto n = number_after("/proc/self/fd/")) return n;
  if (auto n = number_after("/proc/" + std::to_string(::getpid()) + "/fd/")) return n;
  return std::nullopt;
}

std::string parent_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string leaf_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

// ------------------------------------------------------------------------------------ OutputFile

OutputFile::OutputFile(const std::string& path) : path_(path) {
  const auto bad = [this](const std::string& why) -> FieldError {
    return FieldError("io::OutputFile::path", shown_path(path_), "cannot write (" + why + ")");
  };
  if (path_.empty() || path_ == "-") {
    to_cout_ = true;  // through std::cout, so that a program that redirects it gets the output
    return;
  }
  // Follow the path through symbolic links to what it finally names.
  std::string p = path_;
  for (int hops = 0;; ++hops) {
    if (hops > 40) throw bad(error_text(ELOOP));
    if (const auto fd = descriptor_of(p)) {
      if (*fd == 1) {
        to_cout_ = true;
        return;
      }
      fd_ = ::fcntl(*fd, F_DUPFD_CLOEXEC, 3);
      if (fd_ < 0) throw bad(error_text(errno));
      owns_fd_ = true;
      return;
    }
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno != ENOENT) throw bad(error_text(errno));
      break;  // a new file at p
    }
    if (S_ISLNK(st.st_mode)) {
      std::vector<char> buffer(PATH_MAX + 1);
      const ssize_t n = ::readlink(p.c_str(), buffer.data(), buffer.size() - 1);
      if (n < 0) throw bad(error_text(errno));
      const std::string link(buffer.data(), static_cast<std::size_t>(n));
      p = !link.empty() && link.front() == '/' ? link : parent_of(p) + "/" + link;
      continue;
    }
    if (S_ISDIR(st.st_mode)) throw bad("is a directory");
    if (!S_ISREG(st.st_mode)) {
      // A device, FIFO or socket: written in place, never replaced.
      fd_ = ::open(p.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
      if (fd_ < 0) throw bad(error_text(errno));
      owns_fd_ = true;
      return;
    }
    break;  // an existing regular file at p
  }

  // Atomic write of the regular file p: a temporary in its directory, renamed by commit().
  target_ = p;
  const std::string dir = parent_of(p);
  const std::string leaf = leaf_of(p);
  if (leaf.empty() || leaf == "." || leaf == "..") throw bad("is a directory");
  long name_max = ::pathconf(dir.c_str(), _PC_NAME_MAX);
  if (name_max <= 0) name_max = 255;
  std::string temp_leaf = "." + leaf + ".tmp.XXXXXX";
  if (temp_leaf.size() > static_cast<std::size_t>(name_max)) temp_leaf = ".obstab.tmp.XXXXXX";
  std::string temp = (dir == "/" ? std::string("/") : dir + "/") + temp_leaf;
  std::vector<char> name(temp.begin(), temp.end());
  name.push_back('\0');
  // SIGINT, SIGTERM and SIGHUP wait from the creation of the temporary until it is registered:
  // one arriving in between would leave it behind.
  sigset_t interrupts, previous;
  sigemptyset(&interrupts);
  sigaddset(&interrupts, SIGINT);
  sigaddset(&interrupts, SIGTERM);
  sigaddset(&interrupts, SIGHUP);
  ::pthread_sigmask(SIG_BLOCK, &interrupts, &previous);
  fd_ = ::mkostemp(name.data(), O_CLOEXEC);
  const int create_error = errno;
  if (fd_ >= 0) {
    temp_ = name.data();
    owns_fd_ = true;
    slot_ = register_temporary(temp_);
  }
  ::pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  if (fd_ < 0) throw bad(error_text(create_error));
  // The replaced file's permission bits, or the usual ones of a new file (0666 & ~umask).
  mode_t mode = 0;
  struct stat st {};
  if (::stat(target_.c_str(), &st) == 0) {
    mode = st.st_mode & 07777;
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    mode = 0666 & ~mask;
  }
  if (::fchmod(fd_, mode) != 0) {
    const int err = errno;
    discard();
    throw bad(error_text(err));
  }
}

OutputFile::~OutputFile() {
  if (!done_) discard();
}

void OutputFile::discard() noexcept {
  if (owns_fd_ && fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temp_.empty()) ::unlink(temp_.c_str());
  unregister_temporary(slot_);
  slot_ = -1;
  done_ = true;
}

void OutputFile::fail(int error_number, const char* what) {
  const std::string shown = shown_path(path_);
  const std::string detail = std::string(what) + " (" + error_text(error_number) + ")";
  discard();
  throw OutputError(shown, detail);
}

void OutputFile::write(std::string_view data) {
  if (done_) throw std::logic_error("obstab::io::OutputFile: write after commit or failure");
  if (to_cout_) {
    errno = 0;
    std::cout.write(data.data(), static_cast<std::streamsize>(data.size()));
    if (!std::cout) fail(errno != 0 ? errno : EIO, "write failed");
    return;
  }
  std::size_t written = 0;
  while (written < data.size()) {
    const ssize_t n = ::write(fd_, data.data() + written, data.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(errno, "write failed");
    }
    if (n == 0) fail(EIO, "write failed");
    written += static_cast<std::size_t>(n);
  }
}

void OutputFile::commit() {
  if (done_) throw std::logic_error("obstab::io::OutputFile: commit twice or after a failure");
  if (to_cout_) {
    errno = 0;
    std::cout.flush();
    if (!std::cout) fail(errno != 0 ? errno : EIO, "write failed");
    done_ = true;
    return;
  }
  if (owns_fd_) {
    const int fd = fd_;
    fd_ = -1;
    owns_fd_ = false;
    if (::close(fd) != 0 && errno != EINTR) fail(errno, "write failed");
  }
  if (!temp_.empty()) {
    if (std::rename(temp_.c_str(), target_.c_str()) != 0) fail(errno, "cannot replace the file");
    temp_.clear();
  }
  unregister_temporary(slot_);
  slot_ = -1;
  done_ = true;
}

// ----------------------------------------------------------------------------------- ScratchFile

ScratchFile::ScratchFile() {
  const char* dir = std::getenv("TMPDIR");
  std::string name = std::string(dir && *dir ? dir : "/tmp") + "/obstab.scratch.XXXXXX";
  std::vector<char> buffer(name.begin(), name.end());
  buffer.push_back('\0');
  const int fd = ::mkostemp(buffer.data(), O_CLOEXEC);
  if (fd < 0) throw OutputError(name, "cannot create a temporary file (" + error_text(errno) + ")");
  ::close(fd);
  path_ = buffer.data();
  slot_ = register_temporary(path_);
}

ScratchFile::~ScratchFile() {
  ::unlink(path_.c_str());
  unregister_temporary(slot_);
}

void ScratchFile::copy_to(OutputFile& out) const {
  const int fd = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw OutputError(path_, "cannot read the temporary file (" + error_text(errno) + ")");
  std::vector<char> buffer(std::size_t{1} << 20);
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw OutputError(path_, "cannot read the temporary file (" + error_text(err) + ")");
    }
    if (n == 0) break;
    try {
      out.write(std::string_view(buffer.data(), static_cast<std::size_t>(n)));
    } catch (...) {
      ::close(fd);
      throw;
    }
  }
  ::close(fd);
}

void install_output_signal_cleanup() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;  // e.g. nohup
    struct sigaction action {};
    action.sa_handler = remove_temporaries_and_reraise;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;
    ::sigaction(sig, &action, nullptr);
  }
}

// ------------------------------------------------------------------- the whole-content writers

void write_file_atomic(const std::string& path, const std::string& content) {
  if (path.empty()) throw FieldError("io::OutputFile::path", "", "cannot write (empty file name)");
  OutputFile out(path);
  out.write(content);
  out.commit();
}

void write_output(const std::string& content, const std::string& path) {
  OutputFile out(path);
  out.write(content);
  out.commit();
}

}  // namespace obstab::io
