// libFuzzer target: core/map_io.h LoadMap, a ROS map_server map (YAML + image) from a file an
// operator was handed.
//
// Input: the YAML text, a NUL byte, then the image bytes (seeds: crops of the Nav2 maps in
// ../shared/maps/nav2 saved in the three modes, and their YAML). LoadMap reads files, so each
// input is written to map.yaml and map.pgm in a private folder (on /dev/shm when there is one);
// the seeds' YAML names map.pgm. LoadMap must return a grid that matches its geometry and
// holds only -1..100, or throw MapFileError naming the YAML: no other exception, no crash.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core/utils/logger.hpp>
#include <string>
#include <string_view>

#include "core/map_io.h"
#include "fuzz/fuzz_check.h"

namespace {

namespace fs = std::filesystem;

// The folder for this process's map files, removed at exit.
class MapFolder {
 public:
  MapFolder() {
    std::error_code ec;
    const fs::path base =
        fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    path_ = base / ("vorex-map-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(path_);
  }
  ~MapFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void WriteFile(const fs::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  VOREX_FUZZ_CHECK(static_cast<bool>(out), "cannot write the fuzz input file");
}

}  // namespace

// OpenCV logs every image its decoders refuse; the target checks results, not logs.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const MapFolder folder;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const size_t nul = input.find('\0');
  const std::string_view yaml = input.substr(0, nul);
  const std::string_view image = nul == std::string_view::npos ? "" : input.substr(nul + 1);
  const fs::path yaml_path = folder.path() / "map.yaml";
  WriteFile(yaml_path, yaml);
  WriteFile(folder.path() / "map.pgm", image);

  try {
    const vorex::MapFile map = vorex::LoadMap(yaml_path);
    const vorex::GridGeometry& g = map.grid.geometry();
    VOREX_FUZZ_CHECK(g.width() > 0 && g.height() > 0, "a loaded map without cells");
    VOREX_FUZZ_CHECK(g.resolution() > 0.0, "a loaded map without a positive resolution");
    VOREX_FUZZ_CHECK(static_cast<int64_t>(map.grid.data().size()) == g.cell_count(),
                     "grid data does not match its geometry");
    for (const int8_t v : map.grid.data()) {
      VOREX_FUZZ_CHECK(v >= -1 && v <= 100, "an occupancy value out of -1..100");
    }
  } catch (const vorex::MapFileError& e) {
    const std::string what = e.what();
    VOREX_FUZZ_CHECK(what.find("map.yaml") != std::string::npos,
                     "a map error that does not name the YAML");
  }
  return 0;
}
