#include "scenelabel/io/image_io.h"

#include <png.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

std::vector<unsigned char> ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path.string(), "", fs::exists(path) ? "cannot be read" : "file not found");
  return std::vector<unsigned char>((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
}

cv::Mat Decode(const fs::path& path, int flags, const char* what) {
  const std::vector<unsigned char> bytes = ReadBytes(path);
  cv::Mat image;
  if (!bytes.empty()) image = cv::imdecode(bytes, flags);
  if (image.empty()) {
    throw InputError(
        path.string(), "",
        std::string("expected ") + what + ", got a file that does not decode (corrupt or empty)");
  }
  return image;
}

void CheckSize(const fs::path& path, const cv::Mat& image, int width, int height) {
  if ((width > 0 && image.cols != width) || (height > 0 && image.rows != height)) {
    throw InputError(path.string(), "",
                     "expected a " + std::to_string(width) + "x" + std::to_string(height) +
                         " image, got " + std::to_string(image.cols) + "x" +
                         std::to_string(image.rows));
  }
}

}  // namespace

cv::Mat ReadDepthPng(const fs::path& path, int width, int height) {
  cv::Mat depth = Decode(path, cv::IMREAD_UNCHANGED, "a 16-bit depth PNG");
  if (depth.type() != CV_16UC1) {
    throw InputError(path.string(), "",
                     "expected a single-channel 16-bit depth image, got " +
                         std::to_string(depth.channels()) + " channel(s) of " +
                         std::to_string(8 * depth.elemSize1()) + " bits");
  }
  CheckSize(path, depth, width, height);
  return depth;
}

cv::Mat ReadGrayPng(const fs::path& path, int width, int height) {
  cv::Mat image = Decode(path, cv::IMREAD_UNCHANGED, "an 8-bit PNG");
  if (image.type() != CV_8UC1) {
    throw InputError(path.string(), "", "expected a single-channel 8-bit image");
  }
  CheckSize(path, image, width, height);
  return image;
}

cv::Mat ReadColorImage(const fs::path& path, int width, int height) {
  cv::Mat image = Decode(path, cv::IMREAD_COLOR, "a colour image");
  CheckSize(path, image, width, height);
  return image;
}

cv::Mat ReadColorImageReduced(const fs::path& path, int reduction, int width, int height) {
  int flags = cv::IMREAD_COLOR;
  if (reduction == 2)
    flags = cv::IMREAD_REDUCED_COLOR_2;
  else if (reduction == 4)
    flags = cv::IMREAD_REDUCED_COLOR_4;
  else if (reduction == 8)
    flags = cv::IMREAD_REDUCED_COLOR_8;
  else if (reduction != 1)
    throw InputError("reduction", "", "expected 1, 2, 4 or 8");
  cv::Mat image = Decode(path, flags, "a colour image");
  if (width > 0 && height > 0) {
    // OpenCV rounds reduced sizes up.
    CheckSize(path, image, (width + reduction - 1) / reduction,
              (height + reduction - 1) / reduction);
  }
  return image;
}

cv::Size ReadImageSize(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path.string(), "", fs::exists(path) ? "cannot be read" : "file not found");
  unsigned char head[32] = {};
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  if (in.gcount() >= 24 && head[0] == 0x89 && head[1] == 'P' && head[2] == 'N' && head[3] == 'G') {
    const int w = (head[16] << 24) | (head[17] << 16) | (head[18] << 8) | head[19];
    const int h = (head[20] << 24) | (head[21] << 16) | (head[22] << 8) | head[23];
    return {w, h};
  }
  if (in.gcount() >= 2 && head[0] == 0xFF && head[1] == 0xD8) {
    // Walk JPEG markers to the first start-of-frame.
    in.clear();
    in.seekg(2);
    while (in) {
      unsigned char marker[4];
      if (!in.read(reinterpret_cast<char*>(marker), 4)) break;
      if (marker[0] != 0xFF) break;
      const int length = (marker[2] << 8) | marker[3];
      const unsigned char type = marker[1];
      if ((type >= 0xC0 && type <= 0xCF) && type != 0xC4 && type != 0xC8 && type != 0xCC) {
        unsigned char sof[5];
        if (!in.read(reinterpret_cast<char*>(sof), 5)) break;
        return {(sof[3] << 8) | sof[4], (sof[1] << 8) | sof[2]};
      }
      in.seekg(length - 2, std::ios::cur);
    }
  }
  // Other formats: decode.
  const cv::Mat image = Decode(path, cv::IMREAD_UNCHANGED, "an image");
  return image.size();
}

std::vector<unsigned char> EncodeJpeg(const cv::Mat& bgr, int quality) {
  std::vector<unsigned char> bytes;
  SL_CHECK(cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, quality}));
  return bytes;
}

void WriteBytes(const fs::path& path, const std::vector<unsigned char>& bytes) {
  WriteTextFile(path, std::string(bytes.begin(), bytes.end()));
}

void WritePng(const fs::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  SL_CHECK(cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1}));
  WriteBytes(path, bytes);
}

void WriteLabelPng(const fs::path& path, const cv::Mat& image) {
  // libpng directly: OpenCV's encoder lets libpng try every row filter, which costs more than
  // the compression itself on label images; the "sub" filter (flat runs become zeros) plus zlib's
  // RLE strategy suits them.
  SL_CHECK(image.type() == CV_8UC1 || image.type() == CV_16UC1);
  // (Everything with a destructor exists before setjmp: libpng's errors longjmp back to it.)
  std::vector<png_bytep> rows(static_cast<size_t>(image.rows));
  for (int r = 0; r < image.rows; ++r) rows[r] = const_cast<png_bytep>(image.ptr<uint8_t>(r));
  FILE* file = std::fopen(path.c_str(), "wb");
  if (!file)
    throw InputError(path.string(), "", std::string("cannot be written: ") + std::strerror(errno));
  errno = 0;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    const std::string why = errno != 0 ? std::strerror(errno) : "libpng error";
    std::fclose(file);
    throw InputError(path.string(), "", "cannot be written as PNG: " + why);
  }
  png_init_io(png, file);
  const int depth = image.type() == CV_16UC1 ? 16 : 8;
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.cols),
               static_cast<png_uint_32>(image.rows), depth, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_set_compression_level(png, 1);
  png_set_compression_strategy(png, 3);  // Z_RLE
  png_write_info(png, info);
  if (depth == 16) png_set_swap(png);  // PNG stores big-endian samples
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(file) != 0)
    throw InputError(path.string(), "", std::string("cannot be written: ") + std::strerror(errno));
}

void WriteJpeg(const fs::path& path, const cv::Mat& bgr, int quality) {
  WriteBytes(path, EncodeJpeg(bgr, quality));
}

namespace {

// What an .npy header says: the element type (<f4, <f8 or <u2), the 2D shape and where the data
// begins.
struct NpyHeader {
  size_t element_bytes = 0;
  int rows = 0, cols = 0;
  size_t data_start = 0;
};

// The header's text (the Python dict literal) after the magic and the header length.
std::string NpyHeaderText(const std::vector<unsigned char>& bytes, const std::string& p,
                          size_t* data_start) {
  if (bytes.size() < 10 || std::string(bytes.begin() + 1, bytes.begin() + 6) != "NUMPY") {
    throw InputError(p, "", "expected a .npy file (magic '\\x93NUMPY')");
  }
  const int major = bytes[6];
  size_t header_len = 0;
  size_t offset = 0;
  if (major == 1) {
    header_len = bytes[8] | (bytes[9] << 8);
    offset = 10;
  } else {
    if (bytes.size() < 12) throw InputError(p, "", "expected a .npy header, file is truncated");
    header_len =
        bytes[8] | (bytes[9] << 8) | (bytes[10] << 16) | (static_cast<size_t>(bytes[11]) << 24);
    offset = 12;
  }
  if (offset + header_len > bytes.size()) throw InputError(p, "", "truncated .npy header");
  *data_start = offset + header_len;
  return std::string(bytes.begin() + offset, bytes.begin() + offset + header_len);
}

NpyHeader ParseNpyHeader(const std::vector<unsigned char>& bytes, const std::string& p) {
  NpyHeader out;
  const std::string header = NpyHeaderText(bytes, p, &out.data_start);
  auto value_of = [&](const std::string& key) {
    const size_t k = header.find("'" + key + "'");
    if (k == std::string::npos) throw InputError(p, "header", "missing '" + key + "'");
    const size_t colon = header.find(':', k);
    return header.substr(colon + 1);
  };
  const std::string descr_text = value_of("descr");
  const size_t q1 = descr_text.find('\'');
  const size_t q2 = descr_text.find('\'', q1 + 1);
  const std::string descr = descr_text.substr(q1 + 1, q2 - q1 - 1);
  if (Trim(value_of("fortran_order")).substr(0, 4) != "Fals") {
    throw InputError(p, "header", "expected C order (fortran_order False)");
  }
  const std::string shape_text = value_of("shape");
  const size_t open = shape_text.find('(');
  const size_t close = shape_text.find(')');
  const std::vector<std::string> dims =
      SplitFields(shape_text.substr(open + 1, close - open - 1), ',');
  std::vector<long long> shape;
  for (const std::string& d : dims) {
    if (d.empty()) continue;
    const auto v = ParseInt(d);
    // A depth map is at most 100000 pixels a side: larger shapes overflowed the size check
    // in ReadNpyDepth (found by fuzzing) and would have read past the data.
    if (!v || *v <= 0 || *v > 100000)
      throw InputError(p, "header", "bad shape '" + shape_text + "'");
    shape.push_back(*v);
  }
  if (shape.size() != 2) throw InputError(p, "header", "expected a 2D depth array");
  out.rows = static_cast<int>(shape[0]);
  out.cols = static_cast<int>(shape[1]);
  if (descr == "<f4")
    out.element_bytes = 4;
  else if (descr == "<f8")
    out.element_bytes = 8;
  else if (descr == "<u2")
    out.element_bytes = 2;
  else
    throw InputError(p, "header", "expected dtype <f4, <f8 or <u2, got " + descr);
  return out;
}

// Element i of the data in millimetres: <u2 is millimetres, <f4 and <f8 are metres.
double NpyMillimetres(const unsigned char* data, size_t element_bytes, size_t i) {
  if (element_bytes == 2) {
    uint16_t v;
    std::memcpy(&v, data + 2 * i, 2);
    return v;
  }
  if (element_bytes == 4) {
    float v;
    std::memcpy(&v, data + 4 * i, 4);
    return 1000.0 * v;
  }
  double v;
  std::memcpy(&v, data + 8 * i, 8);
  return 1000.0 * v;
}

}  // namespace

cv::Mat ReadNpyDepth(const fs::path& path) {
  const std::vector<unsigned char> bytes = ReadBytes(path);
  const std::string p = path.string();
  const NpyHeader h = ParseNpyHeader(bytes, p);
  const size_t values = static_cast<size_t>(h.rows) * static_cast<size_t>(h.cols);
  if (h.data_start + h.element_bytes * values > bytes.size()) {
    throw InputError(p, "", "expected " + std::to_string(values) + " values, file is truncated");
  }
  cv::Mat depth_mm(h.rows, h.cols, CV_16UC1);
  const unsigned char* data = bytes.data() + h.data_start;
  for (int r = 0; r < h.rows; ++r) {
    for (int c = 0; c < h.cols; ++c) {
      const double mm = NpyMillimetres(data, h.element_bytes, static_cast<size_t>(r) * h.cols + c);
      depth_mm.at<uint16_t>(r, c) =
          std::isfinite(mm) && mm > 0 && mm < 65535 ? static_cast<uint16_t>(std::lround(mm)) : 0;
    }
  }
  return depth_mm;
}

}  // namespace scenelabel
