#include "calib/apriltag_adapter.h"

#include "calib/image_io.h"
#include "calib/tag_corners.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/common/pjpeg.h>
#include <apriltag/common/zarray.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include <stdexcept>

#include <cerrno>
#include <cstring>
#include <map>
#include <mutex>
#include <utility>

namespace avs::calib {
namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
};

const FamilyEntry* FindEntry(const std::string& name) {
  for (const FamilyEntry& e : kFamilies)
    if (name == e.name) return &e;
  return nullptr;
}

// Owns one apriltag_family_t.
class Family {
 public:
  explicit Family(const std::string& name) : entry_(FindEntry(name)) {
    if (!entry_) throw std::invalid_argument("unknown AprilTag family '" + name + "'");
    family_ = entry_->create();
  }
  ~Family() { entry_->destroy(family_); }
  Family(const Family&) = delete;
  Family& operator=(const Family&) = delete;
  apriltag_family_t* get() const { return family_; }

 private:
  const FamilyEntry* entry_;
  apriltag_family_t* family_;
};

// libapriltag's pjpeg prints a line on stdout for every marker it does not know (APP13
// "Photoshop", APP14 "Adobe", ...). Those segments carry nothing it decodes, so they are
// dropped before decoding: output stays clean, pixels are unchanged.
std::string StripUnusedJpegSegments(const std::string& in) {
  if (in.size() < 4 || static_cast<uint8_t>(in[0]) != 0xFF || static_cast<uint8_t>(in[1]) != 0xD8) return in;
  std::string out = in.substr(0, 2);
  size_t i = 2;
  while (i + 4 <= in.size()) {
    if (static_cast<uint8_t>(in[i]) != 0xFF) return in;  // not a marker: leave it to the decoder
    const uint8_t m = static_cast<uint8_t>(in[i + 1]);
    if (m == 0xDA) {  // start of scan: the rest is entropy-coded data
      out.append(in, i, std::string::npos);
      return out;
    }
    const size_t len = (static_cast<uint8_t>(in[i + 2]) << 8) | static_cast<uint8_t>(in[i + 3]);
    if (len < 2 || i + 2 + len > in.size()) return in;
    const bool drop = (m >= 0xE1 && m <= 0xEF) || m == 0xFE;
    if (!drop) out.append(in, i, 2 + len);
    i += 2 + len;
  }
  return in;
}

}  // namespace

std::vector<std::string> TagFamilyNames() {
  std::vector<std::string> names;
  for (const FamilyEntry& e : kFamilies) names.push_back(e.name);
  return names;
}

std::optional<TagFamilyInfo> FindTagFamily(const std::string& name) {
  if (!FindEntry(name)) return std::nullopt;
  Family f(name);
  TagFamilyInfo info;
  info.name = name;
  info.num_codes = static_cast<int>(f.get()->ncodes);
  info.width_at_border = f.get()->width_at_border;
  info.total_width = f.get()->total_width;
  info.reversed_border = f.get()->reversed_border;
  info.min_hamming = static_cast<int>(f.get()->h);
  return info;
}

std::vector<uint8_t> TagBitmap(const std::string& family, int id) {
  Family f(family);
  if (id < 0 || id >= static_cast<int>(f.get()->ncodes))
    throw std::invalid_argument("tag id " + std::to_string(id) + " is not in family " + family);
  image_u8_t* im = apriltag_to_image(f.get(), id);
  std::vector<uint8_t> out(static_cast<size_t>(im->width) * im->height);
  for (int y = 0; y < im->height; ++y)
    for (int x = 0; x < im->width; ++x) out[static_cast<size_t>(y) * im->width + x] = im->buf[y * im->stride + x];
  image_u8_destroy(im);
  return out;
}

namespace {

// One family with its quick-decode table, shared by every detector of that family and
// max_hamming. libapriltag 3.3 keeps the table in the family object (family->impl, built by
// apriltag_detector_add_family_bits: 0.12 s and ~45 MiB for tag36h11 at 2 bits) and only reads
// it while detecting, so detectors on several threads can share one. The table belongs to the
// `owner` detector it was built for (destroying a detector frees the tables of its families);
// the other detectors list the family without owning it and unlist it before they are destroyed.
struct SharedFamily {
  explicit SharedFamily(const std::string& name) : family(name) {}
  ~SharedFamily() {
    if (owner) apriltag_detector_destroy(owner);
  }
  Family family;
  apriltag_detector_t* owner = nullptr;
};

std::shared_ptr<SharedFamily> AcquireFamily(const std::string& name, int max_hamming) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, int>, std::weak_ptr<SharedFamily>> live;  // while in use
  std::lock_guard<std::mutex> lock(mutex);
  std::weak_ptr<SharedFamily>& slot = live[{name, max_hamming}];
  if (std::shared_ptr<SharedFamily> f = slot.lock()) return f;
  auto f = std::make_shared<SharedFamily>(name);
  f->owner = apriltag_detector_create();
  if (!f->owner) throw std::runtime_error("libapriltag could not create a detector");
  // libapriltag reports a failed family only by errno and a message on stderr (3.3: EINVAL above
  // 3 corrected bits, ENOMEM when the decode table does not fit), leaving the family without its
  // decode table, and detection would then read a null table. So: both signs of failure.
  errno = 0;
  apriltag_detector_add_family_bits(f->owner, f->family.get(), max_hamming);
  if (errno != 0 || !f->family.get()->impl)
    throw std::runtime_error("libapriltag could not add family " + name + " with max_hamming " +
                             std::to_string(max_hamming) + ": " +
                             (errno == ENOMEM ? "out of memory for its decode table (use fewer bits)"
                                              : std::string(std::strerror(errno ? errno : EINVAL))));
  slot = f;
  return f;
}

}  // namespace

struct AprilTagDetector::Impl {
  ~Impl() {
    if (detector) {
      zarray_clear(detector->tag_families);  // the shared table is not this detector's to free
      apriltag_detector_destroy(detector);
    }
  }
  std::shared_ptr<SharedFamily> family;
  apriltag_detector_t* detector = nullptr;
  bool refine_corners = false;
};

AprilTagDetector::AprilTagDetector(const std::string& family, const AprilTagSettings& s)
    : impl_(std::make_unique<Impl>()) {
  if (!FindEntry(family)) throw std::invalid_argument("unknown AprilTag family '" + family + "'");
  if (s.max_hamming < 0 || s.max_hamming > 3)
    throw std::invalid_argument("max_hamming must be 0 to 3 (bits corrected), got " + std::to_string(s.max_hamming));
  impl_->family = AcquireFamily(family, s.max_hamming);
  impl_->detector = apriltag_detector_create();
  if (!impl_->detector) throw std::runtime_error("libapriltag could not create a detector");
  apriltag_family_t* fam = impl_->family->family.get();
  zarray_add(impl_->detector->tag_families, &fam);
  impl_->detector->quad_decimate = static_cast<float>(s.quad_decimate);
  impl_->detector->quad_sigma = static_cast<float>(s.quad_sigma);
  impl_->detector->refine_edges = s.refine_edges;
  impl_->detector->decode_sharpening = s.decode_sharpening;
  impl_->detector->nthreads = 1;  // avs parallelises over images
  impl_->refine_corners = s.refine_corners;
}

AprilTagDetector::~AprilTagDetector() = default;

std::vector<RawTagDetection> AprilTagDetector::Detect(const cv::Mat& gray) const {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("AprilTagDetector::Detect needs an 8-bit grey image");
  std::vector<RawTagDetection> out;
  if (gray.empty()) return out;
  image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step[0]), const_cast<uint8_t*>(gray.ptr<uint8_t>())};
  zarray_t* detections = apriltag_detector_detect(impl_->detector, &im);
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(detections, i, &d);
    RawTagDetection r;
    r.tag_id = d->id;
    r.hamming = d->hamming;
    r.decision_margin = d->decision_margin;
    // THE pixel-convention conversion of avs: libapriltag's centres are at +0.5.
    for (int k = 0; k < 4; ++k) r.corners[k] = Eigen::Vector2d(d->p[k][0] - 0.5, d->p[k][1] - 0.5);
    if (impl_->refine_corners)
      r.refinement_failed = !RefineTagCorners(gray, impl_->family->family.get()->width_at_border, &r.corners);
    out.push_back(r);
  }
  apriltag_detections_destroy(detections);
  return out;
}

cv::Mat DecodeGrayImage(const std::string& bytes, std::string* why) {
  // pjpeg decodes a file cut short without a word (the missing blocks come out grey): only a
  // file that ends in its EOI marker goes to pjpeg; any other goes to libjpeg, which refuses a
  // truncated scan.
  const size_t n = bytes.size();
  if (n >= 4 && static_cast<uint8_t>(bytes[0]) == 0xFF && static_cast<uint8_t>(bytes[1]) == 0xD8 &&
      static_cast<uint8_t>(bytes[n - 2]) == 0xFF && static_cast<uint8_t>(bytes[n - 1]) == 0xD9) {
    std::string buf = StripUnusedJpegSegments(bytes);
    int err = 0;
    pjpeg_t* pj = pjpeg_create_from_buffer(reinterpret_cast<uint8_t*>(buf.data()), static_cast<int>(buf.size()), 0, &err);
    // A header without a frame (e.g. a file cut short) leaves no component: pjpeg_to_u8_baseline
    // would assert, so such bytes go on to libjpeg, which reports them.
    if (pj && err == 0 && pj->ncomponents > 0 && pj->components && pj->components[0].data) {
      image_u8_t* im = pjpeg_to_u8_baseline(pj);
      cv::Mat out;
      if (im) {
        out.create(im->height, im->width, CV_8UC1);
        for (int y = 0; y < im->height; ++y)
          std::copy(im->buf + y * im->stride, im->buf + y * im->stride + im->width, out.ptr<uint8_t>(y));
        image_u8_destroy(im);
      }
      pjpeg_destroy(pj);
      if (!out.empty()) return out;
    } else if (pj) {
      pjpeg_destroy(pj);
    }
  }
  return DecodeGray8(bytes, why);
}

}  // namespace avs::calib
