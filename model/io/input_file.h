#pragma once
// The one function every loader reads a file through. Only a regular file is read: a FIFO would
// block forever, a directory is not "an empty file", and /dev/zero or /dev/urandom would allocate
// without bound. A file larger than max_bytes is refused before it is read (docs/limits.md).
#include <cstddef>
#include <string>

namespace avs::io {

inline constexpr size_t kMaxInputFileBytes = size_t{64} << 20;  // 64 MiB of text

// The whole file. Throws IoError ("<path>: not a regular file (a directory)", "cannot open",
// "larger than the limit") naming the path.
std::string ReadInputFile(const std::string& path, size_t max_bytes = kMaxInputFileBytes);

// Throws IoError unless `path` names an existing regular file (same words as ReadInputFile), for
// inputs read by another library (images read by OpenCV).
void CheckRegularFile(const std::string& path);

}  // namespace avs::io
