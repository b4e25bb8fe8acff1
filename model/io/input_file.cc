#include "model/io/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "model/io/input_error.h"

namespace avs::io {

namespace {

std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a file";
}

[[noreturn]] void NotRegular(const std::string& path, mode_t mode) {
  throw IoError(path + ": not a regular file (" + KindOf(mode) + ")");
}

}  // namespace

void CheckRegularFile(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) throw IoError(path + ": cannot open file (" + std::strerror(errno) + ")");
  if (!S_ISREG(st.st_mode)) NotRegular(path, st.st_mode);
}

std::string ReadInputFile(const std::string& path, size_t max_bytes) {
  // stat first: opening a FIFO for reading blocks until a writer appears.
  CheckRegularFile(path);
  // O_NONBLOCK: the file may have been swapped for a FIFO since; fstat below checks again.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw IoError(path + ": cannot open file (" + std::strerror(errno) + ")");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st;
  if (::fstat(fd, &st) != 0) throw IoError(path + ": cannot read file (" + std::strerror(errno) + ")");
  if (!S_ISREG(st.st_mode)) NotRegular(path, st.st_mode);
  if (static_cast<unsigned long long>(st.st_size) > max_bytes)
    throw IoError(path + ": the file is " + std::to_string(st.st_size) + " bytes, larger than the limit of " +
                  std::to_string(max_bytes) + " (docs/limits.md)");
  std::string out;
  out.reserve(static_cast<size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError(path + ": cannot read file (" + std::strerror(errno) + ")");
    }
    if (n == 0) break;
    if (out.size() + static_cast<size_t>(n) > max_bytes)
      throw IoError(path + ": the file grew beyond the limit of " + std::to_string(max_bytes) + " bytes while read");
    out.append(buf, static_cast<size_t>(n));
  }
  return out;
}

}  // namespace avs::io
