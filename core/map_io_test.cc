#include "core/map_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace vorex {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// ---- Helpers -------------------------------------------------------------------------------

// The folder of the real nav2 maps: $VOREX_SOURCE_DIR/../shared/maps/nav2.
fs::path Nav2MapsDir() {
  const char* source = std::getenv("VOREX_SOURCE_DIR");
  return fs::path(source != nullptr ? source : ".") / ".." / "shared" / "maps" / "nav2";
}

// A binary PGM read independently of map_io: width, height and pixels, top row first.
struct RawPgm {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;
  uint8_t At(int col, int row) const { return pixels[static_cast<size_t>(row) * width + col]; }
};

RawPgm ReadRawPgm(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  in >> magic;
  EXPECT_EQ(magic, "P5") << path;
  int values[3] = {0, 0, 0};
  for (int& v : values) {
    in >> std::ws;
    while (in.peek() == '#') {
      std::string comment;
      std::getline(in, comment);
      in >> std::ws;
    }
    in >> v;
  }
  in.get();  // the single whitespace after maxval
  RawPgm pgm{values[0], values[1], {}};
  EXPECT_EQ(values[2], 255) << path;
  pgm.pixels.resize(static_cast<size_t>(pgm.width) * pgm.height);
  in.read(reinterpret_cast<char*>(pgm.pixels.data()),
          static_cast<std::streamsize>(pgm.pixels.size()));
  EXPECT_TRUE(in) << path;
  return pgm;
}

// Trinary occupancy of an 8-bit grey pixel, written from the nav2 documentation.
int8_t ExpectedTrinary(uint8_t pixel, double occupied_thresh, double free_thresh) {
  const double p = (255.0 - pixel) / 255.0;
  if (p > occupied_thresh) return kOccupied;
  if (p < free_thresh) return kFree;
  return kUnknown;
}

struct Counts {
  int64_t free = 0, occupied = 0, unknown = 0, other = 0;
};

Counts CountValues(const OccupancyGrid& grid) {
  Counts c;
  for (const int8_t v : grid.data()) {
    if (v == kFree) {
      ++c.free;
    } else if (v == kOccupied) {
      ++c.occupied;
    } else if (v == kUnknown) {
      ++c.unknown;
    } else {
      ++c.other;
    }
  }
  return c;
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  ASSERT_TRUE(out) << path;
}

// A binary PGM of "pixels" (top row first), 8 or 16 bit.
void WritePgm(const fs::path& path, int width, int height, const std::vector<int>& pixels,
              int maxval = 255) {
  std::string bytes = "P5\n" + std::to_string(width) + " " + std::to_string(height) + "\n" +
                      std::to_string(maxval) + "\n";
  for (const int v : pixels) {
    if (maxval > 255) bytes.push_back(static_cast<char>(v >> 8));
    bytes.push_back(static_cast<char>(v & 0xff));
  }
  WriteBytes(path, bytes);
}

// A PAM (P7) image with "depth" channels per pixel (2: grey + alpha, 4: RGB + alpha).
void WritePam(const fs::path& path, int width, int height, int depth,
              const std::vector<int>& samples) {
  const char* type = depth == 2 ? "GRAYSCALE_ALPHA" : "RGB_ALPHA";
  std::string bytes = "P7\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) +
                      "\nDEPTH " + std::to_string(depth) + "\nMAXVAL 255\nTUPLTYPE " + type +
                      "\nENDHDR\n";
  for (const int v : samples) bytes.push_back(static_cast<char>(v));
  WriteBytes(path, bytes);
}

// A fresh directory per test, removed afterwards.
class MapIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("vorex_map_io_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    WriteBytes(path, text);
    return path;
  }

  // A YAML naming "image" plus "extra" lines, beside a valid 2 x 1 image "tiny.pgm".
  fs::path YamlWith(const std::string& body) {
    WritePgm(dir_ / "tiny.pgm", 2, 1, {0, 254});
    return Write("map.yaml", body);
  }

  // Loading "yaml" throws MapFileError naming the file and "field".
  void ExpectErrorNaming(const fs::path& yaml, const std::string& field) {
    try {
      LoadMap(yaml);
      ADD_FAILURE() << "no error for " << yaml;
    } catch (const MapFileError& e) {
      EXPECT_THAT(e.what(), HasSubstr(yaml.string()));
      EXPECT_THAT(e.what(), HasSubstr("field '" + field + "'"));
    }
  }

  fs::path dir_;
};

constexpr char kValidHeader[] =
    "image: tiny.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
    "occupied_thresh: 0.65\nfree_thresh: 0.25\n";

// ---- The real nav2 maps --------------------------------------------------------------------

TEST_F(MapIoTest, LoadsDepotWithItsGeometryAndNav2Classification) {
  const MapFile map = LoadMap(Nav2MapsDir() / "depot.yaml");
  const GridGeometry& g = map.grid.geometry();
  EXPECT_EQ(g.size(), (GridSize{604, 307}));
  EXPECT_DOUBLE_EQ(g.resolution(), 0.05);
  EXPECT_EQ(g.origin(), (Point2{0.0, 0.0}));
  EXPECT_EQ(map.origin_yaw, 0.0);
  EXPECT_EQ(map.mode, MapMode::kTrinary);
  const Counts c = CountValues(map.grid);
  // Pixels: 170587 x 254, 8894 x 205, 5947 x 0. With free_thresh 0.25 nav2 reads the grey 205
  // (p = 0.196) as free, so depot has no unknown cells at all.
  EXPECT_EQ(c.occupied, 5947);
  EXPECT_EQ(c.free, 170587 + 8894);
  EXPECT_EQ(c.unknown, 0);
  EXPECT_EQ(c.other, 0);
}

TEST_F(MapIoTest, LoadsWarehouseWithItsGeometryAndCounts) {
  const MapFile map = LoadMap(Nav2MapsDir() / "warehouse.yaml");
  const GridGeometry& g = map.grid.geometry();
  EXPECT_EQ(g.size(), (GridSize{1006, 1674}));
  EXPECT_DOUBLE_EQ(g.resolution(), 0.03);
  EXPECT_DOUBLE_EQ(g.origin().x, -15.1);
  EXPECT_DOUBLE_EQ(g.origin().y, -25.0);
  const Counts c = CountValues(map.grid);
  // free_thresh 0.1: 254 and 255 are free, 205 unknown, 0 occupied.
  EXPECT_EQ(c.free, 1318485 + 103807);
  EXPECT_EQ(c.unknown, 230801);
  EXPECT_EQ(c.occupied, 30951);
  EXPECT_EQ(c.other, 0);
}

TEST_F(MapIoTest, LoadsTb3SandboxWithoutModeLineAsTrinary) {
  const MapFile map = LoadMap(Nav2MapsDir() / "tb3_sandbox.yaml");
  const GridGeometry& g = map.grid.geometry();
  EXPECT_EQ(g.size(), (GridSize{384, 384}));
  EXPECT_DOUBLE_EQ(g.resolution(), 0.05);
  EXPECT_EQ(g.origin(), (Point2{-10.0, -10.0}));
  EXPECT_EQ(map.mode, MapMode::kTrinary);
  const Counts c = CountValues(map.grid);
  // free_thresh 0.196 sits just below p(205) = 0.19608: grey stays unknown.
  EXPECT_EQ(c.free, 7903);
  EXPECT_EQ(c.occupied, 870);
  EXPECT_EQ(c.unknown, 138683);
  // Plausible for a small walled arena: mostly unexplored, some free floor, thin walls.
  EXPECT_GT(c.free, 10 * c.occupied / 2);
}

TEST_F(MapIoTest, CellsMatchTheirPgmPixelWithTheRowFlip) {
  struct Case {
    const char* name;
    double occupied_thresh, free_thresh;
  };
  for (const Case& k : {Case{"depot", 0.65, 0.25}, Case{"warehouse", 0.65, 0.1},
                        Case{"tb3_sandbox", 0.65, 0.196}}) {
    SCOPED_TRACE(k.name);
    const MapFile map = LoadMap(Nav2MapsDir() / (std::string(k.name) + ".yaml"));
    const RawPgm pgm = ReadRawPgm(Nav2MapsDir() / (std::string(k.name) + ".pgm"));
    ASSERT_EQ(map.grid.geometry().width(), pgm.width);
    ASSERT_EQ(map.grid.geometry().height(), pgm.height);
    // The first black pixel in reading order (top-left first) is an occupied cell near the top.
    int black_col = -1, black_row = -1;
    for (int row = 0; row < pgm.height && black_row < 0; ++row) {
      for (int col = 0; col < pgm.width; ++col) {
        if (pgm.At(col, row) == 0) {
          black_col = col;
          black_row = row;
          break;
        }
      }
    }
    ASSERT_GE(black_row, 0);
    EXPECT_EQ(map.grid.At({black_col, pgm.height - 1 - black_row}), kOccupied);
    // Corners and a seeded sample of cells agree with the pixel, flipped.
    std::mt19937 rng(7);
    std::vector<std::pair<int, int>> pixels = {
        {0, 0}, {pgm.width - 1, 0}, {0, pgm.height - 1}, {pgm.width - 1, pgm.height - 1}};
    for (int i = 0; i < 500; ++i) {
      pixels.emplace_back(std::uniform_int_distribution<int>(0, pgm.width - 1)(rng),
                          std::uniform_int_distribution<int>(0, pgm.height - 1)(rng));
    }
    for (const auto& [col, row] : pixels) {
      ASSERT_EQ(map.grid.At({col, pgm.height - 1 - row}),
                ExpectedTrinary(pgm.At(col, row), k.occupied_thresh, k.free_thresh))
          << "pixel (" << col << ", " << row << ") = " << int{pgm.At(col, row)};
    }
  }
}

// ---- Saving and round trips ----------------------------------------------------------------

TEST_F(MapIoTest, TrinaryRoundTripOfARealMapGivesTheIdenticalGrid) {
  const MapFile original = LoadMap(Nav2MapsDir() / "tb3_sandbox.yaml");
  SaveMap(original.grid, dir_ / "copy.yaml");
  ASSERT_TRUE(fs::exists(dir_ / "copy.pgm"));
  const MapFile copy = LoadMap(dir_ / "copy.yaml");
  EXPECT_EQ(copy.grid.geometry(), original.grid.geometry());
  EXPECT_EQ(copy.grid.data(), original.grid.data());
  EXPECT_EQ(copy.mode, MapMode::kTrinary);
}

TEST_F(MapIoTest, SavedTrinaryFilesLookLikeNav2MapSaverOutput) {
  // Bottom row: unknown, free, occupied; top row: 25 (free), 26 (between), 65 (occupied).
  const GridGeometry g(0.025, {-1.25, 3.5}, {3, 2});
  OccupancyGrid grid(g, std::vector<int8_t>{-1, 0, 100, 25, 26, 65});
  SaveMap(grid, dir_ / "saved.yaml");
  const RawPgm pgm = ReadRawPgm(dir_ / "saved.pgm");
  ASSERT_EQ(pgm.width, 3);
  ASSERT_EQ(pgm.height, 2);
  EXPECT_EQ(pgm.pixels, (std::vector<uint8_t>{254, 205, 0, 205, 254, 0}));

  std::ifstream in(dir_ / "saved.yaml");
  std::stringstream yaml;
  yaml << in.rdbuf();
  EXPECT_THAT(yaml.str(), HasSubstr("image: saved.pgm\n"));
  EXPECT_THAT(yaml.str(), HasSubstr("mode: trinary\n"));
  EXPECT_THAT(yaml.str(), HasSubstr("resolution: 0.025\n"));
  EXPECT_THAT(yaml.str(), HasSubstr("origin: [-1.25, 3.5, 0]\n"));
  EXPECT_THAT(yaml.str(), HasSubstr("occupied_thresh: 0.65\n"));

  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    files.push_back(entry.path().filename().string());
  }
  EXPECT_THAT(files, ::testing::UnorderedElementsAre("saved.yaml", "saved.pgm"))
      << "no temporary files are left behind";

  const MapFile loaded = LoadMap(dir_ / "saved.yaml");
  EXPECT_EQ(loaded.grid.geometry(), g);
  EXPECT_EQ(loaded.grid.data(), (std::vector<int8_t>{-1, 0, 100, 0, -1, 100}));
}

TEST_F(MapIoTest, RawRoundTripKeepsEveryValue) {
  std::vector<int8_t> values;
  for (int v = -1; v <= 100; ++v) values.push_back(static_cast<int8_t>(v));
  values.push_back(-1);
  values.push_back(-1);  // 104 cells = 13 x 8
  const GridGeometry g(0.1, {0.3, -0.7}, {13, 8});
  SaveMap(OccupancyGrid(g, values), dir_ / "raw.yaml", MapMode::kRaw);
  const MapFile loaded = LoadMap(dir_ / "raw.yaml");
  EXPECT_EQ(loaded.mode, MapMode::kRaw);
  EXPECT_EQ(loaded.grid.geometry(), g);
  EXPECT_EQ(loaded.grid.data(), values);
}

TEST_F(MapIoTest, RawSaveWritesOutOfRangeValuesAsUnknown) {
  const GridGeometry g(1.0, {0, 0}, {3, 1});
  SaveMap(OccupancyGrid(g, std::vector<int8_t>{101, -50, 7}), dir_ / "odd.yaml", MapMode::kRaw);
  EXPECT_EQ(ReadRawPgm(dir_ / "odd.pgm").pixels, (std::vector<uint8_t>{255, 255, 7}));
  EXPECT_EQ(LoadMap(dir_ / "odd.yaml").grid.data(), (std::vector<int8_t>{-1, -1, 7}));
}

TEST_F(MapIoTest, ScaleSavesAPngWithTransparentUnknownAndReloadsAsNav2Does) {
  const GridGeometry g(0.05, {0, 0}, {5, 1});
  SaveMap(OccupancyGrid(g, std::vector<int8_t>{-1, 0, 100, 50, 20}), dir_ / "s.yaml",
          MapMode::kScale);
  ASSERT_TRUE(fs::exists(dir_ / "s.png"));
  const MapFile loaded = LoadMap(dir_ / "s.yaml");
  EXPECT_EQ(loaded.mode, MapMode::kScale);
  // 50 is written as grey 128: p = 127/255 = 0.498, scaled (p - 0.25) / 0.4 -> 62; 20 as grey
  // 204: p = 0.2 < 0.25 -> free. Unknown, free and occupied survive; in between is lossy.
  EXPECT_EQ(loaded.grid.data(), (std::vector<int8_t>{-1, 0, 100, 62, 0}));
}

TEST_F(MapIoTest, SaveRejectsMissingFoldersEmptyGridsAndSelfOverwrite) {
  const fs::path target = dir_ / "no_such_folder" / "m.yaml";
  try {
    SaveMap(OccupancyGrid(GridGeometry(1.0, {0, 0}, {2, 2}), kFree), target);
    ADD_FAILURE() << "no error";
  } catch (const MapFileError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no_such_folder"));
  }
  EXPECT_THROW(SaveMap(OccupancyGrid(), dir_ / "empty.yaml"), MapFileError);
  EXPECT_THROW(SaveMap(OccupancyGrid(GridGeometry(1.0, {0, 0}, {2, 2}), kFree), dir_ / "m.pgm"),
               MapFileError);
}

// ---- Modes and pixel rules on synthetic images ---------------------------------------------

TEST_F(MapIoTest, NegateSwapsBlackAndWhite) {
  WritePgm(dir_ / "n.pgm", 3, 1, {0, 254, 128});
  for (const char* negate : {"1", "true"}) {
    SCOPED_TRACE(negate);
    const fs::path yaml =
        Write("n.yaml", std::string("image: n.pgm\nresolution: 1\norigin: [0, 0, 0]\n") +
                            "negate: " + negate + "\n");
    // p = v / 255: 0 -> free, 254 -> occupied, 128 (p = 0.502) -> unknown.
    EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{0, 100, -1}));
  }
  const fs::path plain =
      Write("p.yaml", "image: n.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: false\n");
  EXPECT_EQ(LoadMap(plain).grid.data(), (std::vector<int8_t>{100, 0, -1}));
}

TEST_F(MapIoTest, TrinaryThresholdsAreStrict) {
  // p = 1 - v / 255 with thresholds 0.6 and 0.4: v = 102 gives p = 0.6 exactly (unknown), 101
  // gives 0.604 (occupied); v = 153 gives p = 0.4 exactly (unknown), 154 gives 0.396 (free).
  WritePgm(dir_ / "t.pgm", 4, 1, {102, 101, 153, 154});
  const fs::path yaml = Write("t.yaml",
                              "image: t.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 0\n"
                              "occupied_thresh: 0.6\nfree_thresh: 0.4\n");
  EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{-1, 100, -1, 0}));
}

TEST_F(MapIoTest, ScaleModeScalesBetweenTheThresholds) {
  WritePgm(dir_ / "s.pgm", 5, 1, {200, 150, 128, 50, 255});
  const fs::path yaml = Write("s.yaml",
                              "image: s.pgm\nmode: scale\nresolution: 1\norigin: [0, 0, 0]\n"
                              "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n");
  // p: 0.216 (free), 0.412 -> rint(40.4) = 40, 0.498 -> 62, 0.804 (occupied), 0 (free).
  EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{0, 40, 62, 100, 0}));
}

TEST_F(MapIoTest, ScaleModeTreatsAnyTransparencyAsUnknown) {
  WritePam(dir_ / "a.pam", 3, 1, 2, {0, 255, 0, 254, 128, 0});
  const fs::path yaml =
      Write("a.yaml", "image: a.pam\nmode: scale\nresolution: 1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{100, -1, -1}));
}

TEST_F(MapIoTest, TrinaryModeAveragesAlphaWithTheColour) {
  // RGBA (0,0,0,0): mean (0+0+0+0)/4 = 0, p = 1 -> occupied; (254,254,254,255): free;
  // (254,254,254,0): mean 190.5, p = 0.253 -> unknown with free_thresh 0.25.
  WritePam(dir_ / "c.pam", 3, 1, 4, {0, 0, 0, 0, 254, 254, 254, 255, 254, 254, 254, 0});
  const fs::path yaml = Write("c.yaml", "image: c.pam\nresolution: 1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{100, 0, -1}));
}

TEST_F(MapIoTest, ColourPixelsUseTheMeanOfTheirChannels) {
  // P6: (255, 0, 0) has mean 85, p = 0.667 -> occupied; (255, 255, 0) mean 170, p = 0.333 ->
  // unknown; (255, 255, 255) free.
  std::string ppm = "P6\n3 1\n255\n";
  for (const int v : {255, 0, 0, 255, 255, 0, 255, 255, 255}) ppm.push_back(static_cast<char>(v));
  WriteBytes(dir_ / "rgb.ppm", ppm);
  const fs::path yaml = Write("rgb.yaml", "image: rgb.ppm\nresolution: 1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{100, -1, 0}));
}

TEST_F(MapIoTest, RawModeUsesThePixelValueAndIgnoresNegate) {
  WritePgm(dir_ / "r.pgm", 5, 1, {0, 37, 100, 101, 255});
  const fs::path yaml = Write("r.yaml",
                              "image: r.pgm\nmode: raw\nresolution: 1\norigin: [0, 0, 0]\n"
                              "negate: 1\n");
  EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{0, 37, 100, -1, -1}));
}

TEST_F(MapIoTest, ModeNameIsCaseInsensitive) {
  WritePgm(dir_ / "r.pgm", 1, 1, {42});
  const fs::path yaml =
      Write("r.yaml", "image: r.pgm\nmode: RAW\nresolution: 1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(LoadMap(yaml).mode, MapMode::kRaw);
}

TEST_F(MapIoTest, SixteenBitImagesAreScaledToTheirFullRange) {
  WritePgm(dir_ / "w.pgm", 3, 1, {65535, 0, 32768}, 65535);
  const fs::path yaml = Write("w.yaml", "image: w.pgm\nresolution: 1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{0, 100, -1}));
}

TEST_F(MapIoTest, GridRowZeroIsTheBottomImageRow) {
  WritePgm(dir_ / "f.pgm", 2, 3, {0, 0, 254, 254, 205, 0});  // top row black
  const fs::path yaml = Write("f.yaml",
                              "image: f.pgm\nresolution: 0.5\norigin: [1, 2, 0.25]\n"
                              "free_thresh: 0.196\n");
  const MapFile map = LoadMap(yaml);
  EXPECT_EQ(map.grid.data(), (std::vector<int8_t>{-1, 100, 0, 0, 100, 100}));
  EXPECT_EQ(map.grid.geometry().origin(), (Point2{1.0, 2.0}));
  EXPECT_EQ(map.origin_yaw, 0.25);
}

TEST_F(MapIoTest, ThresholdsAndNegateDefaultWhenLeftOut) {
  WritePgm(dir_ / "d.pgm", 3, 1, {0, 254, 180});  // p(180) = 0.294: unknown at 0.25 / 0.65
  const fs::path yaml = Write("d.yaml", "image: d.pgm\nresolution: 1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(LoadMap(yaml).grid.data(), (std::vector<int8_t>{100, 0, -1}));
}

// ---- Image paths ---------------------------------------------------------------------------

TEST_F(MapIoTest, RelativeImagePathIsResolvedAgainstTheYamlFolder) {
  fs::create_directories(dir_ / "maps" / "images");
  WritePgm(dir_ / "maps" / "images" / "m.pgm", 1, 1, {0});
  WriteBytes(dir_ / "maps" / "m.yaml", "image: images/m.pgm\nresolution: 1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(LoadMap(dir_ / "maps" / "m.yaml").grid.data(), (std::vector<int8_t>{100}));
}

TEST_F(MapIoTest, AbsoluteImagePathIsUsedAsIs) {
  fs::create_directories(dir_ / "elsewhere");
  fs::create_directories(dir_ / "yamls");
  const fs::path image = fs::absolute(dir_ / "elsewhere" / "m.pgm");
  WritePgm(image, 1, 1, {254});
  WriteBytes(dir_ / "yamls" / "m.yaml",
             "image: " + image.string() + "\nresolution: 1\norigin: [0, 0, 0]\n");
  EXPECT_EQ(LoadMap(dir_ / "yamls" / "m.yaml").grid.data(), (std::vector<int8_t>{0}));
}

// ---- Malformed files -----------------------------------------------------------------------

TEST_F(MapIoTest, RejectsAMissingYamlNamingTheFile) {
  const fs::path missing = dir_ / "absent.yaml";
  try {
    LoadMap(missing);
    ADD_FAILURE() << "no error";
  } catch (const MapFileError& e) {
    EXPECT_THAT(e.what(), HasSubstr(missing.string()));
    EXPECT_THAT(e.what(), HasSubstr("does not exist"));
  }
}

TEST_F(MapIoTest, RejectsYamlSyntaxErrorsNamingTheFileAndLine) {
  const fs::path yaml = YamlWith("image: tiny.pgm\nresolution: [0.05\norigin: [0, 0, 0]\n");
  try {
    LoadMap(yaml);
    ADD_FAILURE() << "no error";
  } catch (const MapFileError& e) {
    EXPECT_THAT(e.what(), HasSubstr(yaml.string()));
    EXPECT_THAT(e.what(), HasSubstr("syntax error at line"));
  }
}

TEST_F(MapIoTest, RejectsAnEmptyOrNonMappingYaml) {
  EXPECT_THROW(LoadMap(YamlWith("")), MapFileError);
  EXPECT_THROW(LoadMap(YamlWith("- image\n- resolution\n")), MapFileError);
}

TEST_F(MapIoTest, RejectsAMissingImageNamingTheField) {
  ExpectErrorNaming(YamlWith("resolution: 0.05\norigin: [0, 0, 0]\n"), "image");
}

TEST_F(MapIoTest, RejectsAMissingResolutionNamingTheField) {
  ExpectErrorNaming(YamlWith("image: tiny.pgm\norigin: [0, 0, 0]\n"), "resolution");
}

TEST_F(MapIoTest, RejectsAMissingOriginNamingTheField) {
  ExpectErrorNaming(YamlWith("image: tiny.pgm\nresolution: 0.05\n"), "origin");
}

TEST_F(MapIoTest, RejectsNegativeResolutionNamingTheField) {
  ExpectErrorNaming(YamlWith("image: tiny.pgm\nresolution: -0.05\norigin: [0, 0, 0]\n"),
                    "resolution");
}

TEST_F(MapIoTest, RejectsZeroNonNumericOrNonFiniteResolution) {
  for (const char* value : {"0", "abc", ".nan", ".inf", "[0.05]", "\"\""}) {
    SCOPED_TRACE(value);
    ExpectErrorNaming(
        YamlWith(std::string("image: tiny.pgm\nresolution: ") + value + "\norigin: [0, 0, 0]\n"),
        "resolution");
  }
}

TEST_F(MapIoTest, RejectsAnOriginThatIsNotThreeFiniteNumbers) {
  for (const char* value : {"[0, 0]", "[0, 0, 0, 0]", "0", "[0, x, 0]", "[.nan, 0, 0]",
                            "[0, -.inf, 0]", "{x: 0, y: 0, yaw: 0}"}) {
    SCOPED_TRACE(value);
    ExpectErrorNaming(
        YamlWith(std::string("image: tiny.pgm\nresolution: 0.05\norigin: ") + value + "\n"),
        "origin");
  }
}

TEST_F(MapIoTest, RejectsThresholdsOutsideZeroToOne) {
  const std::string base = "image: tiny.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  ExpectErrorNaming(YamlWith(base + "occupied_thresh: 1.5\n"), "occupied_thresh");
  ExpectErrorNaming(YamlWith(base + "free_thresh: -0.1\n"), "free_thresh");
  ExpectErrorNaming(YamlWith(base + "free_thresh: .nan\n"), "free_thresh");
  ExpectErrorNaming(YamlWith(base + "occupied_thresh: high\n"), "occupied_thresh");
}

TEST_F(MapIoTest, RejectsFreeThresholdNotBelowOccupiedThreshold) {
  const std::string base = "image: tiny.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  ExpectErrorNaming(YamlWith(base + "occupied_thresh: 0.5\nfree_thresh: 0.5\n"), "free_thresh");
  ExpectErrorNaming(YamlWith(base + "occupied_thresh: 0.3\nfree_thresh: 0.6\n"), "free_thresh");
}

TEST_F(MapIoTest, RejectsAnUnknownModeNamingTheField) {
  ExpectErrorNaming(YamlWith(std::string(kValidHeader) + "mode: fancy\n"), "mode");
  ExpectErrorNaming(YamlWith(std::string(kValidHeader) + "mode: [raw]\n"), "mode");
}

TEST_F(MapIoTest, RejectsNegateOtherThanZeroOrOne) {
  const std::string base = "image: tiny.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n";
  for (const char* value : {"2", "-1", "0.5", "maybe", "[1]"}) {
    SCOPED_TRACE(value);
    ExpectErrorNaming(YamlWith(base + "negate: " + value + "\n"), "negate");
  }
}

TEST_F(MapIoTest, RejectsAnEmptyImageName) {
  ExpectErrorNaming(YamlWith("image: \"\"\nresolution: 0.05\norigin: [0, 0, 0]\n"), "image");
  ExpectErrorNaming(YamlWith("image:\nresolution: 0.05\norigin: [0, 0, 0]\n"), "image");
}

TEST_F(MapIoTest, RejectsAMissingImageFileNamingTheFieldAndImage) {
  const fs::path yaml = YamlWith("image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n");
  ExpectErrorNaming(yaml, "image");
  try {
    LoadMap(yaml);
  } catch (const MapFileError& e) {
    EXPECT_THAT(e.what(), HasSubstr("gone.pgm"));
  }
}

TEST_F(MapIoTest, RejectsAnEmptyOrUnreadableImage) {
  WriteBytes(dir_ / "empty.pgm", "");
  ExpectErrorNaming(Write("e.yaml", "image: empty.pgm\nresolution: 1\norigin: [0, 0, 0]\n"),
                    "image");
  // A DICOM file (its "DICM" at byte 128), which OpenCV's DICOM decoder would take and can
  // abort on: refused by its first bytes, before any decoder sees it.
  WriteBytes(dir_ / "scan.pgm", std::string(128, '\0') + "DICM" + std::string(64, '\x01'));
  ExpectErrorNaming(Write("s.yaml", "image: scan.pgm\nresolution: 1\norigin: [0, 0, 0]\n"),
                    "image");
  WriteBytes(dir_ / "junk.pgm", "this is not an image at all");
  ExpectErrorNaming(Write("j.yaml", "image: junk.pgm\nresolution: 1\norigin: [0, 0, 0]\n"),
                    "image");
  WriteBytes(dir_ / "cut.pgm", "P5\n100 100\n255\nabc");  // truncated pixel data
  ExpectErrorNaming(Write("c.yaml", "image: cut.pgm\nresolution: 1\norigin: [0, 0, 0]\n"), "image");
  fs::create_directories(dir_ / "folder.pgm");
  ExpectErrorNaming(Write("d.yaml", "image: folder.pgm\nresolution: 1\norigin: [0, 0, 0]\n"),
                    "image");
}

}  // namespace
}  // namespace vorex
