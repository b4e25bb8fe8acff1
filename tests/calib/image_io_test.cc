// calib/image_io.*: PNG and JPEG through libpng / libjpeg give the pixels OpenCV's imgcodecs gives
// (the reference here: the test links imgcodecs, avs does not), and the encoders write the bytes
// imgcodecs writes with the same parameters, so datasets written before and after read alike.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "calib/apriltag_adapter.h"
#include "calib/image_io.h"

namespace avs::calib {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Str(const std::vector<uint8_t>& v) { return std::string(v.begin(), v.end()); }

cv::Mat OpenCvGray(const std::string& bytes) {
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  return cv::imdecode(raw, cv::IMREAD_GRAYSCALE);
}

void ExpectSamePixels(const cv::Mat& a, const cv::Mat& b, const std::string& what) {
  ASSERT_FALSE(b.empty()) << what << ": OpenCV cannot decode it";
  ASSERT_FALSE(a.empty()) << what << ": DecodeGray8 cannot decode it";
  ASSERT_EQ(a.type(), CV_8UC1) << what;
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << what;
}

// A grey test image with edges, gradients and noise (what compressors and colour paths see in a
// rendered capture), deterministic.
cv::Mat TestImage(int w, int h, int type) {
  cv::Mat img(h, w, type);
  std::mt19937 rng(7);
  const int cn = img.channels();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < cn; ++c) {
        const int v = ((x / 9 + y / 7) % 2 ? 200 : 40) + (x * (c + 1)) % 37 + static_cast<int>(rng() % 9);
        if (img.depth() == CV_16U)
          img.ptr<uint16_t>(y)[x * cn + c] = static_cast<uint16_t>(v * 251 + rng() % 251);
        else
          img.ptr<uint8_t>(y)[x * cn + c] = static_cast<uint8_t>(std::min(v, 255));
      }
  return img;
}

std::string OpenCvEncode(const std::string& ext, const cv::Mat& img, const std::vector<int>& params) {
  std::vector<uchar> buf;
  EXPECT_TRUE(cv::imencode(ext, img, buf, params));
  return std::string(buf.begin(), buf.end());
}

TEST(ImageIo, EveryShippedImageDecodesToOpenCvsPixels) {
  int n = 0;
  for (const char* root : {"datasets", "tests/data"}) {
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".png" && ext != ".jpg" && ext != ".jpeg")) continue;
      const std::string bytes = ReadAll(e.path());
      ExpectSamePixels(DecodeGray8(bytes), OpenCvGray(bytes), e.path().string());
      ++n;
    }
  }
  EXPECT_GE(n, 90);  // datasets/ ships 90 PNG images today; tests/data a few JPEG photos
}

TEST(ImageIo, PngVariantsDecodeToOpenCvsPixels) {
  const cv::Mat g8 = TestImage(61, 43, CV_8UC1), g16 = TestImage(61, 43, CV_16UC1);
  const cv::Mat bgr = TestImage(61, 43, CV_8UC3), bgra = TestImage(61, 43, CV_8UC4);
  const cv::Mat bgr16 = TestImage(61, 43, CV_16UC3);
  cv::Mat bilevel;
  cv::threshold(g8, bilevel, 128, 255, cv::THRESH_BINARY);
  struct Case {
    const char* name;
    cv::Mat img;
    std::vector<int> params;
  };
  const Case cases[] = {
      {"grey 8-bit", g8, {}},
      {"grey 8-bit level 0", g8, {cv::IMWRITE_PNG_COMPRESSION, 0}},
      {"grey 16-bit", g16, {}},
      {"BGR", bgr, {}},
      {"BGRA", bgra, {}},
      {"BGR 16-bit", bgr16, {}},
      {"bilevel (1-bit)", bilevel, {cv::IMWRITE_PNG_BILEVEL, 1}},
  };
  for (const Case& c : cases) {
    const std::string bytes = OpenCvEncode(".png", c.img, c.params);
    ExpectSamePixels(DecodeGray8(bytes), OpenCvGray(bytes), c.name);
  }
}

TEST(ImageIo, JpegVariantsDecodeToOpenCvsPixels) {
  const cv::Mat g8 = TestImage(64, 48, CV_8UC1), bgr = TestImage(64, 48, CV_8UC3);
  const std::string cases[] = {
      OpenCvEncode(".jpg", g8, {cv::IMWRITE_JPEG_QUALITY, 90}),
      OpenCvEncode(".jpg", bgr, {cv::IMWRITE_JPEG_QUALITY, 90}),
      OpenCvEncode(".jpg", g8, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}),
      OpenCvEncode(".jpg", bgr, {cv::IMWRITE_JPEG_PROGRESSIVE, 1, cv::IMWRITE_JPEG_OPTIMIZE, 1}),
  };
  for (size_t k = 0; k < std::size(cases); ++k)
    ExpectSamePixels(DecodeGray8(cases[k]), OpenCvGray(cases[k]), "JPEG case " + std::to_string(k));
  // Through DecodeGrayImage a progressive JPEG (which libapriltag's pjpeg cannot read) falls
  // back to libjpeg: OpenCV's pixels again.
  ExpectSamePixels(DecodeGrayImage(cases[2]), OpenCvGray(cases[2]), "progressive via DecodeGrayImage");
}

TEST(ImageIo, EncodersWriteOpenCvsBytes) {
  for (const cv::Size s : {cv::Size(61, 43), cv::Size(640, 480)}) {
    const cv::Mat g8 = TestImage(s.width, s.height, CV_8UC1);
    for (int level : {0, 1, 6, 9})
      EXPECT_EQ(Str(EncodePng(g8, level)), OpenCvEncode(".png", g8, {cv::IMWRITE_PNG_COMPRESSION, level}))
          << "PNG level " << level << " at " << s;
    for (int q : {1, 50, 95, 100})
      EXPECT_EQ(Str(EncodeJpeg(g8, q)), OpenCvEncode(".jpg", g8, {cv::IMWRITE_JPEG_QUALITY, q}))
          << "JPEG quality " << q << " at " << s;
  }
  // A non-contiguous view (a ROI) encodes as its own pixels.
  const cv::Mat big = TestImage(80, 60, CV_8UC1), roi = big(cv::Rect(5, 7, 50, 40));
  EXPECT_EQ(Str(EncodePng(roi, 6)), OpenCvEncode(".png", roi, {cv::IMWRITE_PNG_COMPRESSION, 6}));
  EXPECT_THROW(EncodePng(TestImage(8, 8, CV_8UC3), 6), std::invalid_argument);
  EXPECT_THROW(EncodePng(TestImage(8, 8, CV_8UC1), 10), std::invalid_argument);
  EXPECT_THROW(EncodeJpeg(TestImage(8, 8, CV_16UC1), 90), std::invalid_argument);
  EXPECT_THROW(EncodeJpeg(TestImage(8, 8, CV_8UC1), 0), std::invalid_argument);
}

TEST(ImageIo, BadBytesGiveAnEmptyImageAndAReason) {
  const cv::Mat g8 = TestImage(64, 48, CV_8UC1);
  const std::string png = Str(EncodePng(g8, 6)), jpg = Str(EncodeJpeg(g8, 90));
  const std::string bmp = OpenCvEncode(".bmp", g8, {});
  struct Case {
    std::string name, bytes, reason;
  };
  std::string bad_crc = png;
  bad_crc[40] ^= 0x55;  // inside IDAT: the chunk CRC no longer matches
  const Case cases[] = {
      {"empty", "", "empty"},
      {"BMP", bmp, "neither PNG nor JPEG"},
      {"text", "hello, world", "neither PNG nor JPEG"},
      {"truncated PNG", png.substr(0, png.size() / 2), "PNG"},
      {"PNG signature only", png.substr(0, 8), "PNG"},
      {"PNG with a bad CRC", bad_crc, "PNG"},
      {"truncated JPEG header", jpg.substr(0, 20), "JPEG"},
      // libjpeg would pad a truncated scan with grey and only warn: a silent wrong image.
      {"truncated JPEG scan", jpg.substr(0, jpg.size() * 2 / 3), "JPEG"},
  };
  for (const Case& c : cases) {
    std::string why;
    EXPECT_TRUE(DecodeGray8(c.bytes, &why).empty()) << c.name;
    EXPECT_NE(why.find(c.reason), std::string::npos) << c.name << ": " << why;
    EXPECT_TRUE(DecodeGrayImage(c.bytes).empty()) << c.name;
  }
}

}  // namespace
}  // namespace avs::calib
