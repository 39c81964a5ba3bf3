#include "core/map_io.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace vorex {
namespace {

namespace fs = std::filesystem;

// nav2_map_saver's defaults, also used here when a YAML leaves a threshold out.
constexpr double kDefaultOccupiedThresh = 0.65;
constexpr double kDefaultFreeThresh = 0.25;
// The free threshold SaveMap writes for trinary maps. nav2_map_saver writes 0.25, but then its
// own unknown grey 205 (p = 50/255 = 0.196) reloads as free; 0.196 (ROS 1 map_saver's value)
// keeps 254 free, 205 unknown and 0 occupied.
constexpr double kTrinarySaveFreeThresh = 0.196;
// Pixel values nav2_map_saver writes in trinary mode.
constexpr uint8_t kSavedFree = 254;
constexpr uint8_t kSavedOccupied = 0;
constexpr uint8_t kSavedUnknown = 205;

[[noreturn]] void FailFile(const fs::path& file, std::string_view message) {
  throw MapFileError(file.string() + ": " + std::string(message));
}

[[noreturn]] void FailField(const fs::path& file, std::string_view field,
                            std::string_view message) {
  throw MapFileError(file.string() + ": field '" + std::string(field) +
                     "': " + std::string(message));
}

// How a YAML value looks, for error messages: "'abc'", "a list of 2 items", "a mapping".
std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list of " + std::to_string(node.size()) + " items";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

// A finite number, or nullopt when "node" is not one.
std::optional<double> AsFiniteNumber(const YAML::Node& node) {
  if (!node.IsScalar()) return std::nullopt;
  try {
    const double value = node.as<double>();
    if (!std::isfinite(value)) return std::nullopt;
    return value;
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

const char* ModeName(MapMode mode) {
  switch (mode) {
    case MapMode::kScale:
      return "scale";
    case MapMode::kRaw:
      return "raw";
    case MapMode::kTrinary:
      break;
  }
  return "trinary";
}

// Shortest text that reads back as exactly "v".
std::string FormatNumber(double v) {
  if (v == 0.0) v = 0.0;  // no "-0"
  std::array<char, 32> buf;
  const auto result = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), result.ptr);
}

// The fields of a map YAML, validated.
struct MapYaml {
  fs::path image;  // resolved against the YAML's folder
  double resolution = 0.0;
  std::array<double, 3> origin{};  // x [m], y [m], yaw [rad]
  bool negate = false;
  double occupied_thresh = kDefaultOccupiedThresh;
  double free_thresh = kDefaultFreeThresh;
  MapMode mode = MapMode::kTrinary;
};

MapYaml ReadMapYaml(const fs::path& yaml_path) {
  std::error_code ec;
  if (!fs::exists(yaml_path, ec)) FailFile(yaml_path, "file does not exist");
  if (!fs::is_regular_file(yaml_path, ec)) FailFile(yaml_path, "not a regular file");
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(yaml_path.string());
  } catch (const YAML::BadFile&) {
    FailFile(yaml_path, "cannot open file");
  } catch (const YAML::ParserException& e) {
    FailFile(yaml_path, "YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                            ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  } catch (const YAML::Exception& e) {
    FailFile(yaml_path, "cannot parse YAML: " + e.msg);
  }
  if (doc.IsNull()) FailFile(yaml_path, "file is empty, expected a map description");
  if (!doc.IsMap()) FailFile(yaml_path, "expected a mapping of map fields, got " + Describe(doc));

  MapYaml yaml;
  const YAML::Node& root = doc;

  const YAML::Node image = root["image"];
  if (!image.IsDefined()) FailField(yaml_path, "image", "missing (required)");
  if (!image.IsScalar() || image.Scalar().empty()) {
    FailField(yaml_path, "image", "expected an image file name, got " + Describe(image));
  }
  yaml.image = fs::path(image.Scalar());
  if (yaml.image.is_relative()) yaml.image = yaml_path.parent_path() / yaml.image;

  const YAML::Node resolution = root["resolution"];
  if (!resolution.IsDefined()) FailField(yaml_path, "resolution", "missing (required)");
  const auto res = AsFiniteNumber(resolution);
  if (!res || *res <= 0.0) {
    FailField(yaml_path, "resolution",
              "expected a positive number [m/cell], got " + Describe(resolution));
  }
  yaml.resolution = *res;

  const YAML::Node origin = root["origin"];
  if (!origin.IsDefined()) FailField(yaml_path, "origin", "missing (required)");
  const std::string origin_expected = "expected a list of 3 numbers [x, y, yaw], got ";
  if (!origin.IsSequence() || origin.size() != 3) {
    FailField(yaml_path, "origin", origin_expected + Describe(origin));
  }
  for (size_t i = 0; i < 3; ++i) {
    const auto v = AsFiniteNumber(origin[i]);
    if (!v) {
      FailField(
          yaml_path, "origin",
          "item " + std::to_string(i + 1) + " must be a finite number, got " + Describe(origin[i]));
    }
    yaml.origin[i] = *v;
  }

  if (const YAML::Node negate = root["negate"]; negate.IsDefined()) {
    bool ok = false;
    if (negate.IsScalar()) {
      try {
        const int n = negate.as<int>();
        ok = n == 0 || n == 1;
        yaml.negate = n == 1;
      } catch (const YAML::Exception&) {
        try {
          yaml.negate = negate.as<bool>();
          ok = true;
        } catch (const YAML::Exception&) {
        }
      }
    }
    if (!ok)
      FailField(yaml_path, "negate", "expected 0, 1, true or false, got " + Describe(negate));
  }

  const auto read_threshold = [&](const char* key, double fallback) {
    const YAML::Node node = root[key];
    if (!node.IsDefined()) return fallback;
    const auto v = AsFiniteNumber(node);
    if (!v || *v < 0.0 || *v > 1.0) {
      FailField(yaml_path, key, "expected a number in [0, 1], got " + Describe(node));
    }
    return *v;
  };
  yaml.occupied_thresh = read_threshold("occupied_thresh", kDefaultOccupiedThresh);
  yaml.free_thresh = read_threshold("free_thresh", kDefaultFreeThresh);
  if (yaml.free_thresh >= yaml.occupied_thresh) {
    FailField(yaml_path, "free_thresh",
              "must be below occupied_thresh (" + FormatNumber(yaml.occupied_thresh) + "), got " +
                  FormatNumber(yaml.free_thresh));
  }

  if (const YAML::Node mode = root["mode"]; mode.IsDefined()) {
    std::string name = mode.IsScalar() ? mode.Scalar() : "";
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (name == "trinary") {
      yaml.mode = MapMode::kTrinary;
    } else if (name == "scale") {
      yaml.mode = MapMode::kScale;
    } else if (name == "raw") {
      yaml.mode = MapMode::kRaw;
    } else {
      FailField(yaml_path, "mode", "expected trinary, scale or raw, got " + Describe(mode));
    }
  }
  return yaml;
}

// Whether the file starts as a netpbm (P1-P7: PBM, PGM, PPM, PAM), PNG, BMP or JPEG image does.
bool HasMapImageSignature(const fs::path& path) {
  std::array<char, 8> head{};
  std::ifstream in(path, std::ios::binary);
  in.read(head.data(), head.size());
  const std::string_view h(head.data(), static_cast<size_t>(in.gcount()));
  const bool netpbm = h.size() >= 2 && h[0] == 'P' && h[1] >= '1' && h[1] <= '7';
  const bool png = h.size() >= 8 && h == std::string_view("\x89PNG\r\n\x1a\n", 8);
  const bool bmp = h.size() >= 2 && h.substr(0, 2) == "BM";
  const bool jpeg = h.size() >= 3 && h.substr(0, 3) == std::string_view("\xff\xd8\xff", 3);
  return netpbm || png || bmp || jpeg;
}

// Reads the image named by the YAML; any failure names the YAML's 'image' field.
cv::Mat ReadImage(const fs::path& yaml_path, const fs::path& image_path) {
  const std::string quoted = "'" + image_path.string() + "'";
  std::error_code ec;
  if (!fs::exists(image_path, ec)) FailField(yaml_path, "image", quoted + " does not exist");
  if (!fs::is_regular_file(image_path, ec)) {
    FailField(yaml_path, "image", quoted + " is not a regular file");
  }
  if (fs::file_size(image_path, ec) == 0) FailField(yaml_path, "image", quoted + " is empty");
  // Only the formats map files come in reach OpenCV's decoders: some of the others it links
  // (DICOM's, for one) abort the process on a malformed file instead of failing.
  if (!HasMapImageSignature(image_path)) {
    FailField(yaml_path, "image",
              quoted + " is not a PGM, PPM, PBM, PAM, PNG, BMP or JPEG image (by its first bytes)");
  }
  cv::Mat image;
  try {
    image = cv::imread(image_path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    FailField(yaml_path, "image", quoted + " cannot be decoded: " + e.what());
  }
  if (image.empty() || image.rows <= 0 || image.cols <= 0) {
    FailField(yaml_path, "image", quoted + " cannot be read as an image");
  }
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    FailField(yaml_path, "image", quoted + " has an unsupported pixel depth (need 8 or 16 bit)");
  }
  if (image.channels() < 1 || image.channels() > 4) {
    FailField(yaml_path, "image", quoted + " has an unsupported number of channels");
  }
  return image;
}

// One pixel as nav2_map_server sees it: the mean of its colour channels and its opacity, both
// on [0, 1] (alpha 1 = opaque; 1 when the image has no alpha channel).
struct Pixel {
  double shade;
  double alpha;
};

template <typename T>
Pixel PixelAt(const cv::Mat& image, int row, int col, double max_value) {
  const T* p = image.ptr<T>(row) + static_cast<ptrdiff_t>(col) * image.channels();
  switch (image.channels()) {
    case 1:
      return {p[0] / max_value, 1.0};
    case 2:  // grey + alpha
      return {p[0] / max_value, p[1] / max_value};
    case 3:
      return {(static_cast<double>(p[0]) + p[1] + p[2]) / 3.0 / max_value, 1.0};
    default:  // BGRA
      return {(static_cast<double>(p[0]) + p[1] + p[2]) / 3.0 / max_value, p[3] / max_value};
  }
}

// The occupancy value of one pixel under nav2_map_server's rules for "yaml.mode".
int8_t OccupancyOf(Pixel px, bool has_alpha, const MapYaml& yaml) {
  switch (yaml.mode) {
    case MapMode::kTrinary: {
      // nav2 averages the opacity in with the colour channels in trinary mode.
      const double shade = has_alpha ? (3.0 * px.shade + px.alpha) / 4.0 : px.shade;
      const double occ = yaml.negate ? shade : 1.0 - shade;
      if (yaml.occupied_thresh < occ) return kOccupied;
      if (occ < yaml.free_thresh) return kFree;
      return kUnknown;
    }
    case MapMode::kScale: {
      if (px.alpha < 1.0) return kUnknown;
      const double occ = yaml.negate ? px.shade : 1.0 - px.shade;
      if (yaml.occupied_thresh < occ) return kOccupied;
      if (occ < yaml.free_thresh) return kFree;
      return static_cast<int8_t>(
          std::rint((occ - yaml.free_thresh) / (yaml.occupied_thresh - yaml.free_thresh) * 100.0));
    }
    case MapMode::kRaw: {
      // The 8-bit value itself (negate and alpha do not apply); out of [0, 100] is unknown.
      const double value = std::round(px.shade * 255.0);
      if (value >= 0.0 && value <= 100.0) return static_cast<int8_t>(value);
      return kUnknown;
    }
  }
  return kUnknown;
}

// Writes "bytes" to "path" through a temporary file beside it, so a failed write never leaves
// a truncated file in place of a good one.
void WriteFileAtomically(const fs::path& path, const std::vector<uchar>& bytes) {
  fs::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) FailFile(path, "cannot open for writing");
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      FailFile(path, "write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    FailFile(path, "cannot replace file: " + ec.message());
  }
}

// The image nav2_map_saver would write for "grid" in "mode", top row first: 8-bit grey for
// trinary and raw, 8-bit BGRA for scale (unknown is transparent).
cv::Mat RenderImage(const OccupancyGrid& grid, MapMode mode) {
  const int width = grid.geometry().width(), height = grid.geometry().height();
  const int free_max = static_cast<int>(std::rint(kDefaultFreeThresh * 100.0));
  const int occupied_min = static_cast<int>(std::rint(kDefaultOccupiedThresh * 100.0));
  cv::Mat image(height, width, mode == MapMode::kScale ? CV_8UC4 : CV_8UC1);
  for (int row = 0; row < height; ++row) {
    uchar* out = image.ptr<uchar>(row);
    const int y = height - 1 - row;
    for (int x = 0; x < width; ++x) {
      const int v = grid.At({x, y});
      const bool known = v >= 0 && v <= 100;
      switch (mode) {
        case MapMode::kTrinary:
          out[x] = !known              ? kSavedUnknown
                   : v <= free_max     ? kSavedFree
                   : v >= occupied_min ? kSavedOccupied
                                       : kSavedUnknown;
          break;
        case MapMode::kScale: {
          const uchar grey =
              known ? static_cast<uchar>(std::rint((100 - v) * 255.0 / 100.0)) : uchar{128};
          uchar* bgra = out + 4 * x;
          bgra[0] = bgra[1] = bgra[2] = grey;
          bgra[3] = known ? 255 : 0;
          break;
        }
        case MapMode::kRaw:
          out[x] = known ? static_cast<uchar>(v) : uchar{255};
          break;
      }
    }
  }
  return image;
}

// The image as a binary PGM (P5) file.
std::vector<uchar> EncodePgm(const cv::Mat& image) {
  const std::string header =
      "P5\n" + std::to_string(image.cols) + " " + std::to_string(image.rows) + "\n255\n";
  std::vector<uchar> bytes(header.begin(), header.end());
  bytes.reserve(header.size() + image.total());
  for (int row = 0; row < image.rows; ++row) {
    const uchar* p = image.ptr<uchar>(row);
    bytes.insert(bytes.end(), p, p + image.cols);
  }
  return bytes;
}

}  // namespace

MapFile LoadMap(const fs::path& yaml_path) {
  const MapYaml yaml = ReadMapYaml(yaml_path);
  const cv::Mat image = ReadImage(yaml_path, yaml.image);
  const bool has_alpha = image.channels() == 2 || image.channels() == 4;
  const bool wide = image.depth() == CV_16U;
  const double max_value = wide ? 65535.0 : 255.0;

  const GridGeometry geometry(yaml.resolution, {yaml.origin[0], yaml.origin[1]},
                              {image.cols, image.rows});
  OccupancyGrid grid(geometry, kUnknown);
  std::vector<int8_t>& data = grid.mutable_data();
  for (int row = 0; row < image.rows; ++row) {
    // Image row 0 is the top of the picture; grid row 0 is the bottom.
    int8_t* out = data.data() + geometry.IndexOf({0, image.rows - 1 - row});
    for (int col = 0; col < image.cols; ++col) {
      const Pixel px = wide ? PixelAt<uint16_t>(image, row, col, max_value)
                            : PixelAt<uint8_t>(image, row, col, max_value);
      out[col] = OccupancyOf(px, has_alpha, yaml);
    }
  }
  return MapFile{std::move(grid), yaml.mode, yaml.origin[2]};
}

void SaveMap(const OccupancyGrid& grid, const fs::path& yaml_path, MapMode mode) {
  const GridGeometry& g = grid.geometry();
  if (g.width() <= 0 || g.height() <= 0) FailFile(yaml_path, "cannot save an empty grid");
  if (static_cast<int64_t>(grid.data().size()) != g.cell_count()) {
    FailFile(yaml_path, "grid data does not match its geometry");
  }
  if (yaml_path.filename().empty()) FailFile(yaml_path, "not a file name");

  fs::path image_path = yaml_path;
  image_path.replace_extension(mode == MapMode::kScale ? ".png" : ".pgm");
  if (image_path == yaml_path) FailFile(yaml_path, "the YAML would overwrite its own image");
  const cv::Mat image = RenderImage(grid, mode);
  std::vector<uchar> bytes;
  if (mode == MapMode::kScale) {
    try {
      if (!cv::imencode(".png", image, bytes)) FailFile(image_path, "PNG encoding failed");
    } catch (const cv::Exception& e) {
      FailFile(image_path, std::string("PNG encoding failed: ") + e.what());
    }
  } else {
    bytes = EncodePgm(image);
  }
  WriteFileAtomically(image_path, bytes);

  const double free_thresh =
      mode == MapMode::kTrinary ? kTrinarySaveFreeThresh : kDefaultFreeThresh;
  YAML::Emitter image_name;  // quotes the name if YAML needs it to
  image_name << image_path.filename().string();
  const std::string text =
      "image: " + std::string(image_name.c_str()) + "\n" + "mode: " + ModeName(mode) + "\n" +
      "resolution: " + FormatNumber(g.resolution()) + "\n" + "origin: [" +
      FormatNumber(g.origin().x) + ", " + FormatNumber(g.origin().y) + ", 0]\n" + "negate: 0\n" +
      "occupied_thresh: " + FormatNumber(kDefaultOccupiedThresh) + "\n" +
      "free_thresh: " + FormatNumber(free_thresh) + "\n";
  WriteFileAtomically(yaml_path, std::vector<uchar>(text.begin(), text.end()));
}

}  // namespace vorex
