#pragma once
// The ROS 2 messages that a vorex MCAP file holds: their topic names, their ros2msg schema texts
// and their CDR encoders.
//
// Schema texts: the top-level .msg definition first, then every type it depends on (once, in
// depth-first order), each after a line of 80 '=' and a line "MSG: pkg/Type", the format that
// rosbag2 writes and Foxglove, Lichtblick and the MCAP registry's `ros2msg` encoding read. Field
// types are written fully qualified ("std_msgs/Header header").
//
// CDR: plain (XCDR1) little-endian CDR, as ROS 2's rmw_cyclonedds and rmw_fastrtps publish it:
// the encapsulation header 00 01 00 00 (CDR_LE), then the fields in .msg order, each primitive
// aligned to its size relative to the first byte after the header, strings as a uint32 length
// counting the terminating NUL, the bytes and the NUL, sequences as a uint32 element count and
// the elements. The body after the header is byte for byte what Cyclone DDS's dds_stream_write
// produces for the types of proto/dds/ros2_types.idl (tested in ros2_messages_test.cc).
//
// Conventions (../shared/DESIGN.md): REP-103 frames, "map" for the merged map and
// "<robot>/base_link" for a robot; occupancy -1 unknown, 0 free, 100 occupied, row-major, row 0 at
// the bottom, the map's origin the world pose of cell (0, 0)'s outer corner.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/laser_scan.h"
#include "core/occupancy_grid.h"
#include "core/pose.h"

namespace vorex::ros2 {

// ---------------------------------------------------------------------------------------
// Topics and frames.

inline constexpr std::string_view kMapTopic = "/map";
inline constexpr std::string_view kTfTopic = "/tf";
inline constexpr std::string_view kMetricsTopic = "/vorex/metrics";
std::string PoseTopic(std::string_view robot);      // "/<robot>/pose"
std::string PathTopic(std::string_view robot);      // "/<robot>/path"
std::string GoalPoseTopic(std::string_view robot);  // "/<robot>/goal_pose"
std::string CellTopic(std::string_view robot);      // "/<robot>/cell"
// "/<robot>/cell_grid": a geodesic cell (map cells) as a nav_msgs/OccupancyGrid (core/cell_grid.h)
std::string CellGridTopic(std::string_view robot);
std::string ScanTopic(std::string_view robot);  // "/<robot>/scan"

inline constexpr std::string_view kMapFrame = "map";
std::string BaseLinkFrame(std::string_view robot);  // "<robot>/base_link"

// ---------------------------------------------------------------------------------------
// Types and their schemas.

inline constexpr std::string_view kOccupancyGridType = "nav_msgs/msg/OccupancyGrid";
inline constexpr std::string_view kPoseStampedType = "geometry_msgs/msg/PoseStamped";
inline constexpr std::string_view kPathType = "nav_msgs/msg/Path";
inline constexpr std::string_view kPolygonStampedType = "geometry_msgs/msg/PolygonStamped";
inline constexpr std::string_view kLaserScanType = "sensor_msgs/msg/LaserScan";
inline constexpr std::string_view kTfMessageType = "tf2_msgs/msg/TFMessage";
// vorex's own: std_msgs/Header header, uint32 step, float64 coverage, float64 overlap.
inline constexpr std::string_view kExplorationMetricsType = "vorex_msgs/msg/ExplorationMetrics";

// The ros2msg schema text of "type" (one of the k...Type names above) with its dependencies.
// Throws std::invalid_argument naming the type when it is not one of them.
std::string Ros2MsgDefinition(std::string_view type);

// ---------------------------------------------------------------------------------------
// Message values, in the shape of their ROS 2 types.

struct Time {
  int32_t sec = 0;       // [s]
  uint32_t nanosec = 0;  // [ns], in [0, 1e9)
};
// "ns" [ns] as a builtin_interfaces/Time; "ns" below 2^31 s (year 2038).
Time TimeOfNs(uint64_t ns);

struct Header {
  Time stamp;
  std::string frame_id;
};

struct Quaternion {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double w = 1.0;
};
// A rotation by "yaw" [rad] about z: (0, 0, sin(yaw / 2), cos(yaw / 2)) with w >= 0.
Quaternion YawToQuaternion(double yaw);

struct Pose {
  double x = 0.0;  // [m]
  double y = 0.0;  // [m]
  double z = 0.0;  // [m]
  Quaternion orientation;
};
// A planar pose (z = 0, orientation from the yaw).
Pose PoseOf(const Pose2& pose);

struct PoseStamped {
  Header header;
  Pose pose;
};

struct TransformStamped {
  Header header;  // the parent frame
  std::string child_frame_id;
  double x = 0.0;  // [m] translation
  double y = 0.0;  // [m]
  double z = 0.0;  // [m]
  Quaternion rotation;
};

struct ExplorationMetrics {
  uint32_t step = 0;      // decision rounds so far
  double coverage = 0.0;  // [0, 1] of the explorable free area
  double overlap = 0.0;   // [0, 1] of the explored area seen by more than one robot
};

// ---------------------------------------------------------------------------------------
// CDR encoders: each returns the whole serialized message, encapsulation header first.

// nav_msgs/OccupancyGrid of "map": info.map_load_time = header.stamp, resolution in float32,
// origin at the geometry's origin (z = 0, identity orientation), data row-major row 0 first.
std::vector<uint8_t> EncodeOccupancyGrid(const Header& header, const OccupancyGrid& map);
std::vector<uint8_t> EncodePoseStamped(const PoseStamped& pose);
std::vector<uint8_t> EncodePath(const Header& header, std::span<const PoseStamped> poses);
// geometry_msgs/PolygonStamped: the vertices in float32, z = 0.
std::vector<uint8_t> EncodePolygonStamped(const Header& header, std::span<const Point2> vertices);
// sensor_msgs/LaserScan: angle_max = angle_min + (n - 1) angle_increment, time_increment and
// scan_time 0, no intensities; the angles and range limits in float32.
std::vector<uint8_t> EncodeLaserScan(const Header& header, const LaserScan& scan);
std::vector<uint8_t> EncodeTfMessage(std::span<const TransformStamped> transforms);
std::vector<uint8_t> EncodeExplorationMetrics(const Header& header,
                                              const ExplorationMetrics& metrics);

// The plain CDR stream the encoders write (see the top of this file); for new encoders.
class CdrWriter {
 public:
  CdrWriter();  // the stream holds the encapsulation header
  void Int8(int8_t v) { Put(&v, 1); }
  void UInt32(uint32_t v) { Put(&v, 4); }
  void Int32(int32_t v) { Put(&v, 4); }
  void Float32(float v) { Put(&v, 4); }
  void Float64(double v) { Put(&v, 8); }
  void String(std::string_view s);
  void TimeField(const Time& t);
  void HeaderField(const Header& h);
  void QuaternionField(const Quaternion& q);
  void PoseField(const Pose& p);
  // A sequence's element count; its elements follow.
  void Count(size_t n);
  const std::vector<uint8_t>& bytes() const { return bytes_; }
  std::vector<uint8_t> Take() { return std::move(bytes_); }

 private:
  // Aligns to "size" (relative to after the header), then appends the value's little-endian
  // bytes (this host is little-endian: checked at compile time in the .cc).
  void Put(const void* value, size_t size);
  std::vector<uint8_t> bytes_;
};

}  // namespace vorex::ros2
