#pragma once
// PNG and JPEG in and out, through libpng and libjpeg(-turbo) directly.
//
// Why not OpenCV's imgcodecs: on Debian it links GDAL, GDCM, HDF5, poppler and ~120 more
// shared libraries, which every `avs` command paid at start-up (0.15 s CPU and 40 MiB before
// main(), help included; docs/performance.md). libpng and libjpeg are what imgcodecs itself
// uses for these two formats, so the pixels are the same: tests/calib/image_io_test.cc checks
// that every image shipped in datasets/ and every PNG/JPEG variant decodes to exactly
// cv::imdecode(IMREAD_GRAYSCALE)'s pixels, and that the encoders below write the same bytes as
// cv::imencode with the same parameters.
//
// Formats read: PNG (any bit depth and colour type; 16-bit keeps the high byte, colour is
// reduced to grey with libpng's 0.299/0.587/0.114 weights, alpha dropped, as imgcodecs does)
// and JPEG (through libjpeg; baseline JPEG normally goes through libapriltag's own decoder
// first, see DecodeGrayImage in calib/apriltag_adapter.h). EXIF orientation is ignored, as
// libapriltag's decoder ignores it. Images above 2^27 pixels are refused (a header can claim
// any size). Anything else is refused with a reason.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace avs::calib {

// Decodes PNG or JPEG bytes to 8-bit grey (CV_8UC1). An empty Mat when the bytes are not a PNG
// or JPEG file or are corrupt; *why (if given) then says which, in a few words.
cv::Mat DecodeGray8(const std::string& bytes, std::string* why = nullptr);

// PNG of an 8-bit grey image (CV_8UC1), zlib level 0..9: the bytes cv::imencode(".png", img,
// {IMWRITE_PNG_COMPRESSION, level}) writes. Throws std::invalid_argument on another image type.
std::vector<uint8_t> EncodePng(const cv::Mat& gray, int level);

// Baseline JPEG of an 8-bit grey image (CV_8UC1), quality 1..100: the bytes
// cv::imencode(".jpg", img, {IMWRITE_JPEG_QUALITY, quality}) writes.
std::vector<uint8_t> EncodeJpeg(const cv::Mat& gray, int quality);

}  // namespace avs::calib
