#include "flexvi/image/image_codec.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <csetjmp>
#include <cstdio>  // jpeglib.h needs FILE and size_t declared first
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>

extern "C" {
#include <jpeglib.h>
}
// Declarations only (the types of cv::imdecode and cv::imencode, the IMREAD_* flags):
// nothing of libopencv_imgcodecs is linked.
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
// JPEG with libjpeg, as OpenCV 4.6's JpegDecoder does it (modules/imgcodecs/src/
// grfmt_jpeg.cpp): the whole file in memory, default decompression parameters (DCT method,
// fancy upsampling), JCS_GRAYSCALE for grey, BGR for colour (OpenCV: RGB, then swapped;
// libjpeg-turbo's JCS_EXT_BGR gives the same pixels). Whatever would make OpenCV do more
// than that returns false, and OpenCV decodes the file: an error or a warning (OpenCV
// prints it and may return a partly decoded image), running out of data (OpenCV's source
// suspends and it copies stale rows), four components (CMYK, converted by OpenCV), a
// JPEG without Huffman tables (Motion JPEG: OpenCV supplies its own), an APP1 segment
// (OpenCV applies its Exif orientation).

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

// OpenCV's limits on decoded images, which environment variables change: with any of
// them set, OpenCV decides.
bool OpenCvImageLimitsChanged() {
  static const bool changed = std::getenv("OPENCV_IO_MAX_IMAGE_WIDTH") != nullptr ||
                              std::getenv("OPENCV_IO_MAX_IMAGE_HEIGHT") != nullptr ||
                              std::getenv("OPENCV_IO_MAX_IMAGE_PIXELS") != nullptr;
  return changed;
}

// Decodes into *image (allocated here). No object with a destructor lives in this frame:
// libjpeg's errors come back by longjmp.
bool DecodeJpegWithLibjpeg(const unsigned char* data, size_t size, bool colour, cv::Mat* image,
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
    if (corrupt) *corrupt = error.corrupt;
    return false;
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
  jpeg_save_markers(&cinfo, JPEG_APP0 + 1, 1);  // APP1 segments listed (their first byte kept)
  bool ours = jpeg_read_header(&cinfo, TRUE) == JPEG_HEADER_OK &&
              (cinfo.num_components == 1 || cinfo.num_components == 3) && cinfo.marker_list == nullptr &&
              !(cinfo.ac_huff_tbl_ptrs[0] == nullptr && cinfo.ac_huff_tbl_ptrs[1] == nullptr &&
                cinfo.dc_huff_tbl_ptrs[0] == nullptr && cinfo.dc_huff_tbl_ptrs[1] == nullptr);
  if (ours) {
    cinfo.out_color_space = colour ? JCS_EXT_BGR : JCS_GRAYSCALE;
    jpeg_calc_output_dimensions(&cinfo);
    // cv::imdecode's own limits (loadsave.cpp, validateInputImageSize).
    ours = cinfo.output_width >= 1 && cinfo.output_width <= (1u << 20) && cinfo.output_height >= 1 &&
           cinfo.output_height <= (1u << 20) &&
           static_cast<uint64_t>(cinfo.output_width) * cinfo.output_height <= (uint64_t{1} << 30) &&
           cinfo.output_components == (colour ? 3 : 1);
  }
  if (ours) {
    try {
      image->create(static_cast<int>(cinfo.output_height), static_cast<int>(cinfo.output_width),
                    colour ? CV_8UC3 : CV_8UC1);
    } catch (...) {  // out of memory: OpenCV's answer
      ours = false;
    }
  }
  if (ours) ours = jpeg_start_decompress(&cinfo) == TRUE;
  while (ours && cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW rows[4];
    const JDIMENSION first = cinfo.output_scanline;
    const JDIMENSION count = std::min<JDIMENSION>(4, cinfo.output_height - first);
    for (JDIMENSION k = 0; k < count; ++k) rows[k] = image->ptr<unsigned char>(static_cast<int>(first + k));
    ours = jpeg_read_scanlines(&cinfo, rows, count) > 0;
  }
  if (ours) ours = jpeg_finish_decompress(&cinfo) == TRUE;
  jpeg_destroy_decompress(&cinfo);
  return ours;
}

}  // namespace

bool DecodeJpegDirectly(const std::string& bytes, int flags, cv::Mat* out, std::string* corrupt) {
  if (flags != cv::IMREAD_GRAYSCALE && flags != cv::IMREAD_COLOR) return false;
  // OpenCV picks its decoder by the first bytes; FF D8 FF is its JPEG decoder's.
  if (bytes.size() < 3 || bytes.compare(0, 3, "\xFF\xD8\xFF") != 0) return false;
  if (bytes.size() >= static_cast<size_t>(std::numeric_limits<int>::max()) || OpenCvImageLimitsChanged())
    return false;
  cv::Mat image;
  if (!DecodeJpegWithLibjpeg(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(),
                             flags == cv::IMREAD_COLOR, &image, corrupt))
    return false;
  *out = image;
  return true;
}

cv::Mat DecodeImageBytes(const std::string& bytes, int flags) {
  cv::Mat image;
  if (DecodeJpegDirectly(bytes, flags, &image)) return image;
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
  const bool direct = DecodeJpegDirectly(bytes, flags, &image, &corrupt);
  Require(corrupt.empty(), "image " + Quote(path) + " holds corrupt JPEG data (" + Quote(corrupt, 120) +
                               "): copy it again or remove it");
  if (!direct && bytes.size() < static_cast<size_t>(std::numeric_limits<int>::max())) {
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
