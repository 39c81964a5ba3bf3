#include "proto/ros2_messages.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <stdexcept>

namespace vorex::ros2 {

static_assert(std::endian::native == std::endian::little,
              "CdrWriter copies host bytes into a little-endian stream");

std::string PoseTopic(std::string_view robot) { return "/" + std::string(robot) + "/pose"; }
std::string PathTopic(std::string_view robot) { return "/" + std::string(robot) + "/path"; }
std::string GoalPoseTopic(std::string_view robot) {
  return "/" + std::string(robot) + "/goal_pose";
}
std::string CellTopic(std::string_view robot) { return "/" + std::string(robot) + "/cell"; }
std::string CellGridTopic(std::string_view robot) {
  return "/" + std::string(robot) + "/cell_grid";
}
std::string ScanTopic(std::string_view robot) { return "/" + std::string(robot) + "/scan"; }
std::string BaseLinkFrame(std::string_view robot) { return std::string(robot) + "/base_link"; }

namespace {

struct Definition {
  std::string_view text;                  // the .msg file
  std::vector<std::string_view> depends;  // "pkg/Type", in the order the fields name them
};

// The .msg files (ROS 2 Humble), keyed "pkg/Type". Comments are the upstream ones, shortened.
const std::map<std::string_view, Definition>& Definitions() {
  static const std::map<std::string_view, Definition> kDefinitions = {
      {"builtin_interfaces/Time",
       {"# Time indicates a specific point in time, relative to a clock's 0 point.\n"
        "int32 sec\n"
        "uint32 nanosec\n",
        {}}},
      {"std_msgs/Header",
       {"# Standard metadata for higher-level stamped data types.\n"
        "builtin_interfaces/Time stamp\n"
        "string frame_id\n",
        {"builtin_interfaces/Time"}}},
      {"geometry_msgs/Point",
       {"# This contains the position of a point in free space\n"
        "float64 x\n"
        "float64 y\n"
        "float64 z\n",
        {}}},
      {"geometry_msgs/Point32",
       {"# This contains the position of a point in free space(with 32 bits of precision).\n"
        "float32 x\n"
        "float32 y\n"
        "float32 z\n",
        {}}},
      {"geometry_msgs/Vector3",
       {"# This represents a vector in free space.\n"
        "float64 x\n"
        "float64 y\n"
        "float64 z\n",
        {}}},
      {"geometry_msgs/Quaternion",
       {"# This represents an orientation in free space in quaternion form.\n"
        "float64 x 0\n"
        "float64 y 0\n"
        "float64 z 0\n"
        "float64 w 1\n",
        {}}},
      {"geometry_msgs/Pose",
       {"# A representation of pose in free space, composed of position and orientation.\n"
        "geometry_msgs/Point position\n"
        "geometry_msgs/Quaternion orientation\n",
        {"geometry_msgs/Point", "geometry_msgs/Quaternion"}}},
      {"geometry_msgs/PoseStamped",
       {"# A Pose with reference coordinate frame and timestamp\n"
        "std_msgs/Header header\n"
        "geometry_msgs/Pose pose\n",
        {"std_msgs/Header", "geometry_msgs/Pose"}}},
      {"geometry_msgs/Polygon",
       {"# A specification of a polygon where the first and last points are assumed to be "
        "connected\n"
        "geometry_msgs/Point32[] points\n",
        {"geometry_msgs/Point32"}}},
      {"geometry_msgs/PolygonStamped",
       {"# This represents a Polygon with reference coordinate frame and timestamp\n"
        "std_msgs/Header header\n"
        "geometry_msgs/Polygon polygon\n",
        {"std_msgs/Header", "geometry_msgs/Polygon"}}},
      {"geometry_msgs/Transform",
       {"# This represents the transform between two coordinate frames in free space.\n"
        "geometry_msgs/Vector3 translation\n"
        "geometry_msgs/Quaternion rotation\n",
        {"geometry_msgs/Vector3", "geometry_msgs/Quaternion"}}},
      {"geometry_msgs/TransformStamped",
       {"# This expresses a transform from coordinate frame header.frame_id\n"
        "# to the coordinate frame child_frame_id at the time of header.stamp\n"
        "std_msgs/Header header\n"
        "string child_frame_id\n"
        "geometry_msgs/Transform transform\n",
        {"std_msgs/Header", "geometry_msgs/Transform"}}},
      {"tf2_msgs/TFMessage",
       {"geometry_msgs/TransformStamped[] transforms\n", {"geometry_msgs/TransformStamped"}}},
      {"nav_msgs/MapMetaData",
       {"# This hold basic information about the characteristics of the OccupancyGrid\n"
        "builtin_interfaces/Time map_load_time\n"
        "# The map resolution [m/cell]\n"
        "float32 resolution\n"
        "# Map width [cells]\n"
        "uint32 width\n"
        "# Map height [cells]\n"
        "uint32 height\n"
        "# The origin of the map [m, m, rad]. This is the real-world pose of the\n"
        "# bottom left corner of cell (0,0) in the map.\n"
        "geometry_msgs/Pose origin\n",
        {"builtin_interfaces/Time", "geometry_msgs/Pose"}}},
      {"nav_msgs/OccupancyGrid",
       {"# This represents a 2-D grid map\n"
        "std_msgs/Header header\n"
        "# MetaData for the map\n"
        "nav_msgs/MapMetaData info\n"
        "# The map data, in row-major order, starting with (0,0).\n"
        "# Cell (1, 0) will be listed second, representing the next cell in the x direction.\n"
        "# Cell (0, 1) will be at the index equal to info.width, followed by (1, 1).\n"
        "# Occupancy probabilities are in the range [0,100]. Unknown is -1.\n"
        "int8[] data\n",
        {"std_msgs/Header", "nav_msgs/MapMetaData"}}},
      {"nav_msgs/Path",
       {"# An array of poses that represents a Path for a robot to follow.\n"
        "std_msgs/Header header\n"
        "geometry_msgs/PoseStamped[] poses\n",
        {"std_msgs/Header", "geometry_msgs/PoseStamped"}}},
      {"sensor_msgs/LaserScan",
       {"# Single scan from a planar laser range-finder\n"
        "std_msgs/Header header # timestamp in the header is the acquisition time of\n"
        "                       # the first ray in the scan.\n"
        "float32 angle_min            # start angle of the scan [rad]\n"
        "float32 angle_max            # end angle of the scan [rad]\n"
        "float32 angle_increment      # angular distance between measurements [rad]\n"
        "float32 time_increment       # time between measurements [seconds]\n"
        "float32 scan_time            # time between scans [seconds]\n"
        "float32 range_min            # minimum range value [m]\n"
        "float32 range_max            # maximum range value [m]\n"
        "float32[] ranges             # range data [m]\n"
        "float32[] intensities        # intensity data [device-specific units]\n",
        {"std_msgs/Header"}}},
      {"vorex_msgs/ExplorationMetrics",
       {"# The progress of a vorex exploration episode, for plotting.\n"
        "std_msgs/Header header\n"
        "uint32 step        # decision rounds so far\n"
        "float64 coverage   # [0, 1] share of the explorable free area explored\n"
        "float64 overlap    # [0, 1] share of the explored area seen by more than one robot\n",
        {"std_msgs/Header"}}},
  };
  return kDefinitions;
}

void AppendDependencies(std::string_view type, std::set<std::string_view>& written,
                        std::string& out) {
  for (std::string_view dep : Definitions().at(type).depends) {
    if (!written.insert(dep).second) continue;
    out += std::string(80, '=');
    out += "\nMSG: ";
    out += dep;
    out += "\n";
    out += Definitions().at(dep).text;
    AppendDependencies(dep, written, out);
  }
}

}  // namespace

std::string Ros2MsgDefinition(std::string_view type) {
  // "pkg/msg/Type" -> "pkg/Type"
  const size_t sep = type.find("/msg/");
  std::string key = sep == std::string_view::npos ? std::string(type)
                                                  : std::string(type.substr(0, sep)) + "/" +
                                                        std::string(type.substr(sep + 5));
  const bool known = type == kOccupancyGridType || type == kPoseStampedType || type == kPathType ||
                     type == kPolygonStampedType || type == kLaserScanType ||
                     type == kTfMessageType || type == kExplorationMetricsType;
  if (!known)
    throw std::invalid_argument("no ros2msg definition for \"" + std::string(type) + "\"");
  const auto it = Definitions().find(key);
  std::string out(it->second.text);
  std::set<std::string_view> written{it->first};
  AppendDependencies(it->first, written, out);
  return out;
}

Time TimeOfNs(uint64_t ns) {
  return {static_cast<int32_t>(ns / 1000000000u), static_cast<uint32_t>(ns % 1000000000u)};
}

Quaternion YawToQuaternion(double yaw) {
  double z = std::sin(yaw / 2.0);
  double w = std::cos(yaw / 2.0);
  if (w < 0.0) {
    z = -z;
    w = -w;
  }
  return {0.0, 0.0, z, w};
}

Pose PoseOf(const Pose2& pose) { return {pose.x, pose.y, 0.0, YawToQuaternion(pose.yaw)}; }

// ---------------------------------------------------------------------------------------

CdrWriter::CdrWriter() : bytes_{0x00, 0x01, 0x00, 0x00} {}

void CdrWriter::Put(const void* value, size_t size) {
  constexpr size_t kHeader = 4;
  while ((bytes_.size() - kHeader) % size != 0) bytes_.push_back(0);
  const auto* p = static_cast<const uint8_t*>(value);
  bytes_.insert(bytes_.end(), p, p + size);
}

void CdrWriter::String(std::string_view s) {
  UInt32(static_cast<uint32_t>(s.size() + 1));
  bytes_.insert(bytes_.end(), s.begin(), s.end());
  bytes_.push_back(0);
}

void CdrWriter::Count(size_t n) { UInt32(static_cast<uint32_t>(n)); }

void CdrWriter::TimeField(const Time& t) {
  Int32(t.sec);
  UInt32(t.nanosec);
}

void CdrWriter::HeaderField(const Header& h) {
  TimeField(h.stamp);
  String(h.frame_id);
}

void CdrWriter::QuaternionField(const Quaternion& q) {
  Float64(q.x);
  Float64(q.y);
  Float64(q.z);
  Float64(q.w);
}

void CdrWriter::PoseField(const Pose& p) {
  Float64(p.x);
  Float64(p.y);
  Float64(p.z);
  QuaternionField(p.orientation);
}

std::vector<uint8_t> EncodeOccupancyGrid(const Header& header, const OccupancyGrid& map) {
  const GridGeometry& g = map.geometry();
  CdrWriter w;
  w.HeaderField(header);
  w.TimeField(header.stamp);  // info.map_load_time
  w.Float32(static_cast<float>(g.resolution()));
  w.UInt32(static_cast<uint32_t>(g.width()));
  w.UInt32(static_cast<uint32_t>(g.height()));
  w.PoseField({g.origin().x, g.origin().y, 0.0, Quaternion{}});
  w.Count(map.data().size());
  for (int8_t v : map.data()) w.Int8(v);
  return w.Take();
}

std::vector<uint8_t> EncodePoseStamped(const PoseStamped& pose) {
  CdrWriter w;
  w.HeaderField(pose.header);
  w.PoseField(pose.pose);
  return w.Take();
}

std::vector<uint8_t> EncodePath(const Header& header, std::span<const PoseStamped> poses) {
  CdrWriter w;
  w.HeaderField(header);
  w.Count(poses.size());
  for (const PoseStamped& p : poses) {
    w.HeaderField(p.header);
    w.PoseField(p.pose);
  }
  return w.Take();
}

std::vector<uint8_t> EncodePolygonStamped(const Header& header, std::span<const Point2> vertices) {
  CdrWriter w;
  w.HeaderField(header);
  w.Count(vertices.size());
  for (const Point2& p : vertices) {
    w.Float32(static_cast<float>(p.x));
    w.Float32(static_cast<float>(p.y));
    w.Float32(0.0f);
  }
  return w.Take();
}

std::vector<uint8_t> EncodeLaserScan(const Header& header, const LaserScan& scan) {
  const size_t n = scan.ranges.size();
  CdrWriter w;
  w.HeaderField(header);
  w.Float32(static_cast<float>(scan.angle_min));
  w.Float32(static_cast<float>(scan.angle_min +
                               static_cast<double>(n > 0 ? n - 1 : 0) * scan.angle_increment));
  w.Float32(static_cast<float>(scan.angle_increment));
  w.Float32(0.0f);  // time_increment
  w.Float32(0.0f);  // scan_time
  w.Float32(static_cast<float>(scan.range_min));
  w.Float32(static_cast<float>(scan.range_max));
  w.Count(n);
  for (float r : scan.ranges) w.Float32(r);
  w.Count(0);  // intensities
  return w.Take();
}

std::vector<uint8_t> EncodeTfMessage(std::span<const TransformStamped> transforms) {
  CdrWriter w;
  w.Count(transforms.size());
  for (const TransformStamped& t : transforms) {
    w.HeaderField(t.header);
    w.String(t.child_frame_id);
    w.Float64(t.x);
    w.Float64(t.y);
    w.Float64(t.z);
    w.QuaternionField(t.rotation);
  }
  return w.Take();
}

std::vector<uint8_t> EncodeExplorationMetrics(const Header& header,
                                              const ExplorationMetrics& metrics) {
  CdrWriter w;
  w.HeaderField(header);
  w.UInt32(metrics.step);
  w.Float64(metrics.coverage);
  w.Float64(metrics.overlap);
  return w.Take();
}

}  // namespace vorex::ros2
