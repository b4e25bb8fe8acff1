#pragma once
// A thin layer over yaml-cpp that remembers where each node came from (file, line, field path),
// so that every loader error can say exactly what is wrong and where. Loaders ask for what they
// need; nothing has a silent default, and unknown keys are errors (a typo is not ignored).
#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "model/io/input_error.h"
#include "model/units.h"

namespace avs::io {

class YamlNode {
 public:
  // Parses a file; a syntax error becomes an InputError with its line.
  static YamlNode LoadFile(const std::string& path);
  static YamlNode LoadString(const std::string& text, const std::string& name);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  int line() const { return node_.Mark().line >= 0 ? node_.Mark().line + 1 : line_hint_; }

  bool IsMap() const { return node_.IsMap(); }
  bool IsSequence() const { return node_.IsSequence(); }
  bool IsScalar() const { return node_.IsScalar(); }
  bool IsNull() const { return !node_ || node_.IsNull(); }

  bool Has(const std::string& key) const;
  // Required member: a missing key is reported at this node's line.
  YamlNode operator[](const std::string& key) const;
  std::optional<YamlNode> Optional(const std::string& key) const;
  // Every key must be one of `allowed`.
  void CheckKeys(std::initializer_list<const char*> allowed) const;

  std::vector<YamlNode> Sequence() const;                          // requires a sequence
  std::vector<std::pair<std::string, YamlNode>> Map() const;       // requires a map, file order

  std::string String() const;
  double Double() const;
  long Int() const;
  bool Bool() const;
  // A number that must be > 0 (or >= 0).
  double Positive() const;
  double NonNegative() const;

  [[noreturn]] void Fail(const std::string& message) const;

  const YAML::Node& raw() const { return node_; }

 private:
  YamlNode(YAML::Node node, std::string file, std::string path, int line_hint)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)), line_hint_(line_hint) {}
  std::string Child(const std::string& key) const;
  std::string Describe() const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  int line_hint_ = 0;
};

// units: {length: in, angle: deg} — both required where a file holds lengths and angles.
struct FileUnits {
  LengthUnit length;
  AngleUnit angle;
};
FileUnits ReadUnits(const YamlNode& root);

}  // namespace avs::io
