#pragma once
// The one validation layer for files a person writes (head, plan, target, dataset, simulation,
// observation and detection files). The text is parsed once by yaml-cpp and converted into our
// own tree, which is where every file-wide rule is enforced, before any loader sees a value:
//  - a duplicate key is an error naming both lines (yaml-cpp would silently keep the first);
//  - every key and text value is valid UTF-8;
//  - aliases may not expand the file beyond a bound (a "billion laughs" file is refused);
//  - yaml-cpp's own exception text never reaches the user.
// Loaders then ask for what they need; nothing has a silent default, unknown keys are errors, a
// number is parsed strictly (model/io/parse_number.h), an integer is range-checked in the type
// it is stored in, and a quantity is converted to mm or rad once, refused when the conversion
// overflows or leaves the physical limits below (docs/limits.md).
#include <functional>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/io/input_error.h"
#include "model/units.h"

namespace avs::io {

// Physical limits of anything a file may describe (internal units; docs/limits.md). They are far
// beyond any real head and far below where double arithmetic loses meaning, so a typo
// (`d: 1e307`, a length in µm written as m) is caught at load with the field named.
inline constexpr double kMaxLengthMm = 1e6;        // 1 km: any length, position or tolerance
inline constexpr double kMaxAngleRad = 1e3;        // ~160 turns: any angle (multi-turn joints)
inline constexpr double kMaxAngleToleranceRad = 3.2;  // a little above pi: an angular tolerance
inline constexpr double kMinFocalLengthMm = 1e-3;  // 1 µm
inline constexpr double kMaxFocalLengthMm = 1e5;   // 100 m
inline constexpr double kMaxPixels = 1e6;          // any pixel coordinate, |u|, |v|

// Where a number may lie relative to zero.
enum class Sign { kAny, kPositive, kNonNegative };

struct FileUnits;

namespace detail {
struct Tree;
struct Node;
// For the tests and the fuzz target fuzz_yaml: LoadString takes the content of plain literal
// blocks out of the text before yaml-cpp reads it (yaml_node.cc, BlankLiteralBlocks). "" when
// LoadString gives `text` exactly the tree (every kind, text, key and line) or the error yaml-cpp
// alone gives it, otherwise where they differ.
std::string CompareWithYamlCpp(const std::string& text);
// How many literal blocks of `text` that fast path takes out and yaml-cpp confirms (0 when
// LoadString reads the original text instead).
size_t LiteralBlocksTakenOut(const std::string& text);
}  // namespace detail

class NumberRow;

class YamlNode {
 public:
  // Parses a file (a regular file only: see ReadInputFile); a syntax error becomes an InputError
  // with its line, an unreadable file an IoError.
  static YamlNode LoadFile(const std::string& path);
  static YamlNode LoadString(const std::string& text, const std::string& name);

  const std::string& file() const;
  const std::string& path() const { return path_; }
  int line() const;

  bool IsMap() const;
  bool IsSequence() const;
  bool IsScalar() const;
  bool IsNull() const;

  bool Has(const std::string& key) const;
  // Required member: a missing key is reported at this node's line.
  YamlNode operator[](const std::string& key) const;
  std::optional<YamlNode> Optional(const std::string& key) const;
  // The file line of a key of this map, in file order (a map value's own line() is where the
  // value starts, the next line for a block); throws when absent.
  int KeyLine(const std::string& key) const;
  // The keys of this map in file order.
  std::vector<std::string> Keys() const;
  // Every key must be one of `allowed`.
  void CheckKeys(std::initializer_list<const char*> allowed) const;

  std::vector<YamlNode> Sequence() const;                          // requires a sequence
  std::vector<std::pair<std::string, YamlNode>> Map() const;       // requires a map, file order

  std::string String() const;
  double Double() const;
  // An integer that fits in an int (the type every loader stores): 2147483648 is an error, never
  // a truncated value. Returned as long for callers that compare before narrowing.
  long Int() const;
  // An integer in [lo, hi] (the message names the range).
  int Int(long lo, long hi) const;
  // Any 64-bit integer.
  long long Long() const;
  bool Bool() const;
  // A number that must be > 0 (or >= 0).
  double Positive() const;
  double NonNegative() const;
  // A number in [lo, hi] (no unit conversion).
  double InRange(double lo, double hi) const;

  // Quantities: the number times the file's unit, in mm or rad, refused when the result is not
  // finite or beyond kMaxLengthMm / kMaxAngleRad (or has the wrong sign).
  double Length(const FileUnits& units, Sign sign = Sign::kAny) const;
  double Angle(const FileUnits& units, Sign sign = Sign::kAny) const;
  double Quantity(const FileUnits& units, bool angular, Sign sign = Sign::kAny) const;
  // A tolerance (>= 0): lengths up to kMaxLengthMm, angles up to kMaxAngleToleranceRad.
  double Tolerance(const FileUnits& units, bool angular) const;
  // A number times `scale`, refused unless finite, |result| <= max_abs and of the given sign;
  // `unit` names the internal unit in messages.
  double Scaled(double scale, double max_abs, const char* unit, Sign sign = Sign::kAny) const;

  [[noreturn]] void Fail(const std::string& message) const;

  // A table of numbers (NumberRow below): a literal block scalar with one row per line, the
  // numbers separated by blanks,
  //     corners: |
  //       0 0 108.10890898366827 77.20203873463558
  //       0 1 146.71214494203755 73.4992085703584
  // or, the same table, a list of lists (`[[0, 0, 108.1, 77.2], ...]`; `[]` is an empty table).
  // The block is the form avs writes for long machine-written tables (ground-truth corners,
  // detection caches): yaml-cpp builds a node for every number of a list but scans a block as
  // one scalar, 5x faster, and LoadString takes a plain block's content out of yaml-cpp's way
  // altogether (docs/performance.md, parsing). Blank lines are skipped; a row
  // with other than `columns` numbers is refused, its message naming `layout` (e.g. "[tag_id,
  // corner, u, v]"). fn is called once per row, in file order; each row knows its file line.
  void ForEachNumberRow(int columns, const char* layout, const std::function<void(const NumberRow&)>& fn) const;

 private:
  YamlNode(std::shared_ptr<const detail::Tree> tree, const detail::Node* node, std::string path, int line_hint)
      : tree_(std::move(tree)), node_(node), path_(std::move(path)), line_hint_(line_hint) {}
  std::string Child(const std::string& key) const;
  std::string Describe() const;
  const std::string& Scalar() const;

  std::shared_ptr<const detail::Tree> tree_;
  const detail::Node* node_ = nullptr;  // null: an absent node
  std::string path_;
  int line_hint_ = 0;
};

// One row of a YamlNode::ForEachNumberRow table: its numbers as text, checked and parsed when
// asked for, with the same rules and messages as YamlNode's (file, line, field).
class NumberRow {
 public:
  int line() const { return line_; }
  int size() const { return static_cast<int>(cells_.size()); }
  double Double(int column) const;
  // An integer in [lo, hi].
  int Int(int column, long lo, long hi) const;
  // As YamlNode::Scaled.
  double Scaled(int column, double scale, double max_abs, const char* unit, Sign sign = Sign::kAny) const;
  [[noreturn]] void Fail(const std::string& message) const;

 private:
  friend class YamlNode;
  const std::string* file_ = nullptr;
  const std::string* table_path_ = nullptr;  // the table's field; a row's is table_path_[index_]
  size_t index_ = 0;
  int line_ = 0;
  std::vector<std::string_view> cells_;
};

// A short, printable excerpt of text from a file, for messages: at most `max_chars` characters,
// control characters and invalid UTF-8 shown as '?', "..." when cut. A message never echoes a
// whole foreign file (`--head /etc/passwd`).
std::string Excerpt(const std::string& text, size_t max_chars = 40);
// The first byte at which `s` stops being valid UTF-8 (s.size() when it is valid): the rule every
// YAML file follows, for the other formats avs reads (URDF, CSV rows).
size_t FirstInvalidUtf8(const std::string& s);

// units: {length: in, angle: deg} — both required where a file holds lengths and angles.
struct FileUnits {
  LengthUnit length;
  AngleUnit angle;
};
FileUnits ReadUnits(const YamlNode& root);

}  // namespace avs::io
