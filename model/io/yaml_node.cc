#include "model/io/yaml_node.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string_view>
#include <unordered_map>

#include "model/io/input_file.h"
#include "model/io/parse_number.h"

namespace avs::io {

namespace detail {

struct Node {
  enum class Kind { kNull, kScalar, kSequence, kMap } kind = Kind::kNull;
  int line = 1;                 // 1-based
  std::string scalar;           // kScalar
  std::vector<Node> children;   // kSequence, kMap (values)
  std::vector<std::string> keys;  // kMap, parallel to children
  std::vector<int> key_lines;     // kMap
};

struct Tree {
  std::string file;
  Node root;
};

}  // namespace detail

size_t FirstInvalidUtf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  size_t i = 0;
  while (i < n) {
    const unsigned char c = p[i];
    size_t len;
    unsigned min;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      len = 2, min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3, min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4, min = 0x10000;
    } else {
      return i;
    }
    if (i + len > n) return i;
    unsigned cp = c & (0x7F >> len);
    for (size_t k = 1; k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i;
    i += len;
  }
  return n;
}

namespace {

using detail::Node;

// A literal block scalar whose content lines LoadString took out of the text before yaml-cpp saw
// it (BlankLiteralBlocks).
struct LiteralBlock {
  int line = 0, column = 0;  // 0-based, of its '|' indicator in the blanked text: yaml-cpp's Mark
  int removed = 0;           // content lines taken out after it
  int removed_before = 0;    // by the blocks before it
  std::string value;         // the scalar as YAML reads it (clip chomping: one final line break)
  bool attached = false;     // yaml-cpp read an empty block scalar at that mark (Converter)
};

bool IsPrintableAscii(char c) { return c >= 0x20 && c <= 0x7E; }

// The column of the key of a block-mapping line `[- ]*key: |` whose value is a literal block with
// every default (clip chomping, indentation detected), or -1 for any other line. The key is plain
// (letters, digits, '_', '.', '-', not starting with '-') or double-quoted without escapes: the
// keys avs writes before its tables.
int LiteralBlockKeyColumn(std::string_view l) {
  size_t i = 0;
  while (i < l.size() && l[i] == ' ') ++i;
  while (i + 1 < l.size() && l[i] == '-' && l[i + 1] == ' ') {
    i += 2;
    while (i < l.size() && l[i] == ' ') ++i;
  }
  const size_t key = i;
  if (i < l.size() && l[i] == '"') {
    for (++i; i < l.size() && l[i] != '"'; ++i)
      if (!IsPrintableAscii(l[i]) || l[i] == '\\') return -1;
    if (i == l.size()) return -1;
    ++i;
  } else {
    const auto plain = [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-';
    };
    if (i == l.size() || !plain(l[i]) || l[i] == '-') return -1;
    while (i < l.size() && plain(l[i])) ++i;
  }
  return l.substr(i) == ": |" ? static_cast<int>(key) : -1;
}

// yaml-cpp scans a block scalar character by character through its regular expressions (about
// 600 instructions a byte, as much as any other YAML: docs/performance.md, parsing), and avs's
// long tables are such blocks. So the content lines of every literal block whose extent is plain
// are taken out here (yaml-cpp's cost is per line even when the line is empty): yaml-cpp then
// reads each as an empty block, and the Converter puts the value back and gives every node its
// line in the original text. Plain means:
// the indicator line as LiteralBlockKeyColumn says, then lines indented by n > the key's column
// (n from the first line, which must hold text) holding printable ASCII (tabs after the first
// character), empty lines between them; the block ends before the first other line, trailing
// empty lines staying in the text. Anything else is left to yaml-cpp, and so is a whole file
// whose blocks yaml-cpp does not confirm (LoadString).
std::string BlankLiteralBlocks(const std::string& text, std::vector<LiteralBlock>* blocks) {
  std::string out;
  const std::string_view t(text);
  const auto line_at = [&](size_t pos, size_t* next) {
    const size_t eol = t.find('\n', pos);
    *next = eol == std::string_view::npos ? t.size() : eol + 1;
    return t.substr(pos, (eol == std::string_view::npos ? t.size() : eol) - pos);
  };
  size_t pos = 0, copied = 0;
  int line = 0, removed_so_far = 0;
  while (pos < t.size()) {
    size_t next;
    const std::string_view l = line_at(pos, &next);
    const int key = l.size() > 3 && l.back() == '|' ? LiteralBlockKeyColumn(l) : -1;
    pos = next;
    ++line;
    if (key < 0) continue;
    // Content lines: [begin, end) of the text, the last one holding text.
    LiteralBlock b;
    b.line = line - 1 - removed_so_far;
    b.column = static_cast<int>(l.size()) - 1;
    size_t n = 0, p = pos, end = pos;
    int lines = 0, kept_lines = 0;
    std::string value;
    while (p < t.size()) {
      size_t after;
      const std::string_view c = line_at(p, &after);
      if (after == t.size() && (t.empty() || t.back() != '\n')) break;  // the last line has no line break
      if (c.empty()) {
        if (lines == 0) break;
        value += '\n';
        ++lines;
        p = after;
        continue;
      }
      size_t spaces = 0;
      while (spaces < c.size() && c[spaces] == ' ') ++spaces;
      if (lines == 0) n = spaces;
      if (n <= static_cast<size_t>(key) || spaces < n || spaces == c.size() || !IsPrintableAscii(c[spaces])) break;
      bool plain = true;
      for (size_t k = spaces; k < c.size() && plain; ++k) plain = IsPrintableAscii(c[k]) || c[k] == '\t';
      if (!plain) break;
      value.append(c.substr(n));
      value += '\n';
      ++lines;
      kept_lines = lines;
      p = after;
      end = after;
    }
    if (kept_lines == 0) continue;
    // The line that ends the block must end it for YAML too: text that starts left of the block's
    // indentation (not a line of spaces, nor a tab or a carriage return there), or the end.
    if (p < t.size()) {
      size_t after;
      const std::string_view c = line_at(p, &after);
      size_t spaces = 0;
      while (spaces < c.size() && c[spaces] == ' ') ++spaces;
      if (!(spaces < n && spaces < c.size() && c[spaces] > ' ' && c[spaces] <= '~')) continue;
    }
    // Drop the trailing empty lines (they stay in the text; clip chomping drops them anyway).
    value.resize(value.size() - (lines - kept_lines));
    b.value = std::move(value);
    out.append(t.substr(copied, pos - copied));
    copied = end;
    pos = end;
    line += kept_lines;
    b.removed = kept_lines;
    b.removed_before = removed_so_far;
    removed_so_far += kept_lines;
    blocks->push_back(std::move(b));
  }
  if (blocks->empty()) return text;
  out.append(t.substr(copied));
  return out;
}

// Converts yaml-cpp's tree into ours, enforcing the file-wide rules (header comment).
class Converter {
 public:
  Converter(const std::string& file, size_t max_nodes, std::vector<LiteralBlock>* blocks)
      : file_(file), max_nodes_(max_nodes), blocks_(blocks) {}

  void Convert(const YAML::Node& in, Node* out, const std::string& path, int fallback_line, int depth) {
    if (++count_ > max_nodes_)
      throw InputError(file_, fallback_line, path,
                       "the file expands to more than " + std::to_string(max_nodes_) +
                           " values (aliases repeated too often?)");
    if (depth > 256) throw InputError(file_, fallback_line, path, "nested more than 256 levels deep");
    out->line = in.Mark().line >= 0 ? Line(in.Mark()) : fallback_line;
    switch (in.Type()) {
      case YAML::NodeType::Undefined:
      case YAML::NodeType::Null:
        out->kind = Node::Kind::kNull;
        out->line = fallback_line;  // yaml-cpp marks an empty value at the next token
        return;
      case YAML::NodeType::Scalar:
        out->kind = Node::Kind::kScalar;
        out->scalar = in.Scalar();
        CheckText(out->scalar, out->line, path);
        if (out->scalar.empty() && !blocks_->empty()) Attach(in.Mark(), out);
        return;
      case YAML::NodeType::Sequence: {
        out->kind = Node::Kind::kSequence;
        out->children.reserve(in.size());
        size_t i = 0;
        for (const YAML::Node& child : in) {
          out->children.emplace_back();
          Convert(child, &out->children.back(), path + "[" + std::to_string(i++) + "]", out->line, depth + 1);
        }
        return;
      }
      case YAML::NodeType::Map: {
        out->kind = Node::Kind::kMap;
        std::unordered_map<std::string, int> seen;
        for (const auto& kv : in) {
          const int key_line = kv.first.Mark().line >= 0 ? Line(kv.first.Mark()) : out->line;
          if (!kv.first.IsScalar())
            throw InputError(file_, key_line, path, "a key must be plain text, not a list or a map");
          const std::string key = kv.first.Scalar();
          const std::string child_path = path.empty() ? key : path + "." + key;
          CheckText(key, key_line, path.empty() ? "" : path);
          const auto [it, fresh] = seen.emplace(key, key_line);
          if (!fresh)
            throw InputError(file_, key_line, child_path,
                             "duplicate key (first given at line " + std::to_string(it->second) +
                                 "; a key may appear once)");
          out->keys.push_back(key);
          out->key_lines.push_back(key_line);
          out->children.emplace_back();
          Convert(kv.second, &out->children.back(), child_path, key_line, depth + 1);
        }
        return;
      }
    }
  }

 private:
  // The 1-based line in the original text of a mark in the blanked one: after the lines the
  // blocks above it lost.
  int Line(const YAML::Mark& mark) const {
    const auto it = std::lower_bound(blocks_->begin(), blocks_->end(), mark.line,
                                     [](const LiteralBlock& b, int line) { return b.line < line; });
    if (it == blocks_->begin()) return mark.line + 1;
    const LiteralBlock& above = *std::prev(it);
    return mark.line + 1 + above.removed_before + above.removed;
  }

  // An empty scalar at the mark of a taken-out block is that block (its value is printable ASCII,
  // so CheckText has nothing to refuse). An alias may reach it twice: the same value both times.
  void Attach(const YAML::Mark& mark, Node* out) {
    const auto it = std::lower_bound(blocks_->begin(), blocks_->end(), mark.line,
                                     [](const LiteralBlock& b, int line) { return b.line < line; });
    if (it == blocks_->end() || it->line != mark.line || it->column != mark.column) return;
    out->scalar = it->value;
    it->attached = true;
  }

  void CheckText(const std::string& s, int line, const std::string& path) const {
    const size_t bad = FirstInvalidUtf8(s);
    if (bad != s.size())
      throw InputError(file_, line, path,
                       "text is not valid UTF-8 (byte " + std::to_string(bad + 1) + " of '" + Excerpt(s) + "')");
  }

  const std::string& file_;
  size_t max_nodes_;
  std::vector<LiteralBlock>* blocks_;  // sorted by line
  size_t count_ = 0;
};

std::string Join(std::initializer_list<const char*> allowed) {
  std::string list;
  for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
  return list;
}

// Shortest text for a limit in messages.
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string Excerpt(const std::string& text, size_t max_chars) {
  std::string out;
  size_t i = 0, chars = 0;
  while (i < text.size() && chars < max_chars) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      out += (c < 0x20 || c == 0x7F) ? '?' : static_cast<char>(c);
      ++i;
    } else {
      const std::string rest = text.substr(i, 4);
      size_t len = (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3 : (c & 0xF8) == 0xF0 ? 4 : 1;
      if (len > 1 && len <= rest.size() && FirstInvalidUtf8(rest.substr(0, len)) == len)
        out += rest.substr(0, len);
      else
        out += '?', len = 1;
      i += len;
    }
    ++chars;
  }
  if (i < text.size()) out += "...";
  return out;
}

YamlNode YamlNode::LoadFile(const std::string& path) { return LoadString(ReadInputFile(path), path); }

namespace {

// `text` through yaml-cpp and the Converter; with blocks (BlankLiteralBlocks), `text` is the
// blanked text and each block must come back as an empty scalar at its mark: null when one does
// not (the blanking misread the file: the caller parses the original text instead).
std::shared_ptr<detail::Tree> ParseTree(const std::string& text, size_t original_size, const std::string& name,
                                        std::vector<LiteralBlock>* blocks) {
  auto tree = std::make_shared<detail::Tree>();
  tree->file = name;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    // e.msg is yaml-cpp's short description ("illegal map value"); e.what() would repeat the mark.
    throw InputError(name, e.mark.line >= 0 ? e.mark.line + 1 : 1, "", "YAML syntax error: " + e.msg);
  }
  if (!root || root.IsNull()) throw InputError(name, 1, "", "the file is empty");
  try {
    // Aliases may repeat a node; a bound proportional to the text keeps a tiny file from
    // expanding without limit, while every file a person writes is far below it.
    Converter(name, 64 * original_size + 4096, blocks).Convert(root, &tree->root, "", 1, 0);
  } catch (const YAML::Exception& e) {
    throw InputError(name, e.mark.line >= 0 ? e.mark.line + 1 : 1, "", "YAML error: " + e.msg);
  }
  for (const LiteralBlock& b : *blocks)
    if (!b.attached) return nullptr;
  return tree;
}

std::shared_ptr<detail::Tree> ParseTree(const std::string& text, const std::string& name) {
  std::vector<LiteralBlock> blocks;
  const std::string blanked = BlankLiteralBlocks(text, &blocks);
  if (!blocks.empty()) {
    // Any doubt (a block not confirmed, any error) and the original text decides, so a file reads
    // exactly as yaml-cpp alone reads it, errors included (tests/model/parse_number_test.cc and
    // the fuzz target fuzz_yaml compare the two).
    try {
      if (auto tree = ParseTree(blanked, text.size(), name, &blocks)) return tree;
    } catch (const InputError&) {
    }
    blocks.clear();
  }
  return ParseTree(text, text.size(), name, &blocks);
}

bool SameNode(const detail::Node& a, const detail::Node& b, const std::string& path, std::string* why) {
  const auto differ = [&](const std::string& what) {
    *why = (path.empty() ? "the root" : path) + ": " + what;
    return false;
  };
  if (a.kind != b.kind) return differ("kind");
  if (a.line != b.line) return differ("line " + std::to_string(a.line) + " against " + std::to_string(b.line));
  if (a.scalar != b.scalar) return differ("text '" + Excerpt(a.scalar) + "' against '" + Excerpt(b.scalar) + "'");
  if (a.keys != b.keys) return differ("keys");
  if (a.key_lines != b.key_lines) return differ("key lines");
  if (a.children.size() != b.children.size()) return differ("size");
  for (size_t i = 0; i < a.children.size(); ++i)
    if (!SameNode(a.children[i], b.children[i], path + "/" + (a.keys.empty() ? std::to_string(i) : a.keys[i]), why))
      return false;
  return true;
}

}  // namespace

namespace detail {

std::string CompareWithYamlCpp(const std::string& text) {
  std::shared_ptr<detail::Tree> fast, slow;
  std::string fast_error, slow_error;
  try {
    fast = ParseTree(text, "t.yaml");
  } catch (const InputError& e) {
    fast_error = e.what();
  }
  try {
    std::vector<LiteralBlock> none;
    slow = ParseTree(text, text.size(), "t.yaml", &none);
  } catch (const InputError& e) {
    slow_error = e.what();
  }
  if (fast_error != slow_error) return "errors differ: '" + fast_error + "' against yaml-cpp's '" + slow_error + "'";
  if (!fast) return "";
  std::string why;
  return SameNode(fast->root, slow->root, "", &why) ? "" : why;
}

size_t LiteralBlocksTakenOut(const std::string& text) {
  std::vector<LiteralBlock> blocks;
  const std::string blanked = BlankLiteralBlocks(text, &blocks);
  try {
    if (!blocks.empty() && ParseTree(blanked, text.size(), "t.yaml", &blocks)) return blocks.size();
  } catch (const InputError&) {
  }
  return 0;
}

}  // namespace detail

YamlNode YamlNode::LoadString(const std::string& text, const std::string& name) {
  std::shared_ptr<detail::Tree> tree = ParseTree(text, name);
  const detail::Node* node = &tree->root;
  return YamlNode(std::move(tree), node, "", 1);
}

const std::string& YamlNode::file() const { return tree_->file; }

int YamlNode::line() const { return node_ ? node_->line : line_hint_; }

bool YamlNode::IsMap() const { return node_ && node_->kind == Node::Kind::kMap; }
bool YamlNode::IsSequence() const { return node_ && node_->kind == Node::Kind::kSequence; }
bool YamlNode::IsScalar() const { return node_ && node_->kind == Node::Kind::kScalar; }
bool YamlNode::IsNull() const { return !node_ || node_->kind == Node::Kind::kNull; }

const std::string& YamlNode::Scalar() const {
  static const std::string empty;
  return IsScalar() ? node_->scalar : empty;
}

std::string YamlNode::Child(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void YamlNode::Fail(const std::string& message) const { throw InputError(file(), line(), path_, message); }

std::string YamlNode::Describe() const {
  if (IsNull()) return "nothing";
  if (IsScalar()) return "'" + Excerpt(node_->scalar) + "'";
  if (IsSequence()) return "a list";
  return "a map";
}

bool YamlNode::Has(const std::string& key) const {
  if (!IsMap()) return false;
  for (const std::string& k : node_->keys)
    if (k == key) return true;
  return false;
}

YamlNode YamlNode::operator[](const std::string& key) const {
  if (!IsMap()) Fail("expected a map with the field '" + Excerpt(key) + "', got " + Describe());
  for (size_t i = 0; i < node_->keys.size(); ++i)
    if (node_->keys[i] == key) return YamlNode(tree_, &node_->children[i], Child(key), node_->key_lines[i]);
  throw InputError(file(), line(), Child(key), "missing required field");
}

int YamlNode::KeyLine(const std::string& key) const {
  if (!IsMap()) Fail("expected a map with the field '" + Excerpt(key) + "', got " + Describe());
  for (size_t i = 0; i < node_->keys.size(); ++i)
    if (node_->keys[i] == key) return node_->key_lines[i];
  throw InputError(file(), line(), Child(key), "missing required field");
}

std::vector<std::string> YamlNode::Keys() const {
  if (!IsMap()) Fail("expected a map, got " + Describe());
  return node_->keys;
}

std::optional<YamlNode> YamlNode::Optional(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  return (*this)[key];
}

void YamlNode::CheckKeys(std::initializer_list<const char*> allowed) const {
  if (!IsMap()) Fail("expected a map, got " + Describe());
  for (size_t i = 0; i < node_->keys.size(); ++i) {
    const std::string& key = node_->keys[i];
    bool ok = false;
    for (const char* a : allowed) ok = ok || key == a;
    if (!ok)
      throw InputError(file(), node_->key_lines[i], Child(Excerpt(key)),
                       "unknown field (expected one of: " + Join(allowed) + ")");
  }
}

std::vector<YamlNode> YamlNode::Sequence() const {
  if (!IsSequence()) Fail("expected a list, got " + Describe());
  std::vector<YamlNode> out;
  out.reserve(node_->children.size());
  for (size_t i = 0; i < node_->children.size(); ++i)
    out.push_back(YamlNode(tree_, &node_->children[i], path_ + "[" + std::to_string(i) + "]", line()));
  return out;
}

std::vector<std::pair<std::string, YamlNode>> YamlNode::Map() const {
  if (!IsMap()) Fail("expected a map, got " + Describe());
  std::vector<std::pair<std::string, YamlNode>> out;
  out.reserve(node_->children.size());
  for (size_t i = 0; i < node_->children.size(); ++i)
    out.emplace_back(node_->keys[i],
                     YamlNode(tree_, &node_->children[i], Child(node_->keys[i]), node_->key_lines[i]));
  return out;
}

std::string YamlNode::String() const {
  if (!IsScalar()) Fail("expected text, got " + Describe());
  return node_->scalar;
}

namespace {

// The checks of a number given as text, shared by YamlNode and NumberRow (one set of rules and
// messages); `fail` throws with the message.
template <typename Fail>
double CheckedDouble(std::string_view text, const Fail& fail) {
  std::string why;
  const auto v = ParseDouble(text, &why);
  if (!v) fail(why + ", got '" + Excerpt(std::string(text)) + "'");
  return *v;
}

template <typename Fail>
long long CheckedLong(std::string_view text, const Fail& fail) {
  std::string why;
  const auto v = ParseInteger(text, &why);
  if (!v) fail(why + ", got '" + Excerpt(std::string(text)) + "'");
  return *v;
}

template <typename Fail>
int CheckedInt(std::string_view text, long lo, long hi, const Fail& fail) {
  const long long v = CheckedLong(text, fail);
  if (v < lo || v > hi)
    fail("expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", got " +
         Excerpt(std::string(text)));
  return static_cast<int>(v);
}

template <typename Fail>
double CheckedScaled(std::string_view text, double scale, double max_abs, const char* unit, Sign sign,
                     const Fail& fail) {
  const double raw = CheckedDouble(text, fail);
  const auto shown = [&] { return Excerpt(std::string(text)); };  // only for a message: tables are long
  if (sign == Sign::kPositive && !(raw > 0)) fail("must be greater than zero, got " + shown());
  if (sign == Sign::kNonNegative && raw < 0) fail("must not be negative, got " + shown());
  const double v = raw * scale;
  if (!std::isfinite(v) || std::abs(v) > max_abs)
    fail("out of range: " + shown() + " is beyond the limit of " + Num(max_abs) + " " + unit + " (docs/limits.md)");
  if (sign == Sign::kPositive && !(v > 0)) fail("too small: " + shown() + " is zero once converted to " + unit);
  return v;
}

}  // namespace

double YamlNode::Double() const {
  if (!IsScalar()) Fail("expected a number, got " + Describe());
  return CheckedDouble(node_->scalar, [this](const std::string& m) { Fail(m); });
}

long long YamlNode::Long() const {
  if (!IsScalar()) Fail("expected an integer, got " + Describe());
  return CheckedLong(node_->scalar, [this](const std::string& m) { Fail(m); });
}

long YamlNode::Int() const {
  const long long v = Long();
  if (v < -2147483648LL || v > 2147483647LL)
    Fail("integer out of range (expected -2147483648 to 2147483647), got " + Excerpt(node_->scalar));
  return static_cast<long>(v);
}

int YamlNode::Int(long lo, long hi) const {
  if (!IsScalar()) Fail("expected an integer, got " + Describe());
  return CheckedInt(node_->scalar, lo, hi, [this](const std::string& m) { Fail(m); });
}

bool YamlNode::Bool() const {
  if (!IsScalar()) Fail("expected true or false, got " + Describe());
  const std::string& s = node_->scalar;
  if (s == "true" || s == "yes") return true;
  if (s == "false" || s == "no") return false;
  Fail("expected true or false, got '" + Excerpt(s) + "'");
}

double YamlNode::Positive() const {
  const double v = Double();
  if (!(v > 0)) Fail("must be greater than zero, got " + Excerpt(node_->scalar));
  return v;
}

double YamlNode::NonNegative() const {
  const double v = Double();
  if (v < 0) Fail("must not be negative, got " + Excerpt(node_->scalar));
  return v;
}

double YamlNode::InRange(double lo, double hi) const {
  const double v = Double();
  if (!(v >= lo && v <= hi)) Fail("expected " + Num(lo) + " to " + Num(hi) + ", got " + Excerpt(node_->scalar));
  return v;
}

double YamlNode::Scaled(double scale, double max_abs, const char* unit, Sign sign) const {
  if (!IsScalar()) Fail("expected a number, got " + Describe());
  return CheckedScaled(node_->scalar, scale, max_abs, unit, sign, [this](const std::string& m) { Fail(m); });
}

void YamlNode::ForEachNumberRow(int columns, const char* layout, const std::function<void(const NumberRow&)>& fn) const {
  NumberRow row;
  row.file_ = &tree_->file;
  row.table_path_ = &path_;
  const auto check = [&](size_t index) {
    row.index_ = index;
    if (row.size() != columns)
      row.Fail("expected " + std::to_string(columns) + " numbers " + layout + ", got " + std::to_string(row.size()));
    fn(row);
  };
  if (IsSequence()) {  // [[a, b, ...], ...]
    for (size_t i = 0; i < node_->children.size(); ++i) {
      const Node& e = node_->children[i];
      row.line_ = e.line;
      row.cells_.clear();
      if (e.kind != Node::Kind::kSequence)
        YamlNode(tree_, &e, path_ + "[" + std::to_string(i) + "]", line()).Fail(std::string("expected ") + layout);
      for (const Node& c : e.children) {
        if (c.kind != Node::Kind::kScalar)
          YamlNode(tree_, &c, path_ + "[" + std::to_string(i) + "]", e.line).Fail("expected a number, got a list or a map");
        row.cells_.push_back(c.scalar);
      }
      check(i);
    }
    return;
  }
  if (!IsScalar()) Fail(std::string("expected a table ") + layout + " (a block of rows, or a list of lists), got " + Describe());
  // A literal block starts on the line after its indicator ('|'), which is the node's line.
  const std::string_view text(node_->scalar);
  size_t index = 0, pos = 0;
  for (int line = node_->line + 1; pos < text.size(); ++line) {
    const size_t eol = std::min(text.find('\n', pos), text.size());
    const std::string_view l = text.substr(pos, eol - pos);
    pos = eol + 1;
    row.line_ = line;
    row.cells_.clear();
    for (size_t i = 0; i < l.size();) {
      while (i < l.size() && (l[i] == ' ' || l[i] == '\t')) ++i;
      const size_t start = i;
      while (i < l.size() && l[i] != ' ' && l[i] != '\t') ++i;
      if (i > start) row.cells_.push_back(l.substr(start, i - start));
    }
    if (!row.cells_.empty()) check(index++);
  }
}

double NumberRow::Double(int column) const {
  return CheckedDouble(cells_.at(column), [&](const std::string& m) { Fail("column " + std::to_string(column + 1) + ": " + m); });
}

int NumberRow::Int(int column, long lo, long hi) const {
  return CheckedInt(cells_.at(column), lo, hi,
                    [&](const std::string& m) { Fail("column " + std::to_string(column + 1) + ": " + m); });
}

double NumberRow::Scaled(int column, double scale, double max_abs, const char* unit, Sign sign) const {
  return CheckedScaled(cells_.at(column), scale, max_abs, unit, sign,
                       [&](const std::string& m) { Fail("column " + std::to_string(column + 1) + ": " + m); });
}

void NumberRow::Fail(const std::string& message) const {
  throw InputError(*file_, line_, *table_path_ + "[" + std::to_string(index_) + "]", message);
}

double YamlNode::Length(const FileUnits& u, Sign sign) const {
  return Scaled(u.length.millimetres, kMaxLengthMm, "mm", sign);
}

double YamlNode::Angle(const FileUnits& u, Sign sign) const {
  return Scaled(u.angle.radians, kMaxAngleRad, "rad", sign);
}

double YamlNode::Quantity(const FileUnits& u, bool angular, Sign sign) const {
  return angular ? Angle(u, sign) : Length(u, sign);
}

double YamlNode::Tolerance(const FileUnits& u, bool angular) const {
  return angular ? Scaled(u.angle.radians, kMaxAngleToleranceRad, "rad", Sign::kNonNegative)
                 : Scaled(u.length.millimetres, kMaxLengthMm, "mm", Sign::kNonNegative);
}

FileUnits ReadUnits(const YamlNode& root) {
  const YamlNode units = root["units"];
  units.CheckKeys({"length", "angle"});
  const YamlNode l = units["length"], a = units["angle"];
  const auto length = ParseLengthUnit(l.String());
  if (!length) l.Fail("unknown length unit '" + Excerpt(l.String()) + "' (expected mm, cm, m, um or in)");
  const auto angle = ParseAngleUnit(a.String());
  if (!angle) a.Fail("unknown angle unit '" + Excerpt(a.String()) + "' (expected deg, rad, mrad, arcmin or arcsec)");
  return {*length, *angle};
}

}  // namespace avs::io
