#include "calib/image_io.h"

#include <png.h>
// jpeglib.h needs size_t and FILE declared first.
#include <cstddef>
#include <cstdio>
#include <jpeglib.h>

#include <csetjmp>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace avs::calib {
namespace {

// Both libraries report errors by longjmp. Each Run* helper below holds the setjmp and touches
// only objects owned by its caller (through pointers), so no C++ object of its own is skipped
// by the jump.

// A header may claim any size: refuse more than 2^27 pixels (128 MiB of grey) before allocating.
bool SizeOk(uint64_t w, uint64_t h) { return w > 0 && h > 0 && w <= (1u << 20) && h <= (1u << 20) && w * h <= (1u << 27); }

// ---------------------------------------------------------------- PNG
struct PngReader {
  const std::string* bytes;
  size_t pos = 0;
  char message[200] = "";
};

void PngRead(png_structp png, png_bytep out, size_t n) {
  auto* r = static_cast<PngReader*>(png_get_io_ptr(png));
  if (r->pos + n > r->bytes->size()) png_error(png, "truncated");
  std::memcpy(out, r->bytes->data() + r->pos, n);
  r->pos += n;
}

void PngError(png_structp png, png_const_charp msg) {
  auto* r = static_cast<PngReader*>(png_get_error_ptr(png));
  if (r) std::snprintf(r->message, sizeof r->message, "%s", msg);
  png_longjmp(png, 1);
}
void PngWarning(png_structp, png_const_charp) {}

// The transforms imgcodecs applies for IMREAD_GRAYSCALE (PngDecoder::readData, OpenCV 4.6).
bool RunPngDecode(png_structp png, png_infop info, cv::Mat* out, std::vector<png_bytep>* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, png_get_error_ptr(png), PngRead);
  png_read_info(png, info);
  png_uint_32 w = 0, h = 0;
  int depth = 0, color = 0;
  png_get_IHDR(png, info, &w, &h, &depth, &color, nullptr, nullptr, nullptr);
  if (!SizeOk(w, h)) png_error(png, "image size out of range");
  if (depth == 16) png_set_strip_16(png);
  png_set_strip_alpha(png);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((color & PNG_COLOR_MASK_COLOR) == 0 && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  png_set_rgb_to_gray(png, 1, 0.299, 0.587);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != w || png_get_channels(png, info) != 1) png_error(png, "unsupported pixel layout");
  out->create(static_cast<int>(h), static_cast<int>(w), CV_8UC1);
  rows->resize(h);
  for (png_uint_32 y = 0; y < h; ++y) (*rows)[y] = out->ptr<uint8_t>(static_cast<int>(y));
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  return true;
}

cv::Mat DecodePng(const std::string& bytes, std::string* why) {
  PngReader r;
  r.bytes = &bytes;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &r, PngError, PngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  cv::Mat out;
  std::vector<png_bytep> rows;
  const bool ok = info && RunPngDecode(png, info, &out, &rows);
  png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
  if (!ok) {
    if (why) *why = std::string("corrupt PNG (") + (r.message[0] ? r.message : "out of memory") + ")";
    return cv::Mat();
  }
  return out;
}

void PngWrite(png_structp png, png_bytep data, size_t n) {
  auto* v = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  v->insert(v->end(), data, data + n);
}
void PngFlush(png_structp) {}

// The calls imgcodecs makes (PngEncoder::write, OpenCV 4.6) for a CV_8UC1 image and an explicit
// IMWRITE_PNG_COMPRESSION: that level, the default strategy and filters, no interlace.
bool RunPngEncode(png_structp png, png_infop info, const cv::Mat* img, int level, std::vector<uint8_t>* out,
                  std::vector<png_bytep>* rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_write_fn(png, out, PngWrite, PngFlush);
  png_set_compression_level(png, level);
  png_set_compression_strategy(png, 0);  // Z_DEFAULT_STRATEGY
  png_set_IHDR(png, info, static_cast<png_uint_32>(img->cols), static_cast<png_uint_32>(img->rows), 8,
               PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  rows->resize(static_cast<size_t>(img->rows));
  for (int y = 0; y < img->rows; ++y) (*rows)[static_cast<size_t>(y)] = const_cast<png_bytep>(img->ptr<uint8_t>(y));
  png_write_image(png, rows->data());
  png_write_end(png, info);
  return true;
}

// ---------------------------------------------------------------- JPEG
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = "";
};

void JpegErrorExit(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}
// Warnings (level -1) are corrupt data libjpeg would paper over, e.g. a truncated scan padded
// with grey: a wrong image, so they fail the decode like errors. Trace messages are ignored.
void JpegMessage(j_common_ptr cinfo, int level) {
  if (level < 0) JpegErrorExit(cinfo);
}

bool RunJpegDecode(jpeg_decompress_struct* cinfo, JpegError* err, const std::string* bytes, cv::Mat* out,
                   std::string* why) {
  if (setjmp(err->jump)) return false;
  jpeg_create_decompress(cinfo);
  jpeg_mem_src(cinfo, reinterpret_cast<const unsigned char*>(bytes->data()), static_cast<unsigned long>(bytes->size()));
  jpeg_read_header(cinfo, TRUE);
  if (cinfo->num_components == 4) {  // CMYK / YCCK: libjpeg cannot reduce it to grey
    *why = "CMYK JPEG (convert it to grey or RGB)";
    return false;
  }
  cinfo->out_color_space = JCS_GRAYSCALE;  // as imgcodecs' JpegDecoder for IMREAD_GRAYSCALE
  cinfo->out_color_components = 1;
  jpeg_start_decompress(cinfo);
  if (!SizeOk(cinfo->output_width, cinfo->output_height) || cinfo->output_components != 1) {
    *why = "JPEG image size out of range";
    return false;
  }
  out->create(static_cast<int>(cinfo->output_height), static_cast<int>(cinfo->output_width), CV_8UC1);
  while (cinfo->output_scanline < cinfo->output_height) {
    JSAMPROW row = out->ptr<uint8_t>(static_cast<int>(cinfo->output_scanline));
    jpeg_read_scanlines(cinfo, &row, 1);
  }
  jpeg_finish_decompress(cinfo);
  return true;
}

cv::Mat DecodeJpeg(const std::string& bytes, std::string* why) {
  jpeg_decompress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = JpegErrorExit;
  err.mgr.emit_message = JpegMessage;
  cv::Mat out;
  std::string reason;
  const bool ok = RunJpegDecode(&cinfo, &err, &bytes, &out, &reason);
  jpeg_destroy_decompress(&cinfo);
  if (!ok) {
    if (why) *why = !reason.empty() ? reason : std::string("corrupt JPEG (") + err.message + ")";
    return cv::Mat();
  }
  return out;
}

bool RunJpegEncode(jpeg_compress_struct* cinfo, JpegError* err, const cv::Mat* img, int quality,
                   unsigned char** buf, unsigned long* size) {
  if (setjmp(err->jump)) return false;
  jpeg_create_compress(cinfo);
  jpeg_mem_dest(cinfo, buf, size);
  cinfo->image_width = static_cast<JDIMENSION>(img->cols);
  cinfo->image_height = static_cast<JDIMENSION>(img->rows);
  cinfo->input_components = 1;
  cinfo->in_color_space = JCS_GRAYSCALE;
  jpeg_set_defaults(cinfo);
  jpeg_set_quality(cinfo, quality, TRUE);
  jpeg_start_compress(cinfo, TRUE);
  while (cinfo->next_scanline < cinfo->image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(img->ptr<uint8_t>(static_cast<int>(cinfo->next_scanline)));
    jpeg_write_scanlines(cinfo, &row, 1);
  }
  jpeg_finish_compress(cinfo);
  return true;
}

void RequireGray8(const cv::Mat& img, const char* what) {
  if (img.type() != CV_8UC1 || img.empty())
    throw std::invalid_argument(std::string(what) + ": expects a non-empty 8-bit grey image (CV_8UC1)");
}

}  // namespace

cv::Mat DecodeGray8(const std::string& bytes, std::string* why) {
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), kPng, 8) == 0) return DecodePng(bytes, why);
  if (bytes.size() >= 3 && static_cast<uint8_t>(bytes[0]) == 0xFF && static_cast<uint8_t>(bytes[1]) == 0xD8 &&
      static_cast<uint8_t>(bytes[2]) == 0xFF)
    return DecodeJpeg(bytes, why);
  if (why) *why = bytes.empty() ? "empty file" : "neither PNG nor JPEG (avs reads PNG and JPEG images; convert it)";
  return cv::Mat();
}

std::vector<uint8_t> EncodePng(const cv::Mat& gray, int level) {
  RequireGray8(gray, "EncodePng");
  if (level < 0 || level > 9) throw std::invalid_argument("EncodePng: zlib level must be 0..9");
  std::vector<uint8_t> out;
  std::vector<png_bytep> rows;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, PngError, PngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  const bool ok = info && RunPngEncode(png, info, &gray, level, &out, &rows);
  png_destroy_write_struct(&png, info ? &info : nullptr);
  if (!ok) throw std::runtime_error("EncodePng: libpng failed (out of memory?)");
  return out;
}

std::vector<uint8_t> EncodeJpeg(const cv::Mat& gray, int quality) {
  RequireGray8(gray, "EncodeJpeg");
  if (quality < 1 || quality > 100) throw std::invalid_argument("EncodeJpeg: quality must be 1..100");
  jpeg_compress_struct cinfo;
  JpegError err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = JpegErrorExit;
  err.mgr.emit_message = JpegMessage;
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  const bool ok = RunJpegEncode(&cinfo, &err, &gray, quality, &buf, &size);
  std::vector<uint8_t> out;
  if (ok) out.assign(buf, buf + size);
  jpeg_destroy_compress(&cinfo);
  std::free(buf);
  if (!ok) throw std::runtime_error(std::string("EncodeJpeg: libjpeg failed (") + err.message + ")");
  return out;
}

}  // namespace avs::calib
