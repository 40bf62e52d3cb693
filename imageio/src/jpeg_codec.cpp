#include "jpeg_codec.h"

#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>

// jpeglib.h needs FILE and size_t declared first.
#include <jerror.h>
#include <jpeglib.h>

#include "biax/common/error.h"
#include "image_limits.h"

namespace biax::imageio {
namespace {

// libjpeg reports fatal errors through error_exit, which must not return: jump back out.
struct ErrorManager {
  jpeg_error_mgr base;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
  bool premature_end;  // "Premature end of JPEG file": libjpeg pads with grey and goes on
  // The first warning that the entropy-coded data is damaged ("Corrupt JPEG data: bad Huffman
  // code", "... premature end of data segment", "... found marker 0x.. instead of RST"):
  // libjpeg fills what it cannot decode with grey or garbage and finishes without an error.
  char corrupt[JMSG_LENGTH_MAX];
  // "Corrupt JPEG data: N extraneous bytes before marker 0x..": the entropy decoder stopped
  // before the end of the scan. Flipped bytes often show only this (libjpeg-turbo's fast Huffman
  // path decodes a bad code without a warning), but some cameras pad their segments the same way,
  // so it only flags a frame, it never fails a decode.
  char extraneous[JMSG_LENGTH_MAX];
};

void on_error(j_common_ptr info) {
  auto* err = reinterpret_cast<ErrorManager*>(info->err);
  (*info->err->format_message)(info, err->message);
  std::longjmp(err->jump, 1);
}

void on_message(j_common_ptr info, int level) {
  auto* err = reinterpret_cast<ErrorManager*>(info->err);
  // level < 0 is a warning about the data; the others are traces.
  if (level >= 0) return;
  const int code = info->err->msg_code;
  if (code == JWRN_JPEG_EOF) err->premature_end = true;
  if (code == JWRN_EXTRANEOUS_DATA && err->extraneous[0] == '\0') (*info->err->format_message)(info, err->extraneous);
  const bool damaged = code == JWRN_HUFF_BAD_CODE || code == JWRN_HIT_MARKER || code == JWRN_MUST_RESYNC ||
                       code == JWRN_BOGUS_PROGRESSION || code == JWRN_NOT_SEQUENTIAL;
  if (damaged && err->corrupt[0] == '\0') (*info->err->format_message)(info, err->corrupt);
}

unsigned read_u16(const unsigned char* p, bool little) { return little ? p[0] | (p[1] << 8) : (p[0] << 8) | p[1]; }
unsigned read_u32(const unsigned char* p, bool little) {
  return little ? read_u16(p, true) | (read_u16(p + 2, true) << 16) : (read_u16(p, false) << 16) | read_u16(p + 2, false);
}

// The EXIF orientation tag (1..8) of an APP1 "Exif" segment, 1 when absent or unreadable.
int exif_orientation(const unsigned char* data, unsigned length) {
  if (length < 14 || std::memcmp(data, "Exif\0\0", 6) != 0) return 1;
  const unsigned char* tiff = data + 6;
  const unsigned n = length - 6;
  const bool little = tiff[0] == 'I';
  if (!(little || tiff[0] == 'M')) return 1;
  const unsigned ifd = read_u32(tiff + 4, little);
  if (ifd + 2 > n) return 1;
  const unsigned entries = read_u16(tiff + ifd, little);
  for (unsigned k = 0; k < entries; ++k) {
    const unsigned e = ifd + 2 + 12 * k;
    if (e + 12 > n) return 1;
    if (read_u16(tiff + e, little) == 0x0112) {
      const unsigned v = read_u16(tiff + e + 8, little);
      return v >= 1 && v <= 8 ? static_cast<int>(v) : 1;
    }
  }
  return 1;
}

// As OpenCV's ExifTransform does for cv::imdecode without IMREAD_IGNORE_ORIENTATION.
void apply_orientation(cv::Mat& image, int orientation) {
  switch (orientation) {
    case 2: cv::flip(image, image, 1); break;
    case 3: cv::flip(image, image, -1); break;
    case 4: cv::flip(image, image, 0); break;
    case 5: cv::transpose(image, image); break;
    case 6: cv::transpose(image, image); cv::flip(image, image, 1); break;
    case 7: cv::transpose(image, image); cv::flip(image, image, -1); break;
    case 8: cv::transpose(image, image); cv::flip(image, image, 0); break;
    default: break;
  }
}

// Everything between setjmp and the last libjpeg call lives in this frame and holds no C++ object
// with a destructor except `image`, declared by the caller, so a longjmp skips nothing.
bool decode_into(jpeg_decompress_struct& info, ErrorManager& err, const unsigned char* data, std::size_t size,
                 cv::Mat& image, int& orientation) {
  if (setjmp(err.jump)) return false;
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, data, static_cast<unsigned long>(size));
  jpeg_save_markers(&info, JPEG_APP0 + 1, 0xFFFF);
  jpeg_read_header(&info, TRUE);
  if (!detail::image_size_ok(info.image_width, info.image_height, err.message, sizeof err.message)) return false;
  for (jpeg_saved_marker_ptr m = info.marker_list; m; m = m->next)
    if (m->marker == JPEG_APP0 + 1) orientation = exif_orientation(m->data, m->data_length);
  int channels = 3;
  if (info.jpeg_color_space == JCS_GRAYSCALE) {
    info.out_color_space = JCS_GRAYSCALE;
    channels = 1;
  } else if (info.jpeg_color_space == JCS_CMYK || info.jpeg_color_space == JCS_YCCK) {
    return true;  // left to OpenCV: image stays empty
  } else {
    info.out_color_space = JCS_EXT_BGR;
  }
  jpeg_start_decompress(&info);
  image.create(static_cast<int>(info.output_height), static_cast<int>(info.output_width), CV_8UC(channels));
  JSAMPROW rows[16];
  while (info.output_scanline < info.output_height) {
    const unsigned first = info.output_scanline;
    const unsigned count = std::min<unsigned>(16, info.output_height - first);
    for (unsigned k = 0; k < count; ++k) rows[k] = image.ptr<unsigned char>(static_cast<int>(first + k));
    jpeg_read_scanlines(&info, rows, count);
  }
  jpeg_finish_decompress(&info);
  return true;
}

}  // namespace

cv::Mat decode_jpeg(const unsigned char* data, std::size_t size, const std::string& name, std::string* corrupt_data) {
  jpeg_decompress_struct info{};
  ErrorManager err{};
  info.err = jpeg_std_error(&err.base);
  err.base.error_exit = on_error;
  err.base.emit_message = on_message;
  cv::Mat image;
  int orientation = 1;
  const bool ok = decode_into(info, err, data, size, image, orientation);
  jpeg_destroy_decompress(&info);
  if (!ok) throw Error(name + ": expected a readable JPEG, libjpeg stops: " + err.message);
  if (err.premature_end) throw Error(name + ": expected a complete JPEG, the data ends early (truncated)");
  if (err.corrupt[0] != '\0') {
    if (!corrupt_data) throw Error(name + ": expected intact JPEG data, libjpeg reports: " + err.corrupt);
    *corrupt_data = err.corrupt;
  } else if (err.extraneous[0] != '\0' && corrupt_data) {
    *corrupt_data = err.extraneous;
  }
  apply_orientation(image, orientation);
  return image;
}

namespace {
bool encode_into(jpeg_compress_struct& info, ErrorManager& err, const cv::Mat& image, int quality, bool optimize,
                 unsigned char** buffer, unsigned long* length) {
  if (setjmp(err.jump)) return false;
  jpeg_create_compress(&info);
  jpeg_mem_dest(&info, buffer, length);
  info.image_width = static_cast<JDIMENSION>(image.cols);
  info.image_height = static_cast<JDIMENSION>(image.rows);
  info.input_components = image.channels();
  info.in_color_space = image.channels() == 1 ? JCS_GRAYSCALE : JCS_EXT_BGR;
  jpeg_set_defaults(&info);
  jpeg_set_quality(&info, quality, TRUE);
  info.optimize_coding = optimize ? TRUE : FALSE;
  jpeg_start_compress(&info, TRUE);
  while (info.next_scanline < info.image_height) {
    JSAMPROW row = const_cast<unsigned char*>(image.ptr<unsigned char>(static_cast<int>(info.next_scanline)));
    jpeg_write_scanlines(&info, &row, 1);
  }
  jpeg_finish_compress(&info);
  return true;
}
}  // namespace

std::vector<unsigned char> encode_jpeg(const cv::Mat& image, int quality, bool optimize) {
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw Error("JPEG encoding: expected an 8-bit grey or BGR image");
  jpeg_compress_struct info{};
  ErrorManager err{};
  info.err = jpeg_std_error(&err.base);
  err.base.error_exit = on_error;
  err.base.emit_message = on_message;
  unsigned char* buffer = nullptr;
  unsigned long length = 0;
  const bool ok = encode_into(info, err, image, quality, optimize, &buffer, &length);
  jpeg_destroy_compress(&info);
  std::vector<unsigned char> out;
  if (ok) out.assign(buffer, buffer + length);
  std::free(buffer);
  if (!ok) throw Error(std::string("JPEG encoding failed: ") + err.message);
  return out;
}

}  // namespace biax::imageio
