// make_seed_corpus: writes the seed corpus of the fuzz targets (fuzz/corpus/<target>/) from
// real messages: the samples of proto/wire_samples.h, their DDS samples serialized by Cyclone
// DDS, and small crops of the Nav2 maps. The committed corpus was made with
//   build/fuzz/fuzz/make_seed_corpus fuzz/corpus ../shared/maps/nav2
// Run it again after a message changes; files of the same name are replaced.
//
// Usage: make_seed_corpus OUT_DIR NAV2_MAPS_DIR. Exit 0 on success, 1 with a message on stderr.

#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/map_io.h"
#include "proto/dds/convert.h"
#include "proto/framing.h"
#include "proto/wire_samples.h"

namespace {

namespace fs = std::filesystem;
namespace wire = vorex::wire;
namespace dds = vorex::dds;
namespace samples = vorex::wire::testing;

void Write(const fs::path& path, std::string_view bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The message's name in its envelope, for file names: "hello", "goal", ...
template <class Envelope>
std::string NameOf(const Envelope& m) {
  const auto* field = m.GetDescriptor()->FindFieldByNumber(static_cast<int>(m.message_case()));
  return field == nullptr ? "empty" : field->name();
}

// The selector byte of dds_convert_fuzzer.cc, then the sample's XCDR1 payload.
template <class T>
std::string DdsSeed(uint8_t selector, const dds::Sample<T>& sample,
                    const dds_topic_descriptor_t& descriptor) {
  dds_ostream_t out;
  dds_ostream_init(&out, 0, 1);
  dds_stream_write(&out, reinterpret_cast<const char*>(&sample.msg), descriptor.m_ops);
  std::string seed(1, static_cast<char>(selector));
  seed.append(reinterpret_cast<const char*>(out.m_buffer), out.m_index);
  dds_ostream_fini(&out);
  return seed;
}

// A width x height window of "map" starting at cell (x0, y0), as its own grid.
vorex::OccupancyGrid Crop(const vorex::OccupancyGrid& map, int x0, int y0, int width, int height) {
  const vorex::GridGeometry& g = map.geometry();
  const vorex::GridGeometry window(g.resolution(), g.CornerOf({x0, y0}), {width, height});
  vorex::OccupancyGrid out(window);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) out.Set({x, y}, map.At({x0 + x, y0 + y}));
  }
  return out;
}

// The map_load_fuzzer input of a saved map: its YAML (naming map.pgm), a NUL, its image.
std::string MapSeed(const vorex::OccupancyGrid& grid, vorex::MapMode mode, const fs::path& tmp) {
  const fs::path yaml = tmp / "seed.yaml";
  vorex::SaveMap(grid, yaml, mode);
  const fs::path image = tmp / (mode == vorex::MapMode::kScale ? "seed.png" : "seed.pgm");
  std::string text = Read(yaml);
  const std::string from = "image: " + image.filename().string();
  const size_t at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("SaveMap's YAML names no image");
  text.replace(at, from.size(), "image: map.pgm");
  return text + '\0' + Read(image);
}

void WriteWireSeeds(const fs::path& out) {
  std::string client_stream, server_stream;
  for (const wire::ClientMessage& m : samples::AllClientMessages()) {
    const std::string name = "client_" + NameOf(m);
    Write(out / "convert_fuzzer" / name, m.SerializeAsString());
    Write(out / "framing_fuzzer" / name, wire::EncodeFrame(m));
    client_stream += wire::EncodeFrame(m);
  }
  // A Hello with the optional map_hint too (SampleHello has none).
  wire::ClientMessage hinted = samples::SampleHello();
  *hinted.mutable_hello()->mutable_map_hint() = samples::SampleWelcome().welcome().map();
  hinted.mutable_hello()->set_fleet_size(4);
  hinted.mutable_hello()->set_episode_seed(7);
  Write(out / "convert_fuzzer" / "client_hello_with_map_hint", hinted.SerializeAsString());
  Write(out / "framing_fuzzer" / "client_hello_with_map_hint", wire::EncodeFrame(hinted));
  for (const wire::ServerMessage& m : samples::AllServerMessages()) {
    std::string name = "server_" + NameOf(m);
    if (m.has_goal() && !m.goal().has_target()) name += "_without_target";
    Write(out / "convert_fuzzer" / name, m.SerializeAsString());
    Write(out / "framing_fuzzer" / name, wire::EncodeFrame(m));
    server_stream += wire::EncodeFrame(m);
  }
  Write(out / "framing_fuzzer" / "client_stream", client_stream);
  Write(out / "framing_fuzzer" / "server_stream", server_stream);
}

void WriteDdsSeeds(const fs::path& out, const vorex::OccupancyGrid& map) {
  const fs::path dir = out / "dds_convert_fuzzer";
  const dds::Order order{4, 1};
  Write(dir / "hello", DdsSeed(0, dds::ToDds(samples::SampleHello().hello(), 1, true),
                               vorex_msgs_msg_dds__Hello__desc));
  Write(dir / "goal_request",
        DdsSeed(1, dds::ToDds(samples::SampleGoalRequest().goal_request(), "robot0", order),
                vorex_msgs_msg_dds__GoalRequest__desc));
  Write(dir / "goal_outcome",
        DdsSeed(2, dds::ToDds(samples::SampleGoalOutcome().goal_outcome(), "robot0", order),
                vorex_msgs_msg_dds__GoalOutcome__desc));
  wire::EpisodeReport report;
  report.set_robot_id(2);
  report.set_end(wire::EpisodeReport::COVERAGE);
  report.set_steps(40);
  report.set_time_s(310.5);
  report.set_true_coverage(0.91);
  report.set_overlap(0.12);
  report.set_path_m(220.0);
  Write(dir / "episode_report",
        DdsSeed(3, dds::ToDds(report, "robot0", order), vorex_msgs_msg_dds__EpisodeReport__desc));
  Write(dir / "bye", DdsSeed(4, dds::ToDds(samples::SampleClientBye().bye(), "robot0", order),
                             vorex_msgs_msg_dds__Bye__desc));
  const dds::ObservationSamples observation =
      dds::ToDds(samples::SampleObservation().observation(), "robot0");
  Write(dir / "scan", DdsSeed(5, observation.scan, sensor_msgs_msg_dds__LaserScan__desc));
  Write(dir / "pose", DdsSeed(6, observation.pose, geometry_msgs_msg_dds__PoseStamped__desc));
  const dds::Address to{"robot0", dds::Guid{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 0, 0, 1, 0xc1},
                        2};
  Write(dir / "welcome", DdsSeed(7, dds::ToDds(samples::SampleWelcome().welcome(), to),
                                 vorex_msgs_msg_dds__Welcome__desc));
  Write(dir / "goal",
        DdsSeed(8, dds::ToDds(samples::SampleGoal().goal(), to), vorex_msgs_msg_dds__Goal__desc));
  Write(dir / "goal_without_target",
        DdsSeed(8, dds::ToDds(samples::SampleGoalWithoutTarget().goal(), to),
                vorex_msgs_msg_dds__Goal__desc));
  Write(dir / "error", DdsSeed(9, dds::ToDds(samples::SampleError().error(), to),
                               vorex_msgs_msg_dds__Error__desc));
  Write(dir / "server_bye", DdsSeed(10, dds::ToDds(samples::SampleServerBye().bye(), to),
                                    vorex_msgs_msg_dds__ServerBye__desc));
  Write(dir / "map", DdsSeed(11, dds::ToDds(map, 12.5), nav_msgs_msg_dds__OccupancyGrid__desc));
  // An odom robot's (protocol version 2): its Hello, a Goal in its odom frame, an alignment.
  wire::Hello odom_hello = samples::SampleHello().hello();
  odom_hello.set_protocol_version(2);
  odom_hello.clear_start_pose();
  Write(dir / "odom_hello",
        DdsSeed(12, dds::OdomHello(odom_hello, 1, true), vorex_msgs_msg_dds__OdomHello__desc));
  wire::Goal odom_goal = samples::SampleGoal().goal();
  odom_goal.set_frame(wire::Goal::ODOM);
  odom_goal.set_cell_kind(wire::Goal::EUCLIDEAN);
  *odom_goal.mutable_odom_target() = odom_goal.target();
  Write(dir / "odom_goal",
        DdsSeed(13, dds::OdomGoal(odom_goal, to), vorex_msgs_msg_dds__OdomGoal__desc));
  wire::MapAlignment alignment;
  alignment.set_robot_id(3);
  alignment.set_aligned(true);
  alignment.mutable_map_from_odom()->set_x(4.5);
  alignment.mutable_map_from_odom()->set_y(-2.0);
  alignment.mutable_map_from_odom()->set_yaw(0.5);
  alignment.set_score(0.82);
  alignment.set_agreement(0.95);
  alignment.set_revision(1);
  alignment.set_stamp_s(31.5);
  alignment.set_reason("matched");
  Write(dir / "alignment",
        DdsSeed(14, dds::ToDds(alignment, to), vorex_msgs_msg_dds__MapAlignment__desc));
}

void WriteMapSeeds(const fs::path& out, const fs::path& nav2, const vorex::OccupancyGrid& crop,
                   const fs::path& tmp) {
  const fs::path dir = out / "map_load_fuzzer";
  Write(dir / "tb3_sandbox_crop_trinary", MapSeed(crop, vorex::MapMode::kTrinary, tmp));
  Write(dir / "tb3_sandbox_crop_scale", MapSeed(crop, vorex::MapMode::kScale, tmp));
  Write(dir / "tb3_sandbox_crop_raw", MapSeed(crop, vorex::MapMode::kRaw, tmp));
  // The Nav2 YAML texts as they are (only the image name changed), on a cropped image.
  const std::string image = MapSeed(crop, vorex::MapMode::kTrinary, tmp);
  const std::string pixels = image.substr(image.find('\0'));
  for (const char* name : {"tb3_sandbox", "depot", "warehouse"}) {
    std::string text = Read(nav2 / (std::string(name) + ".yaml"));
    const size_t line_end = text.find('\n');
    if (text.rfind("image:", 0) != 0 || line_end == std::string::npos) {
      throw std::runtime_error(std::string(name) + ".yaml does not start with 'image:'");
    }
    text.replace(0, line_end, "image: map.pgm");
    Write(dir / (std::string(name) + "_yaml"), text + pixels);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_seed_corpus OUT_DIR NAV2_MAPS_DIR\n");
    return 1;
  }
  try {
    const fs::path out = argv[1], nav2 = argv[2];
    const fs::path tmp = fs::temp_directory_path() / "vorex-seed-corpus";
    fs::create_directories(tmp);
    const vorex::MapFile sandbox = vorex::LoadMap(nav2 / "tb3_sandbox.yaml");
    // 24 x 24 cells with wall, free space and unknown (a tenth, two fifths, a half), 600 bytes.
    const vorex::OccupancyGrid crop = Crop(sandbox.grid, 160, 232, 24, 24);
    WriteWireSeeds(out);
    WriteDdsSeeds(out, crop);
    WriteMapSeeds(out, nav2, crop, tmp);
    fs::remove_all(tmp);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_seed_corpus: %s\n", e.what());
    return 1;
  }
  return 0;
}
