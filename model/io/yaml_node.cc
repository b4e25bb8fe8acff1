#include "model/io/yaml_node.h"

#include "model/io/parse_number.h"

#include <cmath>
#include <fstream>
#include <sstream>

namespace avs::io {

YamlNode YamlNode::LoadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return LoadString(ss.str(), path);
}

YamlNode YamlNode::LoadString(const std::string& text, const std::string& name) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root || root.IsNull()) throw InputError(name, 1, "", "the file is empty");
    return YamlNode(root, name, "", 1);
  } catch (const YAML::ParserException& e) {
    throw InputError(name, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
}

std::string YamlNode::Child(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void YamlNode::Fail(const std::string& message) const { throw InputError(file_, line(), path_, message); }

std::string YamlNode::Describe() const {
  if (!node_ || node_.IsNull()) return "nothing";
  if (node_.IsScalar()) return "'" + node_.Scalar() + "'";
  if (node_.IsSequence()) return "a list";
  return "a map";
}

bool YamlNode::Has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined();
}

YamlNode YamlNode::operator[](const std::string& key) const {
  if (!node_.IsMap()) Fail("expected a map with the field '" + key + "', got " + Describe());
  const YAML::Node child = node_[key];
  if (!child.IsDefined()) throw InputError(file_, line(), Child(key), "missing required field");
  return YamlNode(child, file_, Child(key), line());
}

std::optional<YamlNode> YamlNode::Optional(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  return (*this)[key];
}

void YamlNode::CheckKeys(std::initializer_list<const char*> allowed) const {
  if (!node_.IsMap()) Fail("expected a map, got " + Describe());
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    bool ok = false;
    for (const char* a : allowed) ok = ok || key == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      throw InputError(file_, kv.first.Mark().line + 1, Child(key),
                       "unknown field (expected one of: " + list + ")");
    }
  }
}

std::vector<YamlNode> YamlNode::Sequence() const {
  if (!node_.IsSequence()) Fail("expected a list, got " + Describe());
  std::vector<YamlNode> out;
  int i = 0;
  for (const auto& n : node_) out.push_back(YamlNode(n, file_, path_ + "[" + std::to_string(i++) + "]", line()));
  return out;
}

std::vector<std::pair<std::string, YamlNode>> YamlNode::Map() const {
  if (!node_.IsMap()) Fail("expected a map, got " + Describe());
  std::vector<std::pair<std::string, YamlNode>> out;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    out.emplace_back(key, YamlNode(kv.second, file_, Child(key), kv.first.Mark().line + 1));
  }
  return out;
}

std::string YamlNode::String() const {
  if (!node_.IsScalar()) Fail("expected text, got " + Describe());
  return node_.Scalar();
}

double YamlNode::Double() const {
  if (!node_.IsScalar()) Fail("expected a number, got " + Describe());
  const auto v = ParseDouble(node_.Scalar());
  if (!v) Fail("expected a number, got '" + node_.Scalar() + "'");
  return *v;
}

long YamlNode::Int() const {
  if (!node_.IsScalar()) Fail("expected an integer, got " + Describe());
  const auto v = ParseInteger(node_.Scalar());
  if (!v) Fail("expected an integer, got '" + node_.Scalar() + "'");
  return *v;
}

bool YamlNode::Bool() const {
  if (!node_.IsScalar()) Fail("expected true or false, got " + Describe());
  const std::string& s = node_.Scalar();
  if (s == "true" || s == "yes") return true;
  if (s == "false" || s == "no") return false;
  Fail("expected true or false, got '" + s + "'");
}

double YamlNode::Positive() const {
  const double v = Double();
  if (!(v > 0)) Fail("must be greater than zero, got " + node_.Scalar());
  return v;
}

double YamlNode::NonNegative() const {
  const double v = Double();
  if (v < 0) Fail("must not be negative, got " + node_.Scalar());
  return v;
}

FileUnits ReadUnits(const YamlNode& root) {
  const YamlNode units = root["units"];
  units.CheckKeys({"length", "angle"});
  const YamlNode l = units["length"], a = units["angle"];
  const auto length = ParseLengthUnit(l.String());
  if (!length) l.Fail("unknown length unit '" + l.String() + "' (expected mm, cm, m, um or in)");
  const auto angle = ParseAngleUnit(a.String());
  if (!angle) a.Fail("unknown angle unit '" + a.String() + "' (expected deg, rad, mrad, arcmin or arcsec)");
  return {*length, *angle};
}

}  // namespace avs::io
