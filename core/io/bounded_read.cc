// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "core/io/bounded_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "core/error.h"

namespace dul {
namespace {

const char* kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

// Owns the descriptor; checks type and size on the descriptor itself.
struct CheckedFile {
  int fd = -1;
  uint64_t size = 0;
  CheckedFile(const std::string& path, uint64_t max_bytes, const std::string& what) {
    // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer forever.
    fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) throw FormatError(path + ": cannot open " + what + ": " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      const int err = errno;
      ::close(fd);
      throw FormatError(path + ": cannot read " + what + ": " + std::strerror(err));
    }
    if (!S_ISREG(st.st_mode)) {
      ::close(fd);
      throw FormatError(path + ": the " + what + " is " + kind_of(st.st_mode) + ", not a regular file");
    }
    size = static_cast<uint64_t>(st.st_size);
    if (size > max_bytes) {
      ::close(fd);
      throw FormatError(path + ": the " + what + " is " + std::to_string(size) + " bytes, over the limit of " +
                        std::to_string(max_bytes));
    }
  }
  ~CheckedFile() {
    if (fd >= 0) ::close(fd);
  }
  CheckedFile(const CheckedFile&) = delete;
  CheckedFile& operator=(const CheckedFile&) = delete;

  // Reads to the end, never more than `limit` bytes (the file may grow while it is read).
  template <class Buffer>
  Buffer read_all(const std::string& path, uint64_t limit, const std::string& what) {
    Buffer out;
    out.resize(static_cast<size_t>(size));
    size_t got = 0;
    for (;;) {
      if (got == out.size()) {
        if (out.size() >= limit) {
          char probe;
          const ssize_t n = ::read(fd, &probe, 1);
          if (n > 0)
            throw FormatError(path + ": the " + what + " grew over the limit of " + std::to_string(limit) +
                              " bytes while it was read");
          break;
        }
        out.resize(std::min<size_t>(static_cast<size_t>(limit), out.size() + 4096));
      }
      const ssize_t n = ::read(fd, &out[got], out.size() - got);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) throw FormatError(path + ": cannot read " + what + ": " + std::strerror(errno));
      if (n == 0) break;
      got += static_cast<size_t>(n);
    }
    out.resize(got);
    return out;
  }
};

}  // namespace

uint64_t check_regular_file(const std::string& path, uint64_t max_bytes, const std::string& what) {
  return CheckedFile(path, max_bytes, what).size;
}

std::string read_bounded_text(const std::string& path, uint64_t max_bytes, const std::string& what) {
  CheckedFile f(path, max_bytes, what);
  return f.read_all<std::string>(path, max_bytes, what);
}

std::vector<uint8_t> read_bounded_bytes(const std::string& path, uint64_t max_bytes, const std::string& what) {
  CheckedFile f(path, max_bytes, what);
  return f.read_all<std::vector<uint8_t>>(path, max_bytes, what);
}

}  // namespace dul
