#pragma once
// Output targets that never destroy what the user did not ask to replace.
//
//   obstab::io::OutputFile out("poles.csv");   // opens (InputError when it cannot)
//   out.write("speed_pu,branch,re,im\n");      // any number of chunks (OutputError on failure)
//   out.commit();                              // the result appears at once, whole
//
// What a path names decides how it is written:
//  - "" or "-" (and /dev/stdout, /dev/fd/1): standard output, written in place through std::cout.
//  - A regular file, or a name that does not exist yet: written atomically. The chunks go to a
//    temporary file in the target's directory (".NAME.tmp.XXXXXX", or ".obstab.tmp.XXXXXX" when
//    that would exceed the file-system's name limit), which commit() flushes and renames over
//    the target; an existing file keeps its permission bits. Until commit() the target is
//    untouched; without commit() (an error, an exception) the temporary is removed.
//  - A symbolic link: followed (also a chain of links, also a dangling one); its final target is
//    written as above and the link stays a link.
//  - A character or block device (/dev/null, /dev/full, a terminal), a FIFO, a socket, or a
//    descriptor path (/dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N): written in place,
//    never replaced.
// Errors: a target that cannot be opened or created (no such directory, a directory, no
// permission) throws InputError (bad input, exit code 2 in the CLI); a failed write, flush or
// rename (ENOSPC, EPIPE, EIO) throws OutputError naming the output (exit code 1).
//
// Interrupts: after install_output_signal_cleanup(), SIGINT, SIGTERM and SIGHUP remove every
// temporary an OutputFile holds, then end the process by the same signal (exit status 128 + the
// signal number, e.g. 130 for Ctrl-C), so an interrupted run leaves no file behind.
#include <stdexcept>
#include <string>
#include <string_view>

namespace obstab::io {

// A write to an output failed after it was opened (disk full, broken pipe, I/O error). what() is
// "output <path>: <detail>", e.g. "output full.csv: cannot write (No space left on device)".
class OutputError : public std::runtime_error {
 public:
  OutputError(const std::string& path, const std::string& detail)
      : std::runtime_error("output " + path + ": " + detail), path_(path), detail_(detail) {}
  const std::string& path() const { return path_; }      // as shown (cut when very long)
  const std::string& detail() const { return detail_; }  // what failed and why

 private:
  std::string path_, detail_;
};

class OutputFile {
 public:
  // path: as described above. Throws a FieldError on "io::OutputFile::path" when the target cannot be opened.
  explicit OutputFile(const std::string& path);
  ~OutputFile();  // removes the temporary of an uncommitted atomic write
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Appends data. Throws OutputError naming the output.
  void write(std::string_view data);
  // Finishes the output: the atomic case flushes, closes and renames; the in-place case closes
  // (standard output is flushed, not closed). Throws OutputError. Call once.
  void commit();

  const std::string& path() const { return path_; }
  // True when the output is written in place (standard output, a device, a FIFO, ...).
  bool in_place() const { return temp_.empty(); }

 private:
  [[noreturn]] void fail(int error_number, const char* what);
  void discard() noexcept;

  std::string path_;    // as given (for messages)
  std::string target_;  // the final regular file of an atomic write ("" in place)
  std::string temp_;    // the temporary of an atomic write ("" in place)
  int fd_ = -1;
  bool owns_fd_ = false;
  bool done_ = false;
  bool to_cout_ = false;  // standard output, written through std::cout
  int slot_ = -1;         // index in the signal-cleanup registry
};

// A private temporary file for a library that writes only to a file name (libmatio): created
// empty in $TMPDIR (default /tmp) as "obstab.scratch.XXXXXX", removed by the destructor and, like
// an OutputFile's temporary, by the signal cleanup. Throws OutputError when it cannot be created.
class ScratchFile {
 public:
  ScratchFile();
  ~ScratchFile();
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::string& path() const { return path_; }
  // Appends the file's content to out in chunks of 1 MB (OutputError when reading fails).
  void copy_to(OutputFile& out) const;

 private:
  std::string path_;
  int slot_ = -1;
};

// Installs the SIGINT / SIGTERM / SIGHUP handlers described above (idempotent). A library user
// who installs handlers of their own does not call it.
void install_output_signal_cleanup();

}  // namespace obstab::io
