#include "png_codec.h"

#include <png.h>

#include <algorithm>
#include <cstring>

#include "biax/common/error.h"
#include "image_limits.h"

namespace biax::imageio {
namespace {

struct Io {
  const unsigned char* data = nullptr;
  std::size_t size = 0, pos = 0;
  std::vector<unsigned char>* out = nullptr;
  char message[256] = {0};
};

// libpng's error callback must not return: copy the message, then longjmp to png_jmpbuf.
void on_error(png_structp png, png_const_charp message) {
  auto* io = static_cast<Io*>(png_get_error_ptr(png));
  std::strncpy(io->message, message, sizeof(io->message) - 1);
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}  // e.g. unknown ancillary chunks: harmless

void read_bytes(png_structp png, png_bytep out, png_size_t n) {
  auto* io = static_cast<Io*>(png_get_io_ptr(png));
  if (io->pos + n > io->size) png_error(png, "the data ends early (truncated)");
  std::memcpy(out, io->data + io->pos, n);
  io->pos += n;
}
void write_bytes(png_structp png, png_bytep in, png_size_t n) {
  auto* io = static_cast<Io*>(png_get_io_ptr(png));
  io->out->insert(io->out->end(), in, in + n);
}
void flush(png_structp) {}

// As in jpeg_codec.cpp: only `image` (the caller's) and plain data between setjmp and longjmp.
bool decode_into(png_structp png, png_infop info, cv::Mat& image, std::vector<png_bytep>& rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  char why[256];
  if (!detail::image_size_ok(png_get_image_width(png, info), png_get_image_height(png, info), why, sizeof why)) png_error(png, why);
  const int color = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (color & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
  // tRNS transparency is left unexpanded: ignored, as IMREAD_ANYCOLOR ignores alpha.
  if (depth == 16) png_set_swap(png);  // PNG is big-endian; the Mat is host order (x86: little)
  png_set_bgr(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const int channels = png_get_channels(png, info);
  const int out_depth = png_get_bit_depth(png, info) == 16 ? CV_16U : CV_8U;
  image.create(static_cast<int>(png_get_image_height(png, info)), static_cast<int>(png_get_image_width(png, info)),
               CV_MAKETYPE(out_depth, channels));
  rows.resize(static_cast<std::size_t>(image.rows));
  for (int y = 0; y < image.rows; ++y) rows[static_cast<std::size_t>(y)] = image.ptr<png_byte>(y);
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  return true;
}

bool encode_into(png_structp png, png_infop info, const cv::Mat& image, int level, std::vector<png_bytep>& rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  const int color = image.channels() == 1 ? PNG_COLOR_TYPE_GRAY
                    : image.channels() == 3 ? PNG_COLOR_TYPE_RGB
                                            : PNG_COLOR_TYPE_RGB_ALPHA;
  const int depth = image.depth() == CV_16U ? 16 : 8;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols), static_cast<png_uint_32>(image.rows), depth, color,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, level);
  // The fastest levels are for large frames and maps written on the way; a cheap filter keeps
  // them fast (OpenCV makes the same choice for its speed setting).
  if (level <= 1) png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_write_info(png, info);
  if (image.channels() > 1) png_set_bgr(png);
  if (depth == 16) png_set_swap(png);
  rows.resize(static_cast<std::size_t>(image.rows));
  for (int y = 0; y < image.rows; ++y) rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(image.ptr<png_byte>(y));
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  return true;
}

}  // namespace

cv::Mat decode_png(const unsigned char* data, std::size_t size, const std::string& name) {
  if (size < 8 || png_sig_cmp(data, 0, 8) != 0) throw Error(name + ": expected a PNG, it has no PNG signature");
  Io io;
  io.data = data;
  io.size = size;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &io, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw Error(name + ": out of memory starting libpng");
  }
  png_set_read_fn(png, &io, read_bytes);
  cv::Mat image;
  std::vector<png_bytep> rows;
  const bool ok = decode_into(png, info, image, rows);
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) throw Error(name + ": expected a readable PNG, libpng stops: " + io.message);
  return image;
}

std::vector<unsigned char> encode_png(const cv::Mat& image, int compression_level) {
  if ((image.depth() != CV_8U && image.depth() != CV_16U) || image.channels() == 2 || image.channels() > 4)
    throw Error("PNG encoding: expected an 8- or 16-bit grey, BGR or BGRA image");
  std::vector<unsigned char> out;
  Io io;
  io.out = &out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &io, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw Error("PNG encoding: out of memory starting libpng");
  }
  png_set_write_fn(png, &io, write_bytes, flush);
  std::vector<png_bytep> rows;
  const bool ok = encode_into(png, info, image, std::clamp(compression_level, 0, 9), rows);
  png_destroy_write_struct(&png, &info);
  if (!ok) throw Error(std::string("PNG encoding failed: ") + io.message);
  return out;
}

}  // namespace biax::imageio
