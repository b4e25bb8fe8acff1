#include "calib/detection.h"

#include <charconv>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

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
    << dropped_duplicate << " dropped as seen twice";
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
    } else {
      kept->push_back(TagDetection{r.tag_id, r.corners, r.decision_margin, r.hamming});
    }
  }
  std::sort(kept->begin(), kept->end(), [](const TagDetection& a, const TagDetection& b) { return a.tag_id < b.tag_id; });
  std::sort(dropped->begin(), dropped->end(), [](const DroppedTag& a, const DroppedTag& b) {
    return a.tag_id != b.tag_id ? a.tag_id < b.tag_id : a.reason < b.reason;
  });
}

namespace {

std::string Hex(uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%016" PRIx64, v);
  return buf;
}

std::string SettingsText(const AprilTagSettings& s) {
  return "{quad_decimate: " + ExactNumber(s.quad_decimate) + ", quad_sigma: " + ExactNumber(s.quad_sigma) +
         ", refine_edges: " + (s.refine_edges ? "true" : "false") + ", decode_sharpening: " + ExactNumber(s.decode_sharpening) +
         ", max_hamming: " + std::to_string(s.max_hamming) + "}";
}

// What a detection depends on besides the image bytes: the tag family, the ids on the board
// (tags off the target are dropped) and the detector settings.
std::string TargetKey(const Target& t) {
  return "{family: " + io::YamlQuote(t.family) + ", rows: " + std::to_string(t.rows) + ", cols: " + std::to_string(t.cols) +
         ", first_id: " + std::to_string(t.first_id) + "}";
}

struct CachedImage {
  uint64_t size = 0, fnv1a = 0;
  int width = 0, height = 0;
  std::vector<TagDetection> tags;
  std::vector<DroppedTag> dropped;
};

// Parses a cache file: entries by image path. Throws io::InputError when malformed.
std::map<std::string, CachedImage> ParseCache(const io::YamlNode& root, std::string* family, AprilTagSettings* settings,
                                              Target* target) {
  root.CheckKeys({"format", "family", "target", "settings", "pixel_convention", "images"});
  if (root["format"].String() != kDetectionsFormat)
    root["format"].Fail("expected '" + std::string(kDetectionsFormat) + "' (a cache of an older avs is recomputed)");
  *family = root["family"].String();
  {
    const io::YamlNode t = root["target"];
    t.CheckKeys({"family", "rows", "cols", "first_id"});
    target->family = t["family"].String();
    target->rows = t["rows"].Int(1, 1000);
    target->cols = t["cols"].Int(1, 1000);
    target->first_id = t["first_id"].Int(0, 2147483647);
  }
  const io::YamlNode s = root["settings"];
  s.CheckKeys({"quad_decimate", "quad_sigma", "refine_edges", "decode_sharpening", "max_hamming"});
  settings->quad_decimate = s["quad_decimate"].Double();
  settings->quad_sigma = s["quad_sigma"].Double();
  settings->refine_edges = s["refine_edges"].Bool();
  settings->decode_sharpening = s["decode_sharpening"].Double();
  settings->max_hamming = s["max_hamming"].Int(0, 3);
  std::map<std::string, CachedImage> out;
  for (const io::YamlNode& im : root["images"].Sequence()) {
    im.CheckKeys({"path", "frame", "camera", "size", "image_size", "fnv1a", "tags", "dropped"});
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
    for (const io::YamlNode& t : im["tags"].Sequence()) {
      const std::vector<io::YamlNode> v = t.Sequence();
      if (v.size() != 11) t.Fail("expected [id, hamming, decision_margin, x0, y0, x1, y1, x2, y2, x3, y3]");
      TagDetection d;
      d.tag_id = v[0].Int(0, 2147483647);
      d.hamming = v[1].Int(0, 3);
      d.decision_margin = v[2].Double();
      for (int k = 0; k < 4; ++k)
        d.corners[k] = Eigen::Vector2d(v[3 + 2 * k].Scaled(1, io::kMaxPixels, "px"), v[4 + 2 * k].Scaled(1, io::kMaxPixels, "px"));
      c.tags.push_back(d);
    }
    for (const io::YamlNode& t : im["dropped"].Sequence()) {
      const std::vector<io::YamlNode> v = t.Sequence();
      if (v.size() != 2) t.Fail("expected [id, reason]");
      c.dropped.push_back({static_cast<int>(v[0].Int()), v[1].String()});
    }
    out[im["path"].String()] = std::move(c);
  }
  return out;
}

std::string FormatCache(const Dataset& d, const DatasetDetections& r) {
  std::ostringstream s;
  s << "# Tag detections of " << fs::path(d.manifest_path).filename().string() << ", written by `avs detect`.\n"
    << "# Reused for images whose bytes (size, FNV-1a hash) and decoded size are unchanged, for the same\n"
    << "# target and detector settings.\n"
    << "# tags: [id, hamming, decision_margin, x0, y0, x1, y1, x2, y2, x3, y3]; corners in px, in the\n"
    << "# corner order of calib/target.h TagCorners.\n"
    << "format: " << kDetectionsFormat << "\n"
    << "pixel_convention: opencv (pixel centres at integer coordinates; libapriltag's corners minus 0.5)\n"
    << "family: " << io::YamlQuote(d.target.family) << "\n"
    << "target: " << TargetKey(d.target) << "\n"
    << "settings: " << SettingsText(r.settings) << "\n"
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
        << "    tags:" << (im.tags.empty() ? " []" : "") << "\n";
      for (const TagDetection& t : im.tags) {
        s << "      - [" << t.tag_id << ", " << t.hamming << ", " << ExactNumber(t.decision_margin);
        for (const auto& c : t.corners) s << ", " << ExactNumber(c.x()) << ", " << ExactNumber(c.y());
        s << "]\n";
      }
      s << "    dropped:" << (im.dropped.empty() ? " []" : "") << "\n";
      for (const DroppedTag& t : im.dropped) s << "      - [" << t.tag_id << ", " << io::YamlQuote(t.reason) << "]\n";
    }
  }
  return s.str();
}

std::string ReadFile(const std::string& path, bool* ok) {
  std::ifstream in(path, std::ios::binary);
  *ok = static_cast<bool>(in);
  if (!in) return "";
  std::stringstream s;
  s << in.rdbuf();
  *ok = !in.bad();
  return s.str();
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
      std::string family;
      AprilTagSettings settings;
      Target target;
      auto parsed = ParseCache(io::YamlNode::LoadFile(r.cache_path), &family, &settings, &target);
      if (family == d.target.family && settings == o.detector && TargetKey(target) == TargetKey(d.target))
        cache = std::move(parsed);
      else
        cache_note = r.cache_path + ": cache made with another target or detector settings; not used";
    } catch (const std::exception& e) {
      cache_note = std::string("cache not used: ") + e.what();
    }
  }

  r.images.assign(nf, std::vector<ImageDetections>(nc));
  const AprilTagSettings settings = o.detector;
  const std::string family = d.target.family;
  // One detector per worker thread, made when first needed (making one builds libapriltag's
  // decoding table, which costs more than detecting an image).
  std::vector<std::unique_ptr<AprilTagDetector>> detectors(ResolveThreads(o.threads));
  ParallelFor(
      static_cast<size_t>(nf) * nc, o.threads, 1,
      [&](size_t begin, size_t end, int thread) {
        std::unique_ptr<AprilTagDetector>& detector = detectors[thread];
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
            im.dropped = hit->second.dropped;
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
          if (!detector) detector = std::make_unique<AprilTagDetector>(family, settings);
          DetectImage(*detector, d.target, gray, &im.tags, &im.dropped);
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
      for (const DroppedTag& t : im.dropped) {
        (t.reason == "not on the target" ? s.dropped_unknown : s.dropped_duplicate) += 1;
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
  std::string family;
  DatasetDetections r;
  Target target;
  const auto cache = ParseCache(io::YamlNode::LoadFile(path), &family, &r.settings, &target);
  if (family != d.target.family || TargetKey(target) != TargetKey(d.target))
    throw io::InputError(path, 1, "target", "detections made for another target than " + d.target.path);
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
    }
  }
  return r;
}

}  // namespace avs::calib
