#include "flexvi/image/image_codec.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <csetjmp>
#include <cstdint>
#include <cstdio>  // jpeglib.h needs FILE and size_t declared first
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <new>
#include <vector>

extern "C" {
#include <jpeglib.h>
}
#include <png.h>
// Declarations only (the types of cv::imdecode and cv::imencode, the IMREAD_* flags):
// nothing of libopencv_imgcodecs is linked.
#include <opencv2/core.hpp>  // cv::flip, cv::transpose
#include <opencv2/imgcodecs.hpp>

#include "flexvi/core/error.h"
#include "flexvi/core/files.h"
#include "flexvi/core/text.h"
#include "flexvi/image/image_header.h"

#ifndef FLEXVI_IMGCODECS_SONAME
#error "FLEXVI_IMGCODECS_SONAME (the SONAME of OpenCV's imgcodecs) comes from src/flexvi/image/CMakeLists.txt"
#endif

namespace flexvi {
namespace {

// ---------------------------------------------------------------------------------------
// OpenCV's imgcodecs, loaded on first use.

using ImdecodeFunction = decltype(static_cast<cv::Mat (*)(cv::InputArray, int)>(&cv::imdecode));
using ImencodeFunction = decltype(&cv::imencode);
// Their mangled names (the GCC/Clang Itanium ABI with libstdc++'s C++11 strings); the
// image codec test checks that they resolve to the functions a program linking
// libopencv_imgcodecs calls.
constexpr char kImdecodeSymbol[] = "_ZN2cv8imdecodeERKNS_11_InputArrayEi";
constexpr char kImencodeSymbol[] =
    "_ZN2cv8imencodeERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEERKNS_11_InputArrayERSt6vectorIhSaIhEERKSB_IiSaIiEE";

struct ImageCodecs {
  ImdecodeFunction imdecode = nullptr;
  ImencodeFunction imencode = nullptr;
  std::string error;  // why loading failed
};

std::once_flag codecs_once;
ImageCodecs codecs;
std::atomic<bool> codecs_loaded{false};

const ImageCodecs& LoadImageCodecs() {
  std::call_once(codecs_once, [] {
    void* library = ::dlopen(FLEXVI_IMGCODECS_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (library == nullptr) {
      const char* why = ::dlerror();
      codecs.error = why ? why : "dlopen failed";
    } else {
      codecs.imdecode = reinterpret_cast<ImdecodeFunction>(::dlsym(library, kImdecodeSymbol));
      codecs.imencode = reinterpret_cast<ImencodeFunction>(::dlsym(library, kImencodeSymbol));
      if (codecs.imdecode == nullptr || codecs.imencode == nullptr)
        codecs.error = std::string(FLEXVI_IMGCODECS_SONAME) +
                       " lacks cv::imdecode or cv::imencode (another OpenCV than flexvi was built with?)";
      else
        codecs_loaded = true;  // never unloaded
    }
    for (char& c : codecs.error)
      if (c == '\n' || c == '\r') c = ' ';
  });
  if (!codecs.error.empty()) {
    // Debian names the package after the SONAME's version: libopencv_imgcodecs.so.406 is
    // in libopencv-imgcodecs406.
    const std::string soname = FLEXVI_IMGCODECS_SONAME;
    const size_t so = soname.find(".so.");
    throw Error("cannot load OpenCV's image codecs, needed for images other than JPEG and for writing images (" +
                codecs.error + "): install " + soname +
                (so == std::string::npos ? std::string() : " (Debian: libopencv-imgcodecs" + soname.substr(so + 4) + ")"));
  }
  return codecs;
}

// ---------------------------------------------------------------------------------------
// What cv::imdecode does around its decoders (OpenCV 4.6, modules/imgcodecs/src/
// loadsave.cpp, imdecode_), for the flags flexvi's own decoders take: every flag but
// IMREAD_LOAD_GDAL and the IMREAD_REDUCED_* ones (those are OpenCV's).

constexpr int kOwnFlags = cv::IMREAD_COLOR | cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR |
                          cv::IMREAD_IGNORE_ORIENTATION;

bool OwnFlags(int flags) {
  return flags == cv::IMREAD_UNCHANGED || (flags & ~kOwnFlags) == 0;
}

// The type of the Mat cv::imdecode decodes into, from the type its decoder states.
int OutputType(int decoder_type, int flags) {
  if (flags == cv::IMREAD_UNCHANGED) return decoder_type;
  const int depth =
      (flags & cv::IMREAD_ANYDEPTH) != 0 ? CV_MAT_DEPTH(decoder_type) : CV_8U;
  const bool colour = (flags & cv::IMREAD_COLOR) != 0 ||
                      ((flags & cv::IMREAD_ANYCOLOR) != 0 && CV_MAT_CN(decoder_type) > 1);
  return CV_MAKETYPE(depth, colour ? 3 : 1);
}

// OpenCV's Exif reader (exif.cpp, ExifReader::parseExif) on the TIFF structure at `data`,
// as far as the orientation goes: the first Orientation entry of IFD0, read as a 16-bit
// value; 0 when there is none. Entries are read in order and reading stops at the first
// one that does not fit in the data (OpenCV's ExifParsingError), keeping those before it;
// the entries OpenCV parses (strings, rationals) are checked as it reads them.
uint16_t ExifOrientation(const unsigned char* data, size_t size) {
  enum Format { kNone, kIntel, kMotorola };
  Format format = kNone;
  if (size >= 1 && !(size > 1 && data[0] != data[1]))
    format = data[0] == 'I' ? kIntel : data[0] == 'M' ? kMotorola : kNone;
  struct OutOfData {};
  const auto u16 = [&](size_t at) -> uint32_t {
    if (at + 1 >= size) throw OutOfData{};
    return format == kIntel ? data[at] | (data[at + 1] << 8)
                            : (data[at] << 8) | data[at + 1];
  };
  const auto u32 = [&](size_t at) -> uint32_t {
    if (at + 3 >= size) throw OutOfData{};
    const uint32_t b0 = data[at], b1 = data[at + 1], b2 = data[at + 2], b3 = data[at + 3];
    return format == kIntel ? b0 | (b1 << 8) | (b2 << 16) | (b3 << 24)
                            : (b0 << 24) | (b1 << 16) | (b2 << 8) | b3;
  };
  const auto rationals = [&](size_t entry,
                             int count) {  // `count` rationals where the entry points
    uint32_t at = u32(entry + 8);
    for (int i = 0; i < count; ++i, at += 8) {  // uint32_t, as OpenCV's offsets
      u32(at);
      u32(size_t{at} + 4);
    }
  };
  uint16_t orientation = 0;
  bool oriented = false;  // OpenCV keeps the first Orientation entry
  try {
    if (u16(2) != 0x002A) return 0;
    uint32_t offset = u32(4);
    const uint32_t entries = u16(offset);
    offset += 2;
    for (uint32_t i = 0; i < entries; ++i, offset += 12) {
      switch (u16(offset)) {
        case 0x010E:
        case 0x010F:
        case 0x0110:
        case 0x0131:
        case 0x0132:
        case 0x8298: {  // strings
          const size_t length = u32(size_t{offset} + 4);
          const size_t at =
              length > 4 ? u32(size_t{offset} + 8) : 8;  // (sic: 8 from the start)
          if (at > size || at + length > size) throw OutOfData{};
          break;
        }
        case 0x0112:  // Orientation
          if (oriented) {
            u16(size_t{offset} + 8);
          } else {
            orientation = static_cast<uint16_t>(u16(size_t{offset} + 8));
            oriented = true;
          }
          break;
        case 0x0128:
        case 0x0213:
          u16(size_t{offset} + 8);
          break;  // resolution unit, YCbCr positioning
        case 0x011A:
        case 0x011B:
          rationals(offset, 1);
          break;  // resolutions
        case 0x013E:
          rationals(offset, 2);
          break;  // white point
        case 0x013F:
        case 0x0214:
          rationals(offset, 6);
          break;  // primary chromaticities, reference black-white
        case 0x0211:
          rationals(offset, 3);
          break;  // YCbCr coefficients
        default:
          break;
      }
    }
  } catch (const OutOfData&) {
  }
  return orientation;
}

// cv::imdecode's ApplyExifOrientation (loadsave.cpp, ExifTransform) unless the flags
// say not to.
void ApplyExifOrientation(uint16_t orientation, int flags, cv::Mat* image) {
  if (flags == cv::IMREAD_UNCHANGED || (flags & cv::IMREAD_IGNORE_ORIENTATION) != 0)
    return;
  switch (orientation) {
    case 2:
      cv::flip(*image, *image, 1);
      break;
    case 3:
      cv::flip(*image, *image, -1);
      break;
    case 4:
      cv::flip(*image, *image, 0);
      break;
    case 5:
      cv::transpose(*image, *image);
      break;
    case 6:
      cv::transpose(*image, *image);
      cv::flip(*image, *image, 1);
      break;
    case 7:
      cv::transpose(*image, *image);
      cv::flip(*image, *image, -1);
      break;
    case 8:
      cv::transpose(*image, *image);
      cv::flip(*image, *image, 0);
      break;
    default:
      break;
  }
}

// cv::imdecode's own limits on a decoder's size (loadsave.cpp, validateInputImageSize).
bool WithinOpenCvLimits(uint64_t width, uint64_t height) {
  return width >= 1 && width <= (1u << 20) && height >= 1 && height <= (1u << 20) &&
         width * height <= (uint64_t{1} << 30);
}

// OpenCV's limits on decoded images, which environment variables change: with any of
// them set, OpenCV decides.
bool OpenCvImageLimitsChanged() {
  static const bool changed = std::getenv("OPENCV_IO_MAX_IMAGE_WIDTH") != nullptr ||
                              std::getenv("OPENCV_IO_MAX_IMAGE_HEIGHT") != nullptr ||
                              std::getenv("OPENCV_IO_MAX_IMAGE_PIXELS") != nullptr;
  return changed;
}

// ---------------------------------------------------------------------------------------
// JPEG with libjpeg, as OpenCV 4.6's JpegDecoder does it (modules/imgcodecs/src/
// grfmt_jpeg.cpp): the whole file in memory, default decompression parameters (DCT
// method, fancy upsampling), JCS_GRAYSCALE for grey, BGR for colour (OpenCV: RGB, then
// swapped; libjpeg-turbo's JCS_EXT_BGR gives the same pixels), four components (CMYK,
// Adobe's YCCK) read as CMYK and converted as OpenCV converts them, the first APP1
// segment read for its Exif orientation. A JPEG without Huffman tables (Motion JPEG) is
// decoded with the standard tables, which libjpeg-turbo supplies as OpenCV does. Unlike
// OpenCV, a warning (corrupt data) stops decoding: OpenCV prints it and may return a
// partly decoded image.

struct ErrorManager {
  jpeg_error_mgr pub;  // first: libjpeg sees a jpeg_error_mgr*
  std::jmp_buf jump;
  char corrupt[JMSG_LENGTH_MAX] = "";  // libjpeg's warning: the data is corrupt
};

[[noreturn]] void Abandon(j_common_ptr cinfo) {
  std::longjmp(reinterpret_cast<ErrorManager*>(cinfo->err)->jump, 1);
}

void ErrorExit(j_common_ptr cinfo) { Abandon(cinfo); }

void EmitMessage(j_common_ptr cinfo, int msg_level) {
  if (msg_level >= 0) return;
  // A warning: corrupt data. Said as flexvi's error, not printed (OpenCV's decoder would
  // print it on stderr and decode on).
  cinfo->err->format_message(cinfo, reinterpret_cast<ErrorManager*>(cinfo->err)->corrupt);
  Abandon(cinfo);
}

void OutputMessage(j_common_ptr) {}

void InitSource(j_decompress_ptr) {}

// The whole file is in the buffer from the start: asking for more means it ended early.
boolean FillInputBuffer(j_decompress_ptr cinfo) { Abandon(reinterpret_cast<j_common_ptr>(cinfo)); }

void SkipInputData(j_decompress_ptr cinfo, long num_bytes) {
  if (num_bytes <= 0) return;
  jpeg_source_mgr* src = cinfo->src;
  if (static_cast<unsigned long>(num_bytes) > src->bytes_in_buffer) Abandon(reinterpret_cast<j_common_ptr>(cinfo));
  src->next_input_byte += num_bytes;
  src->bytes_in_buffer -= static_cast<size_t>(num_bytes);
}

void TermSource(j_decompress_ptr) {}

// OpenCV's CMYK conversions (utils.cpp, icvCvt_CMYK2BGR_8u_C4C3R and
// icvCvt_CMYK2Gray_8u_C4C1R: cvtColor's grey weights in 14-bit fixed point).
void CmykToBgr(const unsigned char* cmyk, int width, unsigned char* bgr) {
  for (int i = 0; i < width; ++i, cmyk += 4, bgr += 3) {
    const int k = cmyk[3];
    bgr[2] = static_cast<unsigned char>(k - ((255 - cmyk[0]) * k >> 8));
    bgr[1] = static_cast<unsigned char>(k - ((255 - cmyk[1]) * k >> 8));
    bgr[0] = static_cast<unsigned char>(k - ((255 - cmyk[2]) * k >> 8));
  }
}

void CmykToGrey(const unsigned char* cmyk, int width, unsigned char* grey) {
  constexpr int kRed = 4899, kGreen = 9617, kBlue = (1 << 14) - kRed - kGreen;
  for (int i = 0; i < width; ++i, cmyk += 4) {
    const int k = cmyk[3];
    const int c = k - ((255 - cmyk[0]) * k >> 8), m = k - ((255 - cmyk[1]) * k >> 8),
              y = k - ((255 - cmyk[2]) * k >> 8);
    grey[i] =
        static_cast<unsigned char>((y * kBlue + m * kGreen + c * kRed + (1 << 13)) >> 14);
  }
}

// What an own decoder made of the bytes.
enum class Decoding { kDecoded, kCorrupt, kFailed, kNotOurs };

// Decodes into *image (allocated here) and *orientation (the Exif orientation, 0 for
// none). No object with a destructor lives in this frame: libjpeg's errors come back by
// longjmp.
Decoding DecodeJpegWithLibjpeg(const unsigned char* data, size_t size, int flags,
                               cv::Mat* image, uint16_t* orientation,
                               std::string* corrupt) {
  jpeg_decompress_struct cinfo;
  ErrorManager error;
  jpeg_source_mgr source;
  cinfo.err = jpeg_std_error(&error.pub);
  error.pub.error_exit = ErrorExit;
  error.pub.emit_message = EmitMessage;
  error.pub.output_message = OutputMessage;
  if (setjmp(error.jump) != 0) {
    jpeg_destroy_decompress(&cinfo);
    if (error.corrupt[0] == '\0') return Decoding::kFailed;
    *corrupt = error.corrupt;
    return Decoding::kCorrupt;
  }
  jpeg_create_decompress(&cinfo);
  source.next_input_byte = data;
  source.bytes_in_buffer = size;
  source.init_source = InitSource;
  source.fill_input_buffer = FillInputBuffer;
  source.skip_input_data = SkipInputData;
  source.resync_to_restart = jpeg_resync_to_restart;
  source.term_source = TermSource;
  cinfo.src = &source;
  jpeg_save_markers(&cinfo, JPEG_APP0 + 1, 0xFFFF);  // APP1 (Exif), whole, as OpenCV
  if (jpeg_read_header(&cinfo, TRUE) != JPEG_HEADER_OK)
    Abandon(reinterpret_cast<j_common_ptr>(&cinfo));
  const int type = OutputType(cinfo.num_components > 1 ? CV_8UC3 : CV_8UC1, flags);
  const bool colour = CV_MAT_CN(type) > 1, cmyk = cinfo.num_components == 4;
  if (cmyk) {
    cinfo.out_color_space = JCS_CMYK;
  } else {
    cinfo.out_color_space = colour ? JCS_EXT_BGR : JCS_GRAYSCALE;
  }
  jpeg_calc_output_dimensions(&cinfo);
  if (!WithinOpenCvLimits(cinfo.output_width, cinfo.output_height) ||
      cinfo.output_components != (cmyk     ? 4
                                  : colour ? 3
                                           : 1))
    Abandon(reinterpret_cast<j_common_ptr>(&cinfo));
  *orientation = 0;
  for (jpeg_saved_marker_ptr marker = cinfo.marker_list; marker != nullptr;
       marker = marker->next)
    if (marker->marker == JPEG_APP0 + 1) {  // the first: "Exif\0\0", then TIFF
      if (marker->data_length > 6)
        *orientation = ExifOrientation(marker->data + 6, marker->data_length - 6);
      break;
    }
  bool allocated = true;
  try {
    image->create(static_cast<int>(cinfo.output_height),
                  static_cast<int>(cinfo.output_width), type);
  } catch (...) {  // out of memory
    allocated = false;
  }
  if (!allocated) Abandon(reinterpret_cast<j_common_ptr>(&cinfo));
  jpeg_start_decompress(&cinfo);
  JSAMPARRAY cmyk_row =
      cmyk ? (*cinfo.mem->alloc_sarray)(reinterpret_cast<j_common_ptr>(&cinfo),
                                        JPOOL_IMAGE, cinfo.output_width * 4, 1)
           : nullptr;
  const int width = static_cast<int>(cinfo.output_width);
  while (cinfo.output_scanline < cinfo.output_height) {
    unsigned char* out =
        image->ptr<unsigned char>(static_cast<int>(cinfo.output_scanline));
    JSAMPROW row = cmyk ? cmyk_row[0] : out;
    if (jpeg_read_scanlines(&cinfo, &row, 1) != 1)
      Abandon(reinterpret_cast<j_common_ptr>(&cinfo));
    if (cmyk) colour ? CmykToBgr(row, width, out) : CmykToGrey(row, width, out);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return Decoding::kDecoded;
}

// ---------------------------------------------------------------------------------------
// PNG with libpng, as OpenCV 4.6's PngDecoder does it (grfmt_png.cpp): the same
// transformations for each colour type, bit depth and output type, the Exif orientation
// of an eXIf chunk before the image data. libpng's errors and warnings come to handlers
// here instead of its default ones, which print "libpng error: ..." on stderr: an error
// (a bad CRC in a critical chunk, truncated or corrupt image data) is flexvi's one line,
// a warning (a bad ancillary chunk, skipped) is silent, as the pixels are OpenCV's.

struct PngSource {
  const unsigned char* data;
  size_t size;
  size_t position = 0;
  char error[256] = "";  // libpng's error message
};

[[noreturn]] void PngError(png_structp png, png_const_charp message) {
  auto* source = static_cast<PngSource*>(png_get_error_ptr(png));
  std::snprintf(source->error, sizeof source->error, "%s", message ? message : "error");
  png_longjmp(png, 1);
}

void PngWarning(png_structp, png_const_charp) {}

void ReadPngBytes(png_structp png, png_bytep out, size_t count) {
  auto* source = static_cast<PngSource*>(png_get_io_ptr(png));
  if (count > source->size - source->position) png_error(png, "the file ends early");
  std::memcpy(out, source->data + source->position, count);
  source->position += count;
}

struct PngImage {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, colour_type = 0, decoder_type = 0;
  uint16_t orientation = 0;
};

// png_read_info and OpenCV's PngDecoder::readHeader. No object with a destructor lives in
// this frame (libpng's errors come back by longjmp), nor in the next one.
bool ReadPngHeader(png_structp png, png_infop info, PngImage* header) {
  if (setjmp(png_jmpbuf(png)) != 0) return false;
  png_read_info(png, info);
  png_get_IHDR(png, info, &header->width, &header->height, &header->bit_depth,
               &header->colour_type, nullptr, nullptr, nullptr);
  int channels = 1;
  if (header->colour_type == PNG_COLOR_TYPE_RGB ||
      header->colour_type == PNG_COLOR_TYPE_PALETTE) {
    png_bytep trans = nullptr;
    int num_trans = 0;
    png_color_16p trans_values = nullptr;
    png_get_tRNS(png, info, &trans, &num_trans, &trans_values);
    channels = num_trans > 0 ? 4 : 3;
  } else if (header->colour_type == PNG_COLOR_TYPE_GRAY_ALPHA ||
             header->colour_type == PNG_COLOR_TYPE_RGB_ALPHA) {
    channels = 4;
  }
  header->decoder_type = CV_MAKETYPE(header->bit_depth == 16 ? CV_16U : CV_8U, channels);
  png_uint_32 exif_size = 0;
  png_bytep exif = nullptr;
  if (png_get_valid(png, info, PNG_INFO_eXIf) != 0)
    png_get_eXIf_1(png, info, &exif_size, &exif);
  if (exif != nullptr && exif_size > 0)
    header->orientation = ExifOrientation(exif, exif_size);
  return true;
}

// OpenCV's PngDecoder::readData into *image (of the type cv::imdecode asks for).
bool ReadPngPixels(png_structp png, png_infop info, png_infop end, const PngImage& header,
                   png_bytepp rows, cv::Mat* image) {
  if (setjmp(png_jmpbuf(png)) != 0) return false;
  const bool colour = image->channels() > 1;
  if (image->depth() == CV_8U && header.bit_depth == 16) png_set_strip_16(png);
#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  else
    png_set_swap(png);  // 16-bit samples in the machine's order
#endif
  if (image->channels() < 4)
    png_set_strip_alpha(png);
  else
    png_set_tRNS_to_alpha(png);
  if (header.colour_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((header.colour_type & PNG_COLOR_MASK_COLOR) == 0 && header.bit_depth < 8)
    png_set_expand_gray_1_2_4_to_8(png);
  if ((header.colour_type & PNG_COLOR_MASK_COLOR) != 0 && colour)
    png_set_bgr(png);
  else if (colour)
    png_set_gray_to_rgb(png);
  else
    png_set_rgb_to_gray(png, 1, 0.299, 0.587);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  for (int y = 0; y < image->rows; ++y) rows[y] = image->ptr(y);
  png_read_image(png, rows);
  png_read_end(png, end);
  return true;
}

Decoding DecodePngWithLibpng(const unsigned char* data, size_t size, int flags,
                             cv::Mat* image, uint16_t* orientation,
                             std::string* corrupt) {
  PngSource source{data, size};
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &source, PngError, PngWarning);
  if (png == nullptr) return Decoding::kNotOurs;
  png_infop info = png_create_info_struct(png), end = png_create_info_struct(png);
  Decoding result = Decoding::kFailed;
  PngImage header;
  if (info != nullptr && end != nullptr) {
    png_set_read_fn(png, &source, ReadPngBytes);
    if (!ReadPngHeader(png, info, &header)) {
      result = Decoding::kCorrupt;
    } else if (WithinOpenCvLimits(header.width, header.height)) {
      try {
        image->create(static_cast<int>(header.height), static_cast<int>(header.width),
                      OutputType(header.decoder_type, flags));
        std::vector<png_bytep> rows(header.height);
        result = ReadPngPixels(png, info, end, header, rows.data(), image)
                     ? Decoding::kDecoded
                     : Decoding::kCorrupt;
      } catch (const std::bad_alloc&) {
        result = Decoding::kFailed;
      }
    }
  }
  png_destroy_read_struct(&png, &info, &end);
  if (result == Decoding::kCorrupt) *corrupt = source.error;
  *orientation = header.orientation;
  return result;
}

// The own decoder for the bytes' format: JPEG (FF D8 FF, as OpenCV picks its JPEG
// decoder) or PNG (its 8-byte signature); kNotOurs for other formats and flags, or
// with OpenCV's limits changed.
Decoding DecodeOwn(const std::string& bytes, int flags, cv::Mat* out,
                   std::string* corrupt) {
  const bool jpeg = bytes.size() >= 3 && bytes.compare(0, 3, "\xFF\xD8\xFF") == 0;
  const bool png = bytes.size() >= 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
  if ((!jpeg && !png) || !OwnFlags(flags) || OpenCvImageLimitsChanged() ||
      bytes.size() >= static_cast<size_t>(std::numeric_limits<int>::max()))
    return Decoding::kNotOurs;
  cv::Mat image;
  uint16_t orientation = 0;
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const Decoding result = jpeg ? DecodeJpegWithLibjpeg(data, bytes.size(), flags, &image,
                                                       &orientation, corrupt)
                               : DecodePngWithLibpng(data, bytes.size(), flags, &image,
                                                     &orientation, corrupt);
  if (result != Decoding::kDecoded) return result;
  ApplyExifOrientation(orientation, flags, &image);
  *out = image;
  return result;
}

}  // namespace

bool DecodeJpegDirectly(const std::string& bytes, int flags, cv::Mat* out,
                        std::string* corrupt) {
  if (bytes.size() < 3 || bytes.compare(0, 3, "\xFF\xD8\xFF") != 0) return false;
  std::string warning;
  const bool decoded = DecodeOwn(bytes, flags, out, &warning) == Decoding::kDecoded;
  if (corrupt) *corrupt = warning;
  return decoded;
}

cv::Mat DecodeImageBytes(const std::string& bytes, int flags) {
  cv::Mat image;
  std::string corrupt;
  if (DecodeOwn(bytes, flags, &image, &corrupt) == Decoding::kDecoded) return image;
  Require(bytes.size() < static_cast<size_t>(std::numeric_limits<int>::max()),
          "an image file of more than 2 GB cannot be decoded");
  return LoadImageCodecs().imdecode(
      cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), flags);
}

bool EncodeImage(const std::string& ext, const cv::Mat& image, std::vector<unsigned char>* buf,
                 const std::vector<int>& params) {
  return LoadImageCodecs().imencode(ext, image, *buf, params);
}

bool ImageCodecsLoaded() { return codecs_loaded; }

const char* ImageCodecsLibrary() { return FLEXVI_IMGCODECS_SONAME; }

void CheckImageComplete(const std::string& bytes, const std::string& file) {
  const auto byte = [&](size_t i) { return static_cast<unsigned char>(bytes[i]); };
  if (bytes.size() >= 4 && byte(0) == 0xFF && byte(1) == 0xD8) {
    // JPEG: the last scan (after the last start-of-scan marker FF DA) must be followed by
    // the end-of-image marker FF D9; entropy-coded data never holds FF DA or FF D9.
    // (FF DA cannot start at 0 or 1, which hold FF D8.) That is: the last of the two
    // markers is FF D9, and there is an FF DA. Searched from the end, where a complete
    // file has its FF D9 (rfind of FF DA read the whole scan back to front, byte by byte:
    // 4% of detecting an image).
    size_t i = bytes.size() - 1;
    while (i > 0 && !(byte(i - 1) == 0xFF && (byte(i) == 0xD9 || byte(i) == 0xDA))) {
      const void* ff = memrchr(bytes.data(), 0xFF, i - 1);  // an FF before i - 1
      i = ff ? static_cast<size_t>(static_cast<const char*>(ff) - bytes.data()) + 1 : 0;
    }
    const bool end = i > 0 && byte(i) == 0xD9 && bytes.find("\xFF\xDA") != std::string::npos;
    Require(end, "image " + Quote(file) + " is a truncated JPEG (no end-of-image marker): copy it again or remove it");
  } else if (bytes.size() >= 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) {
    Require(bytes.rfind("IEND") != std::string::npos,
            "image " + Quote(file) + " is a truncated PNG (no IEND chunk): copy it again or remove it");
  }
}

cv::Mat DecodeImage(const std::string& path, const std::string& bytes, int flags) {
  RequireImageSizeWithinLimit(path, bytes);
  CheckImageComplete(bytes, path);
  cv::Mat image;
  std::string corrupt;
  const Decoding own = DecodeOwn(bytes, flags, &image, &corrupt);
  const bool png = bytes.compare(0, 4, "\x89PNG") == 0;
  Require(own != Decoding::kCorrupt,
          "image " + Quote(path) + " holds corrupt " + (png ? "PNG" : "JPEG") +
              " data (" + Quote(corrupt, 120) + "): copy it again or remove it");
  if (own == Decoding::kNotOurs &&
      bytes.size() < static_cast<size_t>(std::numeric_limits<int>::max())) {
    const ImageCodecs& opencv = LoadImageCodecs();
    try {
      image = opencv.imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())), flags);
    } catch (const cv::Exception&) {
    }
  }
  if (image.empty() && (bytes.compare(0, 4, std::string("II*\0", 4)) == 0 || bytes.compare(0, 4, std::string("MM\0*", 4)) == 0 ||
                        bytes.compare(0, 4, std::string("II+\0", 4)) == 0 || bytes.compare(0, 4, std::string("MM\0+", 4)) == 0))
    // OpenCV converts a TIFF to grey or colour through libtiff's RGBA reader, which
    // refuses 32- and 64-bit samples (floating-point TIFFs among them).
    throw Error("cannot decode TIFF image " + Quote(path) +
                ": corrupt, or samples of more than 16 bits (floating-point, 32-bit), which OpenCV does not convert; "
                "save it as an 8- or 16-bit integer image");
  Require(!image.empty(), "cannot decode image " + Quote(path) + " (corrupt or not an image): remove it from the set");
  return image;
}

cv::Mat ReadImage(const std::string& path, int flags) { return DecodeImage(path, ReadImageFile(path), flags); }

}  // namespace flexvi
