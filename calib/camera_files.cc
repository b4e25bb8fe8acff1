#include "calib/camera_files.h"

#include <expat.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <opencv2/core.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "calib/lens.h"
#include "model/io/head_file.h"
#include "model/io/input_error.h"
#include "model/io/input_file.h"
#include "model/io/parse_number.h"
#include "model/io/yaml_node.h"

namespace avs::calib {
namespace {

constexpr double kMetre = 1000.0;  // mm: Kalibr's T_cn_cnm1 is in metres

std::string Num(double v) { return io::ExactNumber(v); }

std::string FileStart(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io::IoError(path + ": cannot read the camera file");
  std::string s(256, '\0');
  in.read(&s[0], static_cast<std::streamsize>(s.size()));
  s.resize(static_cast<size_t>(in.gcount()));
  return s;
}

bool IsOpenCvYaml(const std::string& head) { return head.rfind("%YAML:1.0", 0) == 0 || head.rfind("%YAML 1.0", 0) == 0; }
bool IsOpenCvXml(const std::string& head) {
  return head.rfind("<?xml", 0) == 0 || head.find("<opencv_storage>") != std::string::npos;
}

// The distortion vector of any of these files as avs's 5 (k1 k2 p1 p2 k3). 4 and 5 are the
// plumb-bob / radtan models; 8, 12, 14 are OpenCV's rational, thin-prism and tilted models, which
// avs takes only when their extra terms are zero.
void SetDistortion(const std::vector<double>& d, CameraIntrinsics* k, const std::function<void(const std::string&)>& fail) {
  if (d.size() != 4 && d.size() != 5 && d.size() != 8 && d.size() != 12 && d.size() != 14)
    fail("expected 4 or 5 distortion coefficients (k1 k2 p1 p2 [k3]), got " + std::to_string(d.size()));
  for (size_t i = 5; i < d.size(); ++i)
    if (d[i] != 0)
      fail("coefficient " + std::to_string(i + 1) + " = " + Num(d[i]) +
           ": OpenCV's rational / thin-prism / tilted model (k4 and beyond) is not supported; avs's model is "
           "plumb_bob (k1 k2 p1 p2 k3)");
  k->k1 = d[0], k->k2 = d[1], k->p1 = d[2], k->p2 = d[3], k->k3 = d.size() > 4 ? d[4] : 0.0;
}

void SetCameraMatrix(const double* m, CameraIntrinsics* k, const std::function<void(const std::string&)>& fail) {
  if (m[1] != 0) fail("skew K[0][1] = " + Num(m[1]) + ": avs's pinhole has no skew (expected 0)");
  if (m[3] != 0 || m[6] != 0 || m[7] != 0 || m[8] != 1)
    fail("expected a camera matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  k->fx = m[0], k->cx = m[2], k->fy = m[4], k->cy = m[5];
}

void Validate(const CameraIntrinsics& k, const std::function<void(const std::string&)>& fail) {
  CameraIntrinsics check = k;
  if (check.width == 0 && check.height == 0) check.width = check.height = 1;  // size not in the file
  const std::string why = ValidateIntrinsics(check);
  if (!why.empty()) fail(why);
}

// ---- OpenCV FileStorage (YAML or XML): read by avs, written by cv::FileStorage ----

// What an OpenCV camera file holds, read from either syntax; FromOpenCv gives it its meaning (one
// place for both). A matrix is rows, cols and its data in row order.
struct CvMatrix {
  int rows = 0, cols = 0;
  std::vector<double> data;
};
struct OpenCvFields {
  std::optional<std::string> distortion_model, camera_name;
  std::string k_name = "camera_matrix", d_name = "distortion_coefficients";  // or cameraMatrix, distCoeffs
  std::optional<CvMatrix> k, d, r, t;
  std::optional<int> width, height;
};

// A camera file's matrices are small: OpenCV allocates rows x cols before it reads a matrix, and
// `cols: 1000000000` in a 1 KB file asked it for 85 GB (found by tests/fuzz/fuzz_camera_file).
constexpr long kMaxMatrixElements = 16;

// `fail(field, what)` throws the InputError (with the field's line where the syntax has lines).
using FieldFail = std::function<void(const std::string& field, const std::string& what)>;

std::vector<CameraFileEntry> FromOpenCv(const std::string& path, const OpenCvFields& f, const FieldFail& fail) {
  auto fail_at = [&](const std::string& field) {
    return [&, field](const std::string& what) {
      fail(field, what);
      throw io::InputError(path, 0, field, what);  // fail always throws; this only keeps the contract local
    };
  };
  CameraFileEntry e;
  if (f.distortion_model && *f.distortion_model != "plumb_bob" && *f.distortion_model != "radtan")
    fail_at("distortion_model")("distortion model '" + io::Excerpt(*f.distortion_model) +
                                "' is not supported: avs's model is plumb_bob (pinhole, k1 k2 p1 p2 k3)");
  if (!f.k) fail_at("camera_matrix")("missing: expected a 3×3 opencv-matrix camera_matrix");
  if (!f.d) fail_at("distortion_coefficients")("missing: expected the distortion coefficients k1 k2 p1 p2 k3");
  if (f.k->rows != 3 || f.k->cols != 3) fail_at(f.k_name)("expected a 3×3 matrix");
  SetCameraMatrix(f.k->data.data(), &e.intrinsics, fail_at(f.k_name));
  SetDistortion(f.d->data, &e.intrinsics, fail_at(f.d_name));
  if (f.width) e.intrinsics.width = *f.width;
  if (f.height) e.intrinsics.height = *f.height;
  Validate(e.intrinsics, fail_at(f.k_name));
  e.name = f.camera_name.value_or("");
  if (f.r || f.t) {
    if (!f.r || f.r->rows != 3 || f.r->cols != 3) fail_at("R")("expected a 3×3 rotation (this camera from the previous one)");
    if (!f.t || f.t->data.size() != 3) fail_at("T")("expected a 3-vector, mm (this camera from the previous one)");
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) x.linear()(i, j) = f.r->data[3 * i + j];
      x.translation()[i] = f.t->data[i];
    }
    e.this_from_previous = x;
  }
  return {e};
}

// A matrix as ROS camera_info writes it ({rows, cols, data}) or as OpenCV's YAML does
// (`!!opencv-matrix` {rows, cols, dt, data}; dt d or f, the only element types of a calibration),
// at most kMaxMatrixElements, data of exactly rows × cols numbers.
CvMatrix ReadMatrix(const io::YamlNode& n, bool opencv) {
  if (opencv) {
    n.CheckKeys({"rows", "cols", "dt", "data"});
    const std::string dt = n["dt"].String();
    if (dt != "d" && dt != "f") n["dt"].Fail("expected dt: d (double) or f (float), got '" + io::Excerpt(dt) + "'");
  } else {
    n.CheckKeys({"rows", "cols", "data"});
  }
  const long rows = n["rows"].Int(), cols = n["cols"].Int();
  if (rows < 1 || cols < 1 || rows * cols > kMaxMatrixElements)
    n.Fail("expected a matrix of at most " + std::to_string(kMaxMatrixElements) + " elements (rows and cols from 1)");
  CvMatrix m;
  m.rows = static_cast<int>(rows), m.cols = static_cast<int>(cols);
  for (const io::YamlNode& v : n["data"].Sequence()) m.data.push_back(v.Double());
  if (static_cast<long>(m.data.size()) != rows * cols)
    n["data"].Fail("expected rows × cols = " + std::to_string(rows * cols) + " numbers, got " + std::to_string(m.data.size()));
  return m;
}

// OpenCV's YAML is read by avs's own YAML reader (model/io/yaml_node.h: duplicate keys, UTF-8,
// strict numbers, file:line:field errors), never by cv::FileStorage: OpenCV 4.6's YAML parser
// crashes (SEGV inside cv::FileStorage::open) on some malformed files (tests/fuzz/fuzz_camera_file,
// the seeds under tests/fuzz/seeds/camera_files/crash-*). Its header `%YAML:1.0` is OpenCV's own
// spelling, not a YAML directive: the first line is blanked (line numbers stay). Keys avs does not
// read are left alone, since calibration programs write many (per-view errors, board sizes, ...).
std::vector<CameraFileEntry> LoadOpenCvYaml(const std::string& path) {
  std::string text = io::ReadInputFile(path);
  text.erase(0, std::min(text.find('\n'), text.size()));
  const io::YamlNode root = io::YamlNode::LoadString(text, path);
  if (!root.IsMap())
    root.Fail("expected an OpenCV FileStorage map (camera_matrix, distortion_coefficients, ...) after %YAML:1.0");
  OpenCvFields f;
  if (auto m = root.Optional("distortion_model")) f.distortion_model = m->String();
  if (auto m = root.Optional("camera_name")) f.camera_name = m->String();
  auto matrix = [&](std::initializer_list<const char*> names, std::string* found) -> std::optional<CvMatrix> {
    for (const char* n : names)
      if (root.Has(n)) {
        if (found) *found = n;
        return ReadMatrix(root[n], true);
      }
    return std::nullopt;
  };
  f.k = matrix({"camera_matrix", "cameraMatrix"}, &f.k_name);
  f.d = matrix({"distortion_coefficients", "distCoeffs"}, &f.d_name);
  f.r = matrix({"R"}, nullptr);
  f.t = matrix({"T"}, nullptr);
  if (auto w = root.Optional("image_width")) f.width = w->Int(1, 100000);
  if (auto h = root.Optional("image_height")) f.height = h->Int(1, 100000);
  return FromOpenCv(path, f, [&](const std::string& field, const std::string& what) {
    if (root.Has(field)) root[field].Fail(what);
    throw io::InputError(path, root.line(), field, what);
  });
}

// ---- OpenCV XML, read with expat ----
//
// OpenCV's XML is read with expat into a small element tree and given its meaning by the same
// FromOpenCv as the YAML, never by cv::FileStorage: OpenCV 4.6's XML parser crashes (SEGV in
// cv::FileStorage::open) on some malformed files (tests/fuzz/fuzz_camera_file, CI of 2026-12-24).
// Expat checks well-formedness and UTF-8 and gives every element its line. A camera file is a
// flat <opencv_storage> of scalars and opencv-matrix elements, so anything deeper than
// kMaxXmlDepth or larger than kMaxXmlElements is refused, and so is a DOCTYPE (no entity
// expansion, no external files).
constexpr int kMaxXmlDepth = 8;
constexpr int kMaxXmlElements = 4096;

struct XmlElement {
  std::string name;
  int line = 0;
  std::vector<std::pair<std::string, std::string>> attributes;
  std::string text;  // character data directly inside (not in children)
  std::vector<XmlElement> children;
};

class XmlTreeBuilder {
 public:
  XmlTreeBuilder(const std::string& path) : path_(path), parser_(XML_ParserCreate(nullptr)) {
    if (!parser_) throw std::bad_alloc();
    XML_SetUserData(parser_, this);
    XML_SetElementHandler(parser_, &XmlTreeBuilder::Start, &XmlTreeBuilder::End);
    XML_SetCharacterDataHandler(parser_, &XmlTreeBuilder::Text);
    XML_SetStartDoctypeDeclHandler(parser_, &XmlTreeBuilder::Doctype);
  }
  ~XmlTreeBuilder() { XML_ParserFree(parser_); }
  XmlTreeBuilder(const XmlTreeBuilder&) = delete;
  XmlTreeBuilder& operator=(const XmlTreeBuilder&) = delete;

  XmlElement Parse(const std::string& text) {
    if (text.size() > static_cast<size_t>(std::numeric_limits<int>::max())) throw io::InputError(path_, 0, "", "too large");
    if (XML_Parse(parser_, text.data(), static_cast<int>(text.size()), 1) == XML_STATUS_ERROR) {
      const int line = static_cast<int>(XML_GetCurrentLineNumber(parser_));
      if (!refusal_.empty()) throw io::InputError(path_, refusal_line_, "", refusal_);
      throw io::InputError(path_, line, "", std::string("not well-formed XML: ") + XML_ErrorString(XML_GetErrorCode(parser_)));
    }
    if (!has_root_) throw io::InputError(path_, 1, "", "no XML element");
    return std::move(root_);
  }

 private:
  void Refuse(const std::string& why) {
    if (refusal_.empty()) refusal_ = why, refusal_line_ = static_cast<int>(XML_GetCurrentLineNumber(parser_));
    XML_StopParser(parser_, XML_FALSE);
  }
  static void Start(void* self_ptr, const XML_Char* name, const XML_Char** attributes) {
    auto* self = static_cast<XmlTreeBuilder*>(self_ptr);
    if (!self->refusal_.empty()) return;
    if (static_cast<int>(self->open_.size()) >= kMaxXmlDepth)
      return self->Refuse("XML nested deeper than " + std::to_string(kMaxXmlDepth) + " elements: not a camera file");
    if (++self->elements_ > kMaxXmlElements)
      return self->Refuse("more than " + std::to_string(kMaxXmlElements) + " XML elements: not a camera file");
    XmlElement* e = nullptr;
    if (self->open_.empty()) {
      e = &self->root_, self->has_root_ = true;
    } else {
      // A parent's children grow only while the parent is the innermost open element, so the
      // pointers on the stack stay valid.
      self->open_.back()->children.emplace_back();
      e = &self->open_.back()->children.back();
    }
    e->name = name;
    e->line = static_cast<int>(XML_GetCurrentLineNumber(self->parser_));
    for (const XML_Char** a = attributes; a[0] && a[1]; a += 2) e->attributes.emplace_back(a[0], a[1]);
    self->open_.push_back(e);
  }
  static void End(void* self_ptr, const XML_Char*) {
    auto* self = static_cast<XmlTreeBuilder*>(self_ptr);
    if (!self->open_.empty()) self->open_.pop_back();
  }
  static void Text(void* self_ptr, const XML_Char* s, int n) {
    auto* self = static_cast<XmlTreeBuilder*>(self_ptr);
    if (!self->open_.empty() && self->refusal_.empty()) self->open_.back()->text.append(s, static_cast<size_t>(n));
  }
  static void Doctype(void* self_ptr, const XML_Char*, const XML_Char*, const XML_Char*, int) {
    static_cast<XmlTreeBuilder*>(self_ptr)->Refuse("a DOCTYPE is not allowed in a camera file (OpenCV writes none)");
  }

  std::string path_;
  XML_Parser parser_;
  XmlElement root_;
  bool has_root_ = false;
  std::vector<XmlElement*> open_;
  int elements_ = 0;
  std::string refusal_;
  int refusal_line_ = 0;
};

std::string_view Trimmed(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

// The meaning of the elements, with the file and line of each for the errors.
class OpenCvXmlReader {
 public:
  explicit OpenCvXmlReader(const std::string& path) : path_(path) {}

  [[noreturn]] void Fail(const XmlElement& e, const std::string& field, const std::string& what) const {
    throw io::InputError(path_, e.line, field, what);
  }
  // Text of an element that holds no elements, trimmed.
  std::string_view Scalar(const XmlElement& e, const std::string& field) const {
    if (!e.children.empty()) Fail(e.children[0], field, "expected a value, got an element <" + io::Excerpt(e.children[0].name) + ">");
    return Trimmed(e.text);
  }
  std::string String(const XmlElement& e, const std::string& field) const {
    std::string_view s = Scalar(e, field);
    if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);  // OpenCV quotes some strings
    return std::string(s);
  }
  long long Integer(const XmlElement& e, const std::string& field, long long lo, long long hi) const {
    const std::string_view s = Scalar(e, field);
    std::string why;
    const std::optional<long long> v = io::ParseInteger(s, &why);
    if (!v) Fail(e, field, "expected an integer, got '" + io::Excerpt(std::string(s)) + "'");
    if (*v < lo || *v > hi) Fail(e, field, "expected an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", got " + std::to_string(*v));
    return *v;
  }
  // Every element name once: a duplicate is an error naming both lines (the YAML rule, issue 16).
  std::map<std::string, const XmlElement*> Children(const XmlElement& e, const std::string& field) const {
    std::map<std::string, const XmlElement*> out;
    for (const XmlElement& c : e.children) {
      const auto [it, fresh] = out.emplace(c.name, &c);
      if (!fresh)
        Fail(c, field.empty() ? c.name : field + "." + c.name,
             "given twice, at lines " + std::to_string(it->second->line) + " and " + std::to_string(c.line));
    }
    if (!Trimmed(e.text).empty()) Fail(e, field, "unexpected text '" + io::Excerpt(std::string(Trimmed(e.text))) + "' between elements");
    return out;
  }
  // <name type_id="opencv-matrix"><rows/><cols/><dt/><data/></name>, as FileStorage writes it.
  CvMatrix Matrix(const XmlElement& e) const {
    const std::string& field = e.name;
    bool typed = false;
    for (const auto& [k, v] : e.attributes) typed |= k == "type_id" && v == "opencv-matrix";
    if (!typed) Fail(e, field, "expected an opencv-matrix (type_id=\"opencv-matrix\" with rows, cols, dt, data)");
    const auto parts = Children(e, field);
    for (const auto& [k, c] : parts)
      if (k != "rows" && k != "cols" && k != "dt" && k != "data")
        Fail(*c, field + "." + k, "unknown element: an opencv-matrix holds rows, cols, dt and data");
    for (const char* k : {"rows", "cols", "dt", "data"})
      if (!parts.count(k)) Fail(e, field + "." + k, "missing: an opencv-matrix holds rows, cols, dt and data");
    const std::string dt = String(*parts.at("dt"), field + ".dt");
    if (dt != "d" && dt != "f") Fail(*parts.at("dt"), field + ".dt", "expected d (double) or f (float), got '" + io::Excerpt(dt) + "'");
    CvMatrix m;
    m.rows = static_cast<int>(Integer(*parts.at("rows"), field + ".rows", 1, kMaxMatrixElements));
    m.cols = static_cast<int>(Integer(*parts.at("cols"), field + ".cols", 1, kMaxMatrixElements));
    if (m.rows * m.cols > kMaxMatrixElements)
      Fail(e, field, "expected a matrix of at most " + std::to_string(kMaxMatrixElements) + " elements");
    const XmlElement& data = *parts.at("data");
    std::string_view rest = Scalar(data, field + ".data");
    while (!(rest = Trimmed(rest)).empty()) {
      size_t end = 0;
      while (end < rest.size() && rest[end] != ' ' && rest[end] != '\t' && rest[end] != '\n' && rest[end] != '\r') ++end;
      const std::string_view word = rest.substr(0, end);
      const std::optional<double> v = io::ParseDouble(word);
      if (!v) Fail(data, field + ".data", "expected a number, got '" + io::Excerpt(std::string(word)) + "'");
      if (m.data.size() == static_cast<size_t>(kMaxMatrixElements)) Fail(data, field + ".data", "more numbers than rows × cols");
      m.data.push_back(*v);
      rest.remove_prefix(end);
    }
    if (static_cast<int>(m.data.size()) != m.rows * m.cols)
      Fail(data, field + ".data", "expected rows × cols = " + std::to_string(m.rows * m.cols) + " numbers, got " + std::to_string(m.data.size()));
    return m;
  }

 private:
  std::string path_;
};

std::vector<CameraFileEntry> LoadOpenCvXml(const std::string& path) {
  const XmlElement root = XmlTreeBuilder(path).Parse(io::ReadInputFile(path));
  const OpenCvXmlReader read(path);
  if (root.name != "opencv_storage")
    read.Fail(root, "", "expected <opencv_storage> (OpenCV FileStorage XML), got <" + io::Excerpt(root.name) + ">");
  // Elements avs does not read are left alone, as in the YAML (calibration programs write many).
  const auto top = read.Children(root, "");
  const auto find = [&](const char* name) -> const XmlElement* {
    const auto it = top.find(name);
    return it == top.end() ? nullptr : it->second;
  };
  OpenCvFields f;
  if (const XmlElement* e = find("distortion_model")) f.distortion_model = read.String(*e, "distortion_model");
  if (const XmlElement* e = find("camera_name")) f.camera_name = read.String(*e, "camera_name");
  const auto matrix = [&](std::initializer_list<const char*> names, std::string* found) -> std::optional<CvMatrix> {
    for (const char* n : names)
      if (const XmlElement* e = find(n)) {
        if (found) *found = n;
        return read.Matrix(*e);
      }
    return std::nullopt;
  };
  f.k = matrix({"camera_matrix", "cameraMatrix"}, &f.k_name);
  f.d = matrix({"distortion_coefficients", "distCoeffs"}, &f.d_name);
  f.r = matrix({"R"}, nullptr);
  f.t = matrix({"T"}, nullptr);
  if (const XmlElement* e = find("image_width")) f.width = static_cast<int>(read.Integer(*e, "image_width", 1, 100000));
  if (const XmlElement* e = find("image_height")) f.height = static_cast<int>(read.Integer(*e, "image_height", 1, 100000));
  return FromOpenCv(path, f, [&](const std::string& field, const std::string& what) {
    const XmlElement* e = find(field.c_str());
    read.Fail(e ? *e : root, field, what);
  });
}

std::string FormatOpenCv(const CameraFileEntry& e, bool xml) {
  cv::FileStorage fs(xml ? ".xml" : ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  const CameraIntrinsics& k = e.intrinsics;
  fs.writeComment("avs: OpenCV pinhole + plumb_bob (k1 k2 p1 p2 k3), px; pixel centres at integer coordinates");
  if (!e.name.empty()) fs << "camera_name" << e.name;
  fs << "image_width" << k.width << "image_height" << k.height;
  const cv::Mat km = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat dm = (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
  fs << "camera_matrix" << km << "distortion_coefficients" << dm;
  if (e.this_from_previous) {
    fs.writeComment("x_this = R x_previous + T, T in mm: this camera from the previous one (cv::stereoCalibrate's R, T)");
    cv::Mat r(3, 3, CV_64F), t(3, 1, CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r.at<double>(i, j) = e.this_from_previous->linear()(i, j);
      t.at<double>(i) = e.this_from_previous->translation()[i];
    }
    fs << "R" << r << "T" << t;
  }
  return fs.releaseAndGetString();
}

// ---- ROS camera_info (camera_calibration_parsers) ----

std::vector<double> Matrix(const io::YamlNode& n, int rows, int cols) {
  const CvMatrix m = ReadMatrix(n, false);
  if (m.rows != rows || m.cols != cols) n.Fail("expected rows: " + std::to_string(rows) + ", cols: " + std::to_string(cols));
  return m.data;
}

std::vector<CameraFileEntry> LoadRos(const io::YamlNode& root) {
  root.CheckKeys({"image_width", "image_height", "camera_name", "camera_matrix", "distortion_model",
                  "distortion_coefficients", "rectification_matrix", "projection_matrix"});
  CameraFileEntry e;
  const std::string model = root["distortion_model"].String();
  if (model != "plumb_bob" && model != "rational_polynomial")
    root["distortion_model"].Fail("distortion model '" + model +
                                  "' is not supported: avs's model is plumb_bob (pinhole, k1 k2 p1 p2 k3)");
  const io::YamlNode km = root["camera_matrix"];
  SetCameraMatrix(Matrix(km, 3, 3).data(), &e.intrinsics, [&](const std::string& w) { km.Fail(w); });
  const io::YamlNode dm = root["distortion_coefficients"];
  SetDistortion(ReadMatrix(dm, false).data, &e.intrinsics, [&](const std::string& w) { dm["data"].Fail(w); });
  e.intrinsics.width = root["image_width"].Int(1, 100000);
  e.intrinsics.height = root["image_height"].Int(1, 100000);
  Validate(e.intrinsics, [&](const std::string& w) { km.Fail(w); });
  e.name = root["camera_name"].String();
  if (auto r = root.Optional("rectification_matrix")) Matrix(*r, 3, 3);
  if (auto p = root.Optional("projection_matrix")) Matrix(*p, 3, 4);
  return {e};
}

std::string FormatRos(const CameraFileEntry& e) {
  const CameraIntrinsics& k = e.intrinsics;
  std::ostringstream s;
  s << "# ROS camera_info (camera_calibration_parsers), written by avs. Unrectified: R = I, P = [K | 0];\n"
       "# the cameras' poses go to ROS as TF, from the calibrated URDF (avs export urdf).\n";
  s << "image_width: " << k.width << "\nimage_height: " << k.height << "\ncamera_name: " << io::YamlQuote(e.name) << "\n";
  s << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [" << Num(k.fx) << ", 0, " << Num(k.cx) << ", 0, " << Num(k.fy)
    << ", " << Num(k.cy) << ", 0, 0, 1]\n";
  s << "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [" << Num(k.k1) << ", "
    << Num(k.k2) << ", " << Num(k.p1) << ", " << Num(k.p2) << ", " << Num(k.k3) << "]\n";
  s << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n";
  s << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [" << Num(k.fx) << ", 0, " << Num(k.cx) << ", 0, 0, "
    << Num(k.fy) << ", " << Num(k.cy) << ", 0, 0, 0, 1, 0]\n";
  return s.str();
}

// ---- Kalibr camchain ----

std::vector<CameraFileEntry> LoadKalibr(const io::YamlNode& root) {
  std::vector<CameraFileEntry> out;
  const std::regex cam("cam([0-9]+)");
  for (const auto& [name, n] : root.Map()) {
    if (!std::regex_match(name, cam) || name != "cam" + std::to_string(out.size()))
      n.Fail("expected cam" + std::to_string(out.size()) + " (a Kalibr camchain's cameras are cam0, cam1, ... in order)");
    n.CheckKeys({"camera_model", "intrinsics", "distortion_model", "distortion_coeffs", "resolution", "T_cn_cnm1",
                 "rostopic", "cam_overlaps", "T_cam_imu", "timeshift_cam_imu"});
    CameraFileEntry e;
    e.name = name;
    const std::string model = n["camera_model"].String();
    if (model != "pinhole")
      n["camera_model"].Fail("camera model '" + model + "'" +
                             (model == "ds" ? " (double sphere)" : model == "omni" ? " (omnidirectional)" :
                              model == "eucm" ? " (extended unified)" : "") +
                             " is not supported: avs's model is pinhole with radtan distortion");
    const std::string dist = n["distortion_model"].String();
    if (dist != "radtan" && dist != "none")
      n["distortion_model"].Fail("distortion model '" + dist + "'" + (dist == "equidistant" ? " (fisheye)" : "") +
                                 " is not supported: avs's model is radtan (k1 k2 p1 p2)");
    std::vector<double> in, d;
    for (const io::YamlNode& v : n["intrinsics"].Sequence()) in.push_back(v.Double());
    if (in.size() != 4) n["intrinsics"].Fail("expected [fu, fv, pu, pv]");
    e.intrinsics.fx = in[0], e.intrinsics.fy = in[1], e.intrinsics.cx = in[2], e.intrinsics.cy = in[3];
    for (const io::YamlNode& v : n["distortion_coeffs"].Sequence()) d.push_back(v.Double());
    if (dist == "none" && !d.empty()) n["distortion_coeffs"].Fail("expected [] for distortion_model none");
    if (dist == "radtan") {
      if (d.size() != 4) n["distortion_coeffs"].Fail("expected radtan's [k1, k2, r1, r2]");
      SetDistortion(d, &e.intrinsics, [&node = n](const std::string& w) { node["distortion_coeffs"].Fail(w); });
    }
    const std::vector<io::YamlNode> res = n["resolution"].Sequence();
    if (res.size() != 2) n["resolution"].Fail("expected [width, height] in px");
    e.intrinsics.width = res[0].Int(1, 100000);
    e.intrinsics.height = res[1].Int(1, 100000);
    Validate(e.intrinsics, [&node = n](const std::string& w) { node["intrinsics"].Fail(w); });
    if (auto t = n.Optional("T_cn_cnm1")) {
      const std::vector<io::YamlNode> rows = t->Sequence();
      if (rows.size() != 4) t->Fail("expected a 4×4 matrix (rows)");
      Eigen::Matrix4d m;
      for (int i = 0; i < 4; ++i) {
        const std::vector<io::YamlNode> row = rows[i].Sequence();
        if (row.size() != 4) rows[i].Fail("expected 4 numbers");
        for (int j = 0; j < 4; ++j) m(i, j) = row[j].Double();
      }
      const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
      if (!(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || r.determinant() < 0 ||
          m.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
        t->Fail("expected a rigid transform [[R, t], [0, 0, 0, 1]] (R a rotation, t in m)");
      Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
      x.linear() = r;
      x.translation() = kMetre * m.topRightCorner<3, 1>();
      e.this_from_previous = x;
    } else if (!out.empty()) {
      n.Fail("missing T_cn_cnm1 (this camera from the previous one): every camera after cam0 has one");
    }
    out.push_back(e);
  }
  if (out.empty()) root.Fail("expected cam0, cam1, ...");
  return out;
}

std::string FormatKalibr(const std::vector<CameraFileEntry>& cameras) {
  std::ostringstream s;
  s << "# Kalibr camchain, written by avs: pinhole-radtan, px; T_cn_cnm1 in m (this camera from the previous)\n";
  for (size_t i = 0; i < cameras.size(); ++i) {
    const CameraIntrinsics& k = cameras[i].intrinsics;
    if (k.k3 != 0)
      throw std::invalid_argument("camera '" + cameras[i].name + "': k3 = " + Num(k.k3) +
                                  ", which Kalibr's radtan (k1 k2 r1 r2) cannot carry; write OpenCV or ROS files instead");
    s << "cam" << i << ":\n  camera_model: pinhole\n  intrinsics: [" << Num(k.fx) << ", " << Num(k.fy) << ", "
      << Num(k.cx) << ", " << Num(k.cy) << "]\n  distortion_model: radtan\n  distortion_coeffs: [" << Num(k.k1) << ", "
      << Num(k.k2) << ", " << Num(k.p1) << ", " << Num(k.p2) << "]\n  resolution: [" << k.width << ", " << k.height << "]\n";
    if (!cameras[i].name.empty()) s << "  rostopic: " << io::YamlQuote("/" + cameras[i].name + "/image_raw") << "\n";
    if (i > 0) {
      if (!cameras[i].this_from_previous)
        throw std::invalid_argument("camera '" + cameras[i].name + "': a Kalibr camchain needs its pose from the previous camera");
      const Eigen::Isometry3d& x = *cameras[i].this_from_previous;
      s << "  T_cn_cnm1:\n";
      for (int r = 0; r < 4; ++r) {
        s << "  - [";
        for (int c = 0; c < 4; ++c) {
          const double v = r < 3 ? (c < 3 ? x.linear()(r, c) : x.translation()[r] / kMetre) : (c < 3 ? 0.0 : 1.0);
          s << (c ? ", " : "") << Num(v);
        }
        s << "]\n";
      }
    }
  }
  return s.str();
}

}  // namespace

std::optional<CameraFileFormat> ParseCameraFileFormat(const std::string& name) {
  if (name == "opencv") return CameraFileFormat::kOpenCv;
  if (name == "opencv-xml") return CameraFileFormat::kOpenCvXml;
  if (name == "ros") return CameraFileFormat::kRosCameraInfo;
  if (name == "kalibr") return CameraFileFormat::kKalibr;
  return std::nullopt;
}

const char* CameraFileFormatName(CameraFileFormat f) {
  switch (f) {
    case CameraFileFormat::kOpenCv: return "opencv";
    case CameraFileFormat::kOpenCvXml: return "opencv-xml";
    case CameraFileFormat::kRosCameraInfo: return "ros";
    case CameraFileFormat::kKalibr: return "kalibr";
  }
  return "?";
}

std::vector<CameraFileEntry> LoadCameraFile(const std::string& path) {
  const std::string start = FileStart(path);
  if (IsOpenCvYaml(start)) return LoadOpenCvYaml(path);
  if (IsOpenCvXml(start)) return LoadOpenCvXml(path);
  const io::YamlNode root = io::YamlNode::LoadFile(path);
  if (!root.IsMap())
    root.Fail("not a camera file avs reads: expected OpenCV FileStorage (%YAML:1.0 or XML), ROS camera_info or a Kalibr camchain");
  if (root.Has("camera_matrix")) return LoadRos(root);
  if (root.Has("cam0")) return LoadKalibr(root);
  root.Fail("not a camera file avs reads: expected OpenCV FileStorage (camera_matrix, distortion_coefficients under "
            "%YAML:1.0), ROS camera_info (camera_matrix.data, distortion_model) or a Kalibr camchain (cam0, cam1, ...)");
}

CameraFileEntry LoadCameraFileEntry(const std::string& path, const std::string& camera) {
  const std::vector<CameraFileEntry> all = LoadCameraFile(path);
  if (camera.empty()) {
    if (all.size() != 1)
      throw io::InputError(path, 0, "", "holds " + std::to_string(all.size()) + " cameras: expected `camera: cam0` (or cam1, ...) to say which");
    return all[0];
  }
  std::string names;
  for (const CameraFileEntry& e : all) {
    if (e.name == camera) return e;
    names += (names.empty() ? "" : ", ") + e.name;
  }
  throw io::InputError(path, 0, camera, "no such camera in the file (it has: " + names + ")");
}

std::string FormatCameraFile(CameraFileFormat format, const std::vector<CameraFileEntry>& cameras) {
  if (cameras.empty()) throw std::invalid_argument("no camera to write");
  if (format == CameraFileFormat::kKalibr) return FormatKalibr(cameras);
  if (cameras.size() != 1)
    throw std::invalid_argument(std::string(CameraFileFormatName(format)) + " files hold one camera each");
  if (format == CameraFileFormat::kRosCameraInfo) return FormatRos(cameras[0]);
  return FormatOpenCv(cameras[0], format == CameraFileFormat::kOpenCvXml);
}

CameraIntrinsics ReadIntrinsicsFile(const io::YamlNode& map, const std::string& path, int width, int height) {
  map.CheckKeys({"file", "camera"});
  const std::string camera = map.Has("camera") ? map["camera"].String() : std::string();
  CameraFileEntry e;
  try {
    e = LoadCameraFileEntry(path, camera);
  } catch (const io::IoError& err) {
    map["file"].Fail(err.what());
  }
  CameraIntrinsics& k = e.intrinsics;
  if ((k.width || k.height) && (k.width != width || k.height != height))
    map["file"].Fail(path + " is for " + std::to_string(k.width) + "×" + std::to_string(k.height) +
                     " px images, the manifest's image_size is " + std::to_string(width) + "×" + std::to_string(height));
  k.width = width;
  k.height = height;
  return k;
}

}  // namespace avs::calib
