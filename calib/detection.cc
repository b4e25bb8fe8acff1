#include "calib/detection.h"

#include <charconv>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "calib/opencv_board_detect.h"
#include "model/io/atomic_file.h"
#include "model/io/head_file.h"
#include "model/io/yaml_node.h"
#include "model/parallel.h"

namespace avs::calib {
namespace fs = std::filesystem;

const char* ImageStatusName(ImageStatus s) {
  switch (s) {
    case ImageStatus::kOk: return "ok";
    case ImageStatus::kMissing: return "missing";
    case ImageStatus::kUnreadable: return "unreadable";
    case ImageStatus::kWrongSize: return "wrong size";
  }
  return "?";
}

uint64_t Fnv1a64(const std::string& bytes) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string DetectionSummary::BriefReport() const {
  std::ostringstream s;
  s << images_ok << " of " << images << " images detected (" << images_from_cache << " from the cache, "
    << images_skipped << " skipped); " << tags << " tags kept, " << dropped_unknown << " dropped as not on the target, "
    << dropped_duplicate << " dropped as seen twice, " << dropped_unrefined << " dropped as their corner refinement failed";
  if (points > 0 || boards_missed > 0)
    s << "; " << points << " chessboard/ChArUco corners kept, " << boards_missed << " chessboards not found";
  return s.str();
}

void DetectImage(const AprilTagDetector& detector, const Target& target, const cv::Mat& gray,
                 std::vector<TagDetection>* kept, std::vector<DroppedTag>* dropped) {
  const std::vector<RawTagDetection> raw = detector.Detect(gray);
  std::map<int, int> count;
  for (const RawTagDetection& r : raw) ++count[r.tag_id];
  for (const RawTagDetection& r : raw) {
    if (!target.HasTag(r.tag_id)) {
      dropped->push_back({r.tag_id, "not on the target"});
    } else if (count[r.tag_id] > 1) {
      dropped->push_back({r.tag_id, "seen twice in the image"});
    } else if (r.refinement_failed) {
      dropped->push_back({r.tag_id, kRefinementFailed});
    } else {
      kept->push_back(TagDetection{0, r.tag_id, r.corners, r.decision_margin, r.hamming});
    }
  }
  std::sort(kept->begin(), kept->end(), [](const TagDetection& a, const TagDetection& b) { return a.tag_id < b.tag_id; });
  std::sort(dropped->begin(), dropped->end(), [](const DroppedTag& a, const DroppedTag& b) {
    return a.tag_id != b.tag_id ? a.tag_id < b.tag_id : a.reason < b.reason;
  });
}

TargetDetectors::TargetDetectors(const std::vector<Target>& targets, const AprilTagSettings& settings)
    : targets_(targets), settings_(settings), apriltag_(targets.size()) {}
TargetDetectors::~TargetDetectors() = default;

void TargetDetectors::Detect(const cv::Mat& gray, ImageDetections* im) {
  const int nt = static_cast<int>(targets_.size());
  // AprilTag boards: one detector per family, each tag given to the board that carries its id.
  std::vector<bool> done(nt, false);
  for (int i = 0; i < nt; ++i) {
    if (!targets_[i].is_apriltag() || done[i]) continue;
    const std::string& family = targets_[i].family;
    if (!apriltag_[i]) apriltag_[i] = std::make_unique<AprilTagDetector>(family, settings_);
    const std::vector<RawTagDetection> raw = apriltag_[i]->Detect(gray);
    std::map<int, int> count;
    for (const RawTagDetection& r : raw) ++count[r.tag_id];
    for (const RawTagDetection& r : raw) {
      int owner = -1;
      for (int j = i; j < nt && owner < 0; ++j)
        if (targets_[j].is_apriltag() && targets_[j].family == family && targets_[j].HasFeature(r.tag_id)) owner = j;
      if (owner < 0) {
        im->dropped.push_back({r.tag_id, "not on the target"});
      } else if (count[r.tag_id] > 1) {
        im->dropped.push_back({r.tag_id, "seen twice in the image"});
      } else if (r.refinement_failed) {
        im->dropped.push_back({r.tag_id, kRefinementFailed});
      } else {
        im->tags.push_back(TagDetection{owner, r.tag_id, r.corners, r.decision_margin, r.hamming});
      }
    }
    for (int j = i; j < nt; ++j) done[j] = done[j] || (targets_[j].is_apriltag() && targets_[j].family == family);
  }
  // ChArUco boards: markers once per dictionary; a marker id seen twice is dropped before any
  // corner is interpolated from it.
  for (int i = 0; i < nt; ++i) {
    if (targets_[i].kind != TargetKind::kCharuco || done[i]) continue;
    const std::string& dict = targets_[i].dictionary;
    ArucoMarkers all = DetectArucoMarkers(dict, gray), kept;
    std::map<int, int> count;
    for (int id : all.ids) ++count[id];
    for (size_t k = 0; k < all.ids.size(); ++k) {
      const int id = all.ids[k];
      bool on_board = false;
      for (int j = i; j < nt; ++j)
        on_board = on_board || (targets_[j].kind == TargetKind::kCharuco && targets_[j].dictionary == dict &&
                                id >= targets_[j].first_id && id < targets_[j].first_id + targets_[j].num_markers());
      if (!on_board) {
        im->dropped.push_back({id, "not on the target"});
      } else if (count[id] > 1) {
        im->dropped.push_back({id, "seen twice in the image"});
      } else {
        kept.ids.push_back(id), kept.corners.push_back(all.corners[k]);
      }
    }
    for (int j = i; j < nt; ++j) {
      if (targets_[j].kind != TargetKind::kCharuco || targets_[j].dictionary != dict) continue;
      done[j] = true;
      for (const PointFeature& p : DetectCharucoCorners(targets_[j], kept, gray)) im->points.push_back({j, p.id, p.pixel});
    }
  }
  // Chessboards, largest first; a smaller one is refused where it is part of a larger pattern.
  std::vector<int> chess;
  for (int i = 0; i < nt; ++i)
    if (targets_[i].kind == TargetKind::kChessboard) chess.push_back(i);
  std::stable_sort(chess.begin(), chess.end(),
                   [&](int a, int b) { return targets_[a].num_features() > targets_[b].num_features(); });
  for (int i : chess) {
    std::vector<PointFeature> corners;
    std::string why;
    if (!DetectChessboard(targets_[i], gray, &corners, &why)) {
      im->missed.push_back({i, why});
      continue;
    }
    for (const PointFeature& p : corners) im->points.push_back({i, p.id, p.pixel});
  }
  std::sort(im->tags.begin(), im->tags.end(), [](const TagDetection& a, const TagDetection& b) {
    return a.target != b.target ? a.target < b.target : a.tag_id < b.tag_id;
  });
  std::sort(im->points.begin(), im->points.end(), [](const PointDetection& a, const PointDetection& b) {
    return a.target != b.target ? a.target < b.target : a.id < b.id;
  });
  std::sort(im->dropped.begin(), im->dropped.end(), [](const DroppedTag& a, const DroppedTag& b) {
    return a.tag_id != b.tag_id ? a.tag_id < b.tag_id : a.reason < b.reason;
  });
}

namespace {

// The OpenCV detectors' fixed settings (calib/opencv_board_detect.cc): part of the cache key.
constexpr const char* kOpenCvDetectors =
    "{chessboard: findChessboardCorners ADAPTIVE_THRESH+NORMALIZE_IMAGE else findChessboardCornersSB "
    "NORMALIZE_IMAGE+EXHAUSTIVE, cornerSubPix square/4; charuco: detectMarkers NONE, interpolateCornersCharuco "
    "minMarkers 2, marker homography, cornerSubPix 0.8 gap}";

std::string Hex(uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%016" PRIx64, v);
  return buf;
}

std::string SettingsText(const AprilTagSettings& s) {
  return "{quad_decimate: " + ExactNumber(s.quad_decimate) + ", quad_sigma: " + ExactNumber(s.quad_sigma) +
         ", refine_edges: " + (s.refine_edges ? "true" : "false") + ", decode_sharpening: " + ExactNumber(s.decode_sharpening) +
         ", max_hamming: " + std::to_string(s.max_hamming) + ", refine_corners: " + (s.refine_corners ? "true" : "false") +
         "}";
}

// What a detection depends on besides the image bytes and the detector settings: each target's
// kind and every parameter of it, in the manifest's order, and the OpenCV detectors' flags.
std::string TargetKey(const Target& t) {
  std::string s = std::string(TargetKindName(t.kind)) + " rows=" + std::to_string(t.rows) + " cols=" + std::to_string(t.cols);
  if (t.is_apriltag())
    s += " family=" + t.family + " tag_size_mm=" + ExactNumber(t.tag_size_mm) + " spacing_mm=" + ExactNumber(t.spacing_mm);
  else
    s += " square_mm=" + ExactNumber(t.square_mm);
  if (t.kind == TargetKind::kCharuco) s += " marker_mm=" + ExactNumber(t.marker_mm) + " dictionary=" + t.dictionary;
  if (t.kind != TargetKind::kChessboard) s += " first_id=" + std::to_string(t.first_id);
  if (!t.is_apriltag()) s += " opencv=" + std::string(kOpenCvDetectors);
  return s;
}

std::vector<std::string> TargetKeys(const std::vector<Target>& targets) {
  std::vector<std::string> keys;
  for (const Target& t : targets) keys.push_back(TargetKey(t));
  return keys;
}

struct CachedImage {
  uint64_t size = 0, fnv1a = 0;
  int width = 0, height = 0;
  std::vector<TagDetection> tags;
  std::vector<PointDetection> points;
  std::vector<DroppedTag> dropped;
  std::vector<MissedTarget> missed;
};

// Parses a cache file: entries by image path. Throws io::InputError when malformed.
std::map<std::string, CachedImage> ParseCache(const io::YamlNode& root, std::vector<std::string>* target_keys,
                                              AprilTagSettings* settings) {
  root.CheckKeys({"format", "targets", "settings", "pixel_convention", "images"});
  if (root["format"].String() != kDetectionsFormat)
    root["format"].Fail("expected '" + std::string(kDetectionsFormat) + "' (a cache of an older avs is recomputed)");
  for (const io::YamlNode& t : root["targets"].Sequence()) target_keys->push_back(t.String());
  const int nt = static_cast<int>(target_keys->size());
  const io::YamlNode s = root["settings"];
  s.CheckKeys({"quad_decimate", "quad_sigma", "refine_edges", "decode_sharpening", "max_hamming", "refine_corners"});
  settings->quad_decimate = s["quad_decimate"].Double();
  settings->quad_sigma = s["quad_sigma"].Double();
  settings->refine_edges = s["refine_edges"].Bool();
  settings->decode_sharpening = s["decode_sharpening"].Double();
  settings->max_hamming = s["max_hamming"].Int(0, 3);
  settings->refine_corners = s["refine_corners"].Bool();
  std::map<std::string, CachedImage> out;
  std::map<std::string, int> line_of;  // path -> line of its entry
  for (const io::YamlNode& im : root["images"].Sequence()) {
    im.CheckKeys({"path", "frame", "camera", "size", "image_size", "fnv1a", "tags", "points", "dropped", "missed"});
    CachedImage c;
    const long long bytes = im["size"].Long();
    if (bytes < 0) im["size"].Fail("must not be negative");
    c.size = static_cast<uint64_t>(bytes);
    const std::vector<io::YamlNode> wh = im["image_size"].Sequence();
    if (wh.size() != 2) im["image_size"].Fail("expected [width, height] in px");
    c.width = wh[0].Int(1, 100000), c.height = wh[1].Int(1, 100000);
    const std::string h = im["fnv1a"].String();
    const char* hb = h.data() + (h.rfind("0x", 0) == 0 ? 2 : 0);
    const auto parsed = std::from_chars(hb, h.data() + h.size(), c.fnv1a, 16);
    if (parsed.ec != std::errc() || parsed.ptr != h.data() + h.size() || hb == h.data() + h.size())
      im["fnv1a"].Fail("expected a hexadecimal hash");
    im["tags"].ForEachNumberRow(12, "[target, id, hamming, decision_margin, x0, y0, x1, y1, x2, y2, x3, y3]",
                                [&](const io::NumberRow& row) {
      TagDetection d;
      d.target = row.Int(0, 0, nt - 1);
      d.tag_id = row.Int(1, 0, 2147483647);
      d.hamming = row.Int(2, 0, 3);
      d.decision_margin = row.Double(3);
      for (int k = 0; k < 4; ++k)
        d.corners[k] = Eigen::Vector2d(row.Scaled(4 + 2 * k, 1, io::kMaxPixels, "px"), row.Scaled(5 + 2 * k, 1, io::kMaxPixels, "px"));
      c.tags.push_back(d);
    });
    im["points"].ForEachNumberRow(4, "[target, id, x, y]", [&](const io::NumberRow& row) {
      c.points.push_back({row.Int(0, 0, nt - 1), row.Int(1, 0, 2147483647),
                          Eigen::Vector2d(row.Scaled(2, 1, io::kMaxPixels, "px"), row.Scaled(3, 1, io::kMaxPixels, "px"))});
    });
    for (const io::YamlNode& t : im["dropped"].Sequence()) {
      const std::vector<io::YamlNode> v = t.Sequence();
      if (v.size() != 2) t.Fail("expected [id, reason]");
      c.dropped.push_back({static_cast<int>(v[0].Int()), v[1].String()});
    }
    for (const io::YamlNode& t : im["missed"].Sequence()) {
      const std::vector<io::YamlNode> v = t.Sequence();
      if (v.size() != 2) t.Fail("expected [target, reason]");
      c.missed.push_back({v[0].Int(0, nt - 1), v[1].String()});
    }
    // Two entries for one image: which one is right cannot be known (issue 16), so neither is used.
    const std::string path = im["path"].String();
    if (const auto seen = line_of.find(path); seen != line_of.end())
      im["path"].Fail("'" + io::Excerpt(path) + "' has two entries, at lines " + std::to_string(seen->second) + " and " +
                      std::to_string(im.line()));
    line_of[path] = im.line();
    out[path] = std::move(c);
  }
  return out;
}

std::string FormatCache(const Dataset& d, const DatasetDetections& r) {
  std::ostringstream s;
  s << "# Detections of " << fs::path(d.manifest_path).filename().string() << ", written by `avs detect`.\n"
    << "# Reused for images whose bytes (size, FNV-1a hash) and decoded size are unchanged, for the same\n"
    << "# targets (every parameter, in the manifest's order) and detector settings.\n"
    << "# tags, one row each: target id hamming decision_margin x0 y0 x1 y1 x2 y2 x3 y3; corners in px, in\n"
    << "# the corner order of calib/target.h TagCorners. points (chessboard, ChArUco), rows: target id x y.\n"
    << "# missed: [target, reason] for a chessboard not found. target: index into the manifest's targets.\n"
    << "format: " << kDetectionsFormat << "\n"
    << "pixel_convention: opencv (pixel centres at integer coordinates; libapriltag's corners minus 0.5)\n"
    << "targets:\n";
  for (const std::string& k : TargetKeys(d.targets)) s << "  - " << io::YamlQuote(k) << "\n";
  s << "settings: " << SettingsText(r.settings) << "\n"
    << "images:\n";
  for (const auto& frame : r.images) {
    for (const ImageDetections& im : frame) {
      if (im.status != ImageStatus::kOk) continue;  // problems are re-checked on every run
      s << "  - path: " << io::YamlQuote(im.path) << "\n"
        << "    frame: " << io::YamlQuote(d.frames[im.frame].id) << "\n"
        << "    camera: " << io::YamlQuote(d.model().cameras()[im.camera].name) << "\n"
        << "    size: " << im.size << "\n"
        << "    image_size: [" << im.width << ", " << im.height << "]\n"
        << "    fnv1a: \"" << Hex(im.fnv1a) << "\"\n"
        << "    tags:" << (im.tags.empty() ? " []" : " |") << "\n";
      for (const TagDetection& t : im.tags) {
        s << "      " << t.target << " " << t.tag_id << " " << t.hamming << " " << ExactNumber(t.decision_margin);
        for (const auto& c : t.corners) s << " " << ExactNumber(c.x()) << " " << ExactNumber(c.y());
        s << "\n";
      }
      s << "    points:" << (im.points.empty() ? " []" : " |") << "\n";
      for (const PointDetection& p : im.points)
        s << "      " << p.target << " " << p.id << " " << ExactNumber(p.pixel.x()) << " " << ExactNumber(p.pixel.y()) << "\n";
      s << "    dropped:" << (im.dropped.empty() ? " []" : "") << "\n";
      for (const DroppedTag& t : im.dropped) s << "      - [" << t.tag_id << ", " << io::YamlQuote(t.reason) << "]\n";
      s << "    missed:" << (im.missed.empty() ? " []" : "") << "\n";
      for (const MissedTarget& m : im.missed) s << "      - [" << m.target << ", " << io::YamlQuote(m.reason) << "]\n";
    }
  }
  return s.str();
}

std::string ReadFile(const std::string& path, bool* ok) {
  // Straight into a string of the file's size (through a stringstream, every image was copied
  // twice more: 2 instructions a byte of the 10 MB identify hashes).
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  *ok = static_cast<bool>(in);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  in.seekg(0);
  if (size < 0 || !in) {
    *ok = false;
    return "";
  }
  std::string bytes(static_cast<size_t>(size), '\0');
  in.read(bytes.data(), size);
  bytes.resize(static_cast<size_t>(in.gcount()));  // shorter if the file shrank meanwhile
  if (in) bytes.append(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());  // or grew
  *ok = !in.bad();
  return bytes;
}

}  // namespace

DatasetDetections DetectDataset(const Dataset& d, const DetectOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  DatasetDetections r;
  r.settings = o.detector;
  r.cache_path = (fs::path(d.dir) / kDetectionsName).string();
  const Head& head = d.model();
  const int nc = head.num_cameras(), nf = static_cast<int>(d.frames.size());

  std::map<std::string, CachedImage> cache;
  std::string cache_note;
  std::error_code ec;
  if (o.read_cache && fs::exists(r.cache_path, ec)) {
    try {
      std::vector<std::string> keys;
      AprilTagSettings settings;
      auto parsed = ParseCache(io::YamlNode::LoadFile(r.cache_path), &keys, &settings);
      if (settings == o.detector && keys == TargetKeys(d.targets))
        cache = std::move(parsed);
      else
        cache_note = r.cache_path + ": cache made with another target or detector settings; not used";
    } catch (const std::exception& e) {
      cache_note = std::string("cache not used: ") + e.what();
    }
  }

  r.images.assign(nf, std::vector<ImageDetections>(nc));
  // One set of detectors per worker thread, made when first needed (making a libapriltag detector
  // builds its decoding table, which costs more than detecting an image).
  std::vector<std::unique_ptr<TargetDetectors>> detectors(ResolveThreads(o.threads));
  ParallelFor(
      static_cast<size_t>(nf) * nc, o.threads, 1,
      [&](size_t begin, size_t end, int thread) {
        std::unique_ptr<TargetDetectors>& detector = detectors[thread];
        for (size_t i = begin; i < end; ++i) {
          const int f = static_cast<int>(i / nc), c = static_cast<int>(i % nc);
          ImageDetections& im = r.images[f][c];
          im.frame = f, im.camera = c;
          im.path = d.frames[f].images[c];
          const std::string where = d.manifest_path + ": frame '" + d.frames[f].id + "', images." + head.cameras()[c].name +
                                    " ('" + im.path + "'): ";
          const std::string full = d.ImagePath(f, c);
          std::error_code e;
          if (!fs::is_regular_file(full, e)) {
            im.status = ImageStatus::kMissing;
            im.message = where + "no such file";
            continue;
          }
          bool ok = false;
          const std::string bytes = ReadFile(full, &ok);
          if (!ok) {
            im.status = ImageStatus::kUnreadable;
            im.message = where + "cannot be read";
            continue;
          }
          im.size = bytes.size();
          im.fnv1a = Fnv1a64(bytes);
          auto hit = cache.find(im.path);
          // The decoded size is part of the key: the manifest's image_size is checked on a hit too.
          if (hit != cache.end() && hit->second.size == im.size && hit->second.fnv1a == im.fnv1a &&
              hit->second.width == d.image_size[c][0] && hit->second.height == d.image_size[c][1]) {
            im.width = hit->second.width, im.height = hit->second.height;
            im.tags = hit->second.tags;
            im.points = hit->second.points;
            im.dropped = hit->second.dropped;
            im.missed = hit->second.missed;
            im.from_cache = true;
            continue;
          }
          std::string why;
          const cv::Mat gray = DecodeGrayImage(bytes, &why);
          if (gray.empty()) {
            im.status = ImageStatus::kUnreadable;
            im.message = where + "not a readable image: " + why;
            continue;
          }
          im.width = gray.cols, im.height = gray.rows;
          if (gray.cols != d.image_size[c][0] || gray.rows != d.image_size[c][1]) {
            im.status = ImageStatus::kWrongSize;
            im.message = where + "is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                         " px; camera '" + head.cameras()[c].name + "' has image_size " +
                         std::to_string(d.image_size[c][0]) + "x" + std::to_string(d.image_size[c][1]);
            continue;
          }
          if (!detector) detector = std::make_unique<TargetDetectors>(d.targets, o.detector);
          detector->Detect(gray, &im);
        }
      },
      o.progress);

  DetectionSummary& s = r.summary;
  if (!cache_note.empty()) s.problems.push_back(cache_note);
  for (const auto& frame : r.images) {
    for (const ImageDetections& im : frame) {
      ++s.images;
      if (im.status != ImageStatus::kOk) {
        ++s.images_skipped;
        s.problems.push_back(std::string(ImageStatusName(im.status)) + ": " + im.message);
        continue;
      }
      ++s.images_ok;
      if (im.from_cache) ++s.images_from_cache;
      s.tags += static_cast<int>(im.tags.size());
      s.points += static_cast<int>(im.points.size());
      for (const MissedTarget& m : im.missed) {
        ++s.boards_missed;
        s.problems.push_back("skipped " + std::string(TargetKindName(d.targets[m.target].kind)) + " '" +
                             d.targets[m.target].path + "' in frame '" + d.frames[im.frame].id + "', camera '" +
                             head.cameras()[im.camera].name + "' ('" + im.path + "'): " + m.reason);
      }
      for (const DroppedTag& t : im.dropped) {
        (t.reason == "not on the target" ? s.dropped_unknown
         : t.reason == kRefinementFailed ? s.dropped_unrefined
                                         : s.dropped_duplicate) += 1;
        s.problems.push_back("dropped tag " + std::to_string(t.tag_id) + " in frame '" + d.frames[im.frame].id +
                             "', camera '" + head.cameras()[im.camera].name + "': " + t.reason);
      }
    }
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.write_cache && s.images_ok > 0) {
    // Written only when its contents change, so an unchanged dataset leaves the file alone.
    const std::string text = FormatCache(d, r);
    bool ok = false;
    if (ReadFile(r.cache_path, &ok) != text || !ok) io::WriteFileAtomically(r.cache_path, text, {d.manifest_path});
  }
  return r;
}

DatasetDetections LoadDetections(const std::string& path, const Dataset& d) {
  DatasetDetections r;
  std::vector<std::string> keys;
  const auto cache = ParseCache(io::YamlNode::LoadFile(path), &keys, &r.settings);
  if (keys != TargetKeys(d.targets))
    throw io::InputError(path, 1, "targets", "detections made for other targets than " + d.manifest_path + "'s");
  r.cache_path = path;
  const int nc = d.model().num_cameras();
  r.images.assign(d.frames.size(), std::vector<ImageDetections>(nc));
  for (size_t f = 0; f < d.frames.size(); ++f) {
    for (int c = 0; c < nc; ++c) {
      ImageDetections& im = r.images[f][c];
      im.frame = static_cast<int>(f), im.camera = c, im.path = d.frames[f].images[c];
      auto it = cache.find(im.path);
      if (it == cache.end()) {
        im.status = ImageStatus::kMissing;
        im.message = path + ": no detections of '" + im.path + "'";
        continue;
      }
      im.from_cache = true;
      im.size = it->second.size, im.fnv1a = it->second.fnv1a;
      im.width = it->second.width, im.height = it->second.height;
      if (im.width != d.image_size[c][0] || im.height != d.image_size[c][1]) {
        im.status = ImageStatus::kWrongSize;
        im.message = path + ": '" + im.path + "' was " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                     " px when detected; the manifest says " + std::to_string(d.image_size[c][0]) + "x" +
                     std::to_string(d.image_size[c][1]);
        continue;
      }
      im.tags = it->second.tags, im.dropped = it->second.dropped;
      im.points = it->second.points, im.missed = it->second.missed;
    }
  }
  return r;
}

}  // namespace avs::calib
