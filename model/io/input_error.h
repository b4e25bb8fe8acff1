#pragma once
// Errors in files a person writes. Every message names the file, the line and the field, and
// says what was expected: "heads/x.yaml:14: links[2].alpha: expected a number, got 'ninety'".
#include <stdexcept>
#include <string>

namespace avs::io {

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, int line, const std::string& field, const std::string& what)
      : std::runtime_error(file + ":" + std::to_string(line) + ": " +
                           (field.empty() ? "" : field + ": ") + what),
        file_(file), line_(line), field_(field) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_;
  int line_;
  std::string field_;
};

// A file that cannot be read or written at all.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace avs::io
