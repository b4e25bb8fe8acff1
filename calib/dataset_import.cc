#include "calib/dataset_import.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include "calib/apriltag_adapter.h"
#include "calib/camera_files.h"
#include "model/io/head_file.h"
#include "model/io/input_error.h"
#include "model/io/input_file.h"
#include "model/io/parse_number.h"
#include "model/io/yaml_node.h"
#include "model/units.h"

namespace avs::calib {
namespace {
namespace fs = std::filesystem;

struct Reading {
  std::string key;     // id, or the time as written
  double time = 0;     // time pairing
  Eigen::VectorXd q;   // internal units, head joint order
  int line = 0;
};

struct Log {
  bool by_time = false;
  std::vector<Reading> rows;
};

std::string JointList(const Head& head) {
  std::string s;
  for (const Joint& j : head.joints()) s += (s.empty() ? "" : ", ") + j.name;
  return s;
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(Trim(f));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

Log ReadCsvLog(const std::string& path, const Head& head) {
  const std::string text = io::ReadInputFile(path);
  std::stringstream ss(text);
  std::string line;
  int ln = 0;
  // Header.
  while (std::getline(ss, line)) {
    ++ln;
    if (!Trim(line).empty() && Trim(line)[0] != '#') break;
  }
  const std::vector<std::string> header = SplitCsv(line);
  if (header.empty() || (header[0] != "id" && header[0] != "time"))
    throw io::InputError(path, ln, "header", "expected the first column 'id' (pair by name) or 'time' (by timestamp), got '" +
                                                 (header.empty() ? std::string() : header[0]) + "'");
  Log log;
  log.by_time = header[0] == "time";
  const std::regex col("^(.+?)\\s*\\[\\s*([A-Za-z]+)\\s*\\]$");
  std::vector<int> joint_of(header.size(), -1);
  std::vector<double> scale(header.size(), 1.0);
  std::set<int> seen;
  for (size_t i = 1; i < header.size(); ++i) {
    std::smatch m;
    if (!std::regex_match(header[i], m, col))
      throw io::InputError(path, ln, "header column " + std::to_string(i + 1),
                           "expected joint[unit], e.g. pan[deg] or slide[mm], got '" + header[i] + "'");
    const int j = head.FindJoint(m[1]);
    if (j < 0)
      throw io::InputError(path, ln, "header column " + std::to_string(i + 1),
                           "unknown joint '" + std::string(m[1]) + "' (the head has: " + JointList(head) + ")");
    if (seen.count(j)) throw io::InputError(path, ln, "header", "joint '" + std::string(m[1]) + "' appears twice");
    seen.insert(j);
    joint_of[i] = j;
    const bool angular = head.joints()[j].type == JointType::kRevolute;
    if (angular) {
      const auto u = ParseAngleUnit(m[2]);
      if (!u) throw io::InputError(path, ln, header[i], "expected an angle unit (deg, rad, ...) for revolute joint '" + std::string(m[1]) + "'");
      scale[i] = u->radians;
    } else {
      const auto u = ParseLengthUnit(m[2]);
      if (!u) throw io::InputError(path, ln, header[i], "expected a length unit (mm, m, in, ...) for prismatic joint '" + std::string(m[1]) + "'");
      scale[i] = u->millimetres;
    }
  }
  std::string missing;
  for (int j = 0; j < head.num_joints(); ++j)
    if (!seen.count(j)) missing += (missing.empty() ? "" : ", ") + head.joints()[j].name;
  if (!missing.empty())
    throw io::InputError(path, ln, "header",
                         "missing joint(s) " + missing + ": the log must have a column for every head joint (" +
                             JointList(head) + ")");
  while (std::getline(ss, line)) {
    ++ln;
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    const std::vector<std::string> f = SplitCsv(line);
    if (f.size() != header.size())
      throw io::InputError(path, ln, "", "expected " + std::to_string(header.size()) + " fields, got " + std::to_string(f.size()));
    Reading r;
    r.line = ln;
    r.key = f[0];
    if (r.key.empty()) throw io::InputError(path, ln, header[0], "empty");
    if (log.by_time) {
      const auto t = io::ParseDouble(r.key);
      if (!t) throw io::InputError(path, ln, "time", "expected a number, got '" + r.key + "'");
      r.time = *t;
    }
    r.q.resize(head.num_joints());
    for (size_t i = 1; i < f.size(); ++i) {
      const auto v = io::ParseDouble(f[i]);
      if (!v || !std::isfinite(*v)) throw io::InputError(path, ln, header[i], "expected a number, got '" + f[i] + "'");
      r.q[joint_of[i]] = *v * scale[i];
    }
    log.rows.push_back(r);
  }
  return log;
}

Log ReadYamlLog(const std::string& path, const Head& head) {
  const io::YamlNode root = io::YamlNode::LoadFile(path);
  root.CheckKeys({"units", "frames"});
  const io::FileUnits units = io::ReadUnits(root);
  Log log;
  bool first = true;
  for (const io::YamlNode& fn : root["frames"].Sequence()) {
    fn.CheckKeys({"id", "time", "joints"});
    const bool by_time = fn.Has("time");
    if (by_time == fn.Has("id")) fn.Fail("expected exactly one of id (pair by name) or time (by timestamp)");
    if (!first && by_time != log.by_time) fn.Fail("every reading must have the same kind of key (id or time)");
    log.by_time = by_time;
    first = false;
    Reading r;
    r.line = fn.line();
    if (by_time) {
      r.time = fn["time"].Double();
      r.key = io::ExactNumber(r.time);
    } else {
      r.key = fn["id"].String();
      if (r.key.empty()) fn["id"].Fail("empty id");
    }
    r.q.resize(head.num_joints());
    std::vector<bool> got(head.num_joints(), false);
    const io::YamlNode jn = fn["joints"];
    for (const auto& [name, v] : jn.Map()) {
      const int j = head.FindJoint(name);
      if (j < 0) v.Fail("unknown joint '" + name + "' (the head has: " + JointList(head) + ")");
      r.q[j] = v.Quantity(units, head.joints()[j].type == JointType::kRevolute);
      got[j] = true;
    }
    std::string missing;
    for (int j = 0; j < head.num_joints(); ++j)
      if (!got[j]) missing += (missing.empty() ? "" : ", ") + head.joints()[j].name;
    if (!missing.empty())
      jn.Fail("reading '" + r.key + "': missing joint(s) " + missing + " (every head joint is needed: " + JointList(head) + ")");
    log.rows.push_back(r);
  }
  return log;
}

bool IsImage(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  static const std::set<std::string> kExt = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"};
  return kExt.count(e) > 0;
}

struct ImageFile {
  std::string path;   // as found (images_dir / relative)
  std::string rel;    // relative to images_dir
  int camera = -1;
  std::string key;
};

// Camera and frame key from the tokens of the path (docs in the header).
void Classify(const Head& head, ImageFile* im, std::vector<std::string>* problems) {
  const fs::path rel(im->rel);
  std::vector<std::string> tokens;
  for (const fs::path& part : rel.parent_path()) tokens.push_back(part.string());
  const std::string stem = rel.stem().string();
  std::string cur;
  for (char ch : stem) {
    if (ch == '-' || ch == '_') {
      if (!cur.empty()) tokens.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  if (!cur.empty()) tokens.push_back(cur);
  std::vector<int> cams;
  std::string key;
  for (const std::string& t : tokens) {
    const int c = head.FindCamera(t);
    if (c >= 0) {
      if (std::find(cams.begin(), cams.end(), c) == cams.end()) cams.push_back(c);
    } else {
      key += (key.empty() ? "" : "-") + t;
    }
  }
  if (cams.size() != 1) {
    std::string names;
    for (const Camera& c : head.cameras()) names += (names.empty() ? "" : ", ") + c.name;
    problems->push_back(im->path + ": " + (cams.empty() ? "names no camera" : "names several cameras") +
                        " (expected exactly one of " + names + " in its folder or file name)");
    return;
  }
  if (key.empty()) {
    problems->push_back(im->path + ": no frame key beside the camera name");
    return;
  }
  im->camera = cams[0];
  im->key = key;
}

std::string Relative(const std::string& path, const std::string& manifest) {
  const fs::path base = fs::absolute(fs::path(manifest)).parent_path();
  return fs::absolute(fs::path(path)).lexically_normal().lexically_relative(base.lexically_normal()).generic_string();
}

}  // namespace

DatasetImportResult ImportDataset(const DatasetImportOptions& o) {
  if (o.images_dir.empty() || o.joints_path.empty() || o.head_path.empty() || o.target_path.empty() || o.manifest_path.empty())
    throw std::invalid_argument("dataset import: the images folder, joint log, head, target and manifest path are all needed");
  std::error_code ec;
  if (!fs::is_directory(o.images_dir, ec)) throw io::IoError(o.images_dir + ": not a folder of images");
  const io::HeadFile hf = io::LoadHeadFile(o.head_path);
  const Head& head = hf.head;
  std::string ext = fs::path(o.joints_path).extension().string();
  const Log log = (ext == ".yaml" || ext == ".yml" || ext == ".json") ? ReadYamlLog(o.joints_path, head)
                                                                      : ReadCsvLog(o.joints_path, head);
  if (log.rows.empty()) throw io::InputError(o.joints_path, 0, "", "no joint readings");
  if (log.by_time && !(o.max_time_offset > 0))
    throw std::invalid_argument(o.joints_path + " pairs by time: give the largest image-to-reading offset (--max_time_offset, the log's time unit)");
  DatasetImportResult result;
  std::vector<std::string>& problems = result.problems;

  // Camera files and their sizes.
  std::vector<std::optional<CameraFileEntry>> cam_file(head.num_cameras());
  for (const auto& [name, file] : o.intrinsics_files) {
    const int c = head.FindCamera(name);
    if (c < 0) throw std::invalid_argument("--intrinsics: the head has no camera '" + name + "'");
    const size_t colon = file.find(':');
    const std::string p = colon == std::string::npos ? file : file.substr(0, colon);
    cam_file[c] = LoadCameraFileEntry(p, colon == std::string::npos ? "" : file.substr(colon + 1));
  }

  // Images.
  std::vector<ImageFile> images;
  for (auto it = fs::recursive_directory_iterator(o.images_dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_regular_file(ec) || !IsImage(it->path())) continue;
    ImageFile im;
    im.path = it->path().generic_string();
    im.rel = it->path().lexically_relative(o.images_dir).generic_string();
    images.push_back(im);
  }
  std::sort(images.begin(), images.end(), [](const ImageFile& a, const ImageFile& b) { return a.path < b.path; });
  for (ImageFile& im : images) Classify(head, &im, &problems);

  // Pairing: each image to one reading.
  std::map<std::string, int> row_of_key;
  for (size_t r = 0; r < log.rows.size(); ++r) {
    if (!log.by_time && row_of_key.count(log.rows[r].key))
      throw io::InputError(o.joints_path, log.rows[r].line, "id", "duplicate id '" + log.rows[r].key + "'");
    row_of_key[log.rows[r].key] = static_cast<int>(r);
  }
  std::vector<std::vector<std::vector<const ImageFile*>>> of_row(
      log.rows.size(), std::vector<std::vector<const ImageFile*>>(head.num_cameras()));
  for (const ImageFile& im : images) {
    if (im.camera < 0) continue;
    int row = -1;
    if (!log.by_time) {
      auto it = row_of_key.find(im.key);
      if (it == row_of_key.end()) {
        problems.push_back(im.path + ": no joint reading with id '" + im.key + "'");
        continue;
      }
      row = it->second;
    } else {
      const auto t = io::ParseDouble(im.key);
      if (!t) {
        problems.push_back(im.path + ": frame key '" + im.key + "' is not a timestamp (the log pairs by time)");
        continue;
      }
      std::vector<int> near;
      for (size_t r = 0; r < log.rows.size(); ++r)
        if (std::abs(log.rows[r].time - *t) <= o.max_time_offset) near.push_back(static_cast<int>(r));
      if (near.empty()) {
        problems.push_back(im.path + ": no joint reading within " + io::ExactNumber(o.max_time_offset) + " of time " + im.key);
        continue;
      }
      if (near.size() > 1) {
        std::string keys;
        for (int r : near) keys += (keys.empty() ? "" : ", ") + log.rows[r].key;
        problems.push_back(im.path + ": ambiguous: readings at " + keys + " are all within " +
                           io::ExactNumber(o.max_time_offset) + " of its time " + im.key);
        continue;
      }
      row = near[0];
    }
    of_row[row][im.camera].push_back(&im);
  }

  // Frames: one image of every camera, each of its camera's size.
  std::vector<std::array<int, 2>> size(head.num_cameras(), {0, 0});
  for (int c = 0; c < head.num_cameras(); ++c)
    if (cam_file[c] && cam_file[c]->intrinsics.width > 0)
      size[c] = {cam_file[c]->intrinsics.width, cam_file[c]->intrinsics.height};
  std::ostringstream frames;
  for (size_t r = 0; r < log.rows.size(); ++r) {
    const Reading& reading = log.rows[r];
    bool ok = true;
    for (int c = 0; c < head.num_cameras(); ++c) {
      const auto& ims = of_row[r][c];
      if (ims.empty()) {
        problems.push_back(o.joints_path + ":" + std::to_string(reading.line) + ": reading '" + reading.key +
                           "' has no image of camera '" + head.cameras()[c].name + "'");
        ok = false;
      } else if (ims.size() > 1) {
        std::string list;
        for (const ImageFile* im : ims) list += (list.empty() ? "" : ", ") + im->path;
        problems.push_back(o.joints_path + ":" + std::to_string(reading.line) + ": reading '" + reading.key +
                           "' is ambiguous: several images of camera '" + head.cameras()[c].name + "': " + list);
        ok = false;
      }
    }
    if (!ok) continue;
    for (int c = 0; c < head.num_cameras() && ok; ++c) {
      const ImageFile& im = *of_row[r][c][0];
      const cv::Mat img = DecodeGrayImage(io::ReadInputFile(im.path));
      if (img.empty()) {
        problems.push_back(im.path + ": cannot be decoded as an image");
        ok = false;
      } else if (size[c][0] == 0) {
        size[c] = {img.cols, img.rows};
      } else if (img.cols != size[c][0] || img.rows != size[c][1]) {
        problems.push_back(im.path + ": " + std::to_string(img.cols) + "×" + std::to_string(img.rows) + " px, but camera '" +
                           head.cameras()[c].name + "' images are " + std::to_string(size[c][0]) + "×" +
                           std::to_string(size[c][1]) + (cam_file[c] ? " (its intrinsics file)" : " (its first image)"));
        ok = false;
      }
    }
    if (!ok) continue;
    frames << "  - id: " << io::YamlQuote(reading.key) << "\n    joints: {";
    for (int j = 0; j < head.num_joints(); ++j) {
      const bool ang = head.joints()[j].type == JointType::kRevolute;
      frames << (j ? ", " : "") << io::YamlQuote(head.joints()[j].name) << ": "
             << io::ExactNumber(ang ? RadToDeg(reading.q[j]) : reading.q[j]);
    }
    frames << "}\n    images: {";
    for (int c = 0; c < head.num_cameras(); ++c)
      frames << (c ? ", " : "") << io::YamlQuote(head.cameras()[c].name) << ": "
             << io::YamlQuote(Relative(of_row[r][c][0]->path, o.manifest_path));
    frames << "}\n";
    ++result.frames;
  }
  if (result.frames == 0) {
    std::string first;
    for (size_t i = 0; i < problems.size() && i < 5; ++i) first += "\n  " + problems[i];
    throw io::InputError(o.joints_path, 0, "", "no frame has a joint reading and an image of every camera" + first);
  }
  std::ostringstream s;
  s << "# Written by `avs dataset import` from " << o.images_dir << " and " << o.joints_path << " ("
    << result.frames << " frames; " << problems.size() << " files or readings left out, listed on stderr).\n";
  s << "format: avs-dataset-1\n";
  s << "head: " << io::YamlQuote(Relative(o.head_path, o.manifest_path)) << "\n";
  s << "target: " << io::YamlQuote(Relative(o.target_path, o.manifest_path)) << "\n";
  s << "units: {length: mm, angle: deg}\ncameras:\n";
  for (int c = 0; c < head.num_cameras(); ++c) {
    s << "  - name: " << io::YamlQuote(head.cameras()[c].name) << "\n    image_size: [" << size[c][0] << ", " << size[c][1] << "]\n";
    if (cam_file[c]) {
      const std::string& spec = o.intrinsics_files.at(head.cameras()[c].name);
      const size_t colon = spec.find(':');
      s << "    intrinsics: {file: " << io::YamlQuote(Relative(colon == std::string::npos ? spec : spec.substr(0, colon), o.manifest_path));
      if (colon != std::string::npos) s << ", camera: " << io::YamlQuote(spec.substr(colon + 1));
      s << "}\n";
    }
  }
  s << "frames:\n" << frames.str();
  result.manifest = s.str();
  return result;
}

}  // namespace avs::calib
