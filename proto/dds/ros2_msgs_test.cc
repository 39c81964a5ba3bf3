// proto/dds/ros2/vorex_msgs (the ROS 2 package) must declare, message for message, the same
// fields in the same order with the same types as proto/dds/vorex_msgs.idl, or a ROS 2 robot's
// samples would not be the CDR vorexd reads. Likewise proto/dds/ros2_types.idl and ROS 2's own
// .msg files (as proto/ros2_messages.h has them for the MCAP export).

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "proto/ros2_messages.h"

namespace {

using Fields = std::vector<std::pair<std::string, std::string>>;  // (type, name), in order

std::string Read(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::filesystem::path Dir() {
  const char* root = std::getenv("VOREX_SOURCE_DIR");
  return std::filesystem::path(root == nullptr ? "." : root) / "proto" / "dds";
}

// Without the prefix "prefix" and the suffix "suffix", or "" when "s" does not have both.
std::string Between(const std::string& s, const std::string& prefix, const std::string& suffix) {
  if (s.size() < prefix.size() + suffix.size() || s.compare(0, prefix.size(), prefix) != 0 ||
      s.compare(s.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return "";
  }
  return s.substr(prefix.size(), s.size() - prefix.size() - suffix.size());
}

// The IDL's type in .msg spelling; "name" loses its array bounds to the type.
std::string MsgType(std::string idl, std::string& name) {
  static const std::map<std::string, std::string> kPrimitives = {
      {"uint32", "uint32"}, {"uint64", "uint64"}, {"double", "float64"},
      {"string", "string"}, {"boolean", "bool"},  {"octet", "uint8"},
      {"int32", "int32"},   {"float", "float32"}, {"int8", "int8"}};
  std::string array;
  const size_t bracket = name.find('[');
  if (bracket != std::string::npos) {
    array = name.substr(bracket);
    name = name.substr(0, bracket);
  }
  if (const std::string element = Between(idl, "sequence<", ">"); !element.empty()) {
    idl = element;
    array = "[]";
  }
  if (auto it = kPrimitives.find(idl); it != kPrimitives.end()) return it->second + array;
  if (const std::string own = Between(idl, "vorex_msgs::msg::dds_::", "_"); !own.empty()) {
    return own + array;
  }
  const size_t sep = idl.find("::msg::dds_::");
  if (sep != std::string::npos && idl.back() == '_') {
    return idl.substr(0, sep) + "/" + idl.substr(sep + 13, idl.size() - sep - 14) + array;
  }
  return "?" + idl;
}

// The IDL without its // comments.
std::string WithoutComments(const std::string& text) {
  std::string out;
  std::stringstream in(text);
  std::string line;
  while (std::getline(in, line)) out += line.substr(0, line.find("//")) + "\n";
  return out;
}

// The structs of "idl" (without comments), by name without the trailing "_", in "prefix"
// ("Hello_" is "Hello", or "geometry_msgs/Pose" with prefix "geometry_msgs/").
void AddStructs(const std::string& idl, const std::string& prefix,
                std::map<std::string, Fields>& out) {
  for (size_t at = idl.find("struct "); at != std::string::npos; at = idl.find("struct ", at)) {
    const size_t open = idl.find('{', at);
    const size_t close = idl.find("};", open);
    std::stringstream head(idl.substr(at, open - at));
    std::string keyword, type_name;
    head >> keyword >> type_name;
    Fields fields;
    std::stringstream body(idl.substr(open + 1, close - open - 1));
    std::string decl;
    while (std::getline(body, decl, ';')) {
      std::stringstream words(decl);
      std::string type, name;
      if (!(words >> type >> name)) continue;
      type = MsgType(type, name);
      fields.emplace_back(type, name);
    }
    out[prefix + type_name.substr(0, type_name.size() - 1)] = fields;
    at = close;
  }
}

std::map<std::string, Fields> IdlStructs() {
  std::string idl = WithoutComments(Read(Dir() / "vorex_msgs.idl"));
  std::map<std::string, Fields> out;
  AddStructs(idl.substr(idl.find("module vorex_msgs")), "", out);
  return out;
}

// ros2_types.idl's structs, by "pkg/Type".
std::map<std::string, Fields> Ros2IdlStructs() {
  const std::string idl = WithoutComments(Read(Dir() / "ros2_types.idl"));
  std::map<std::string, Fields> out;
  const std::string tail = " { module msg { module dds_ {";
  for (size_t at = idl.find("module "); at != std::string::npos; at = idl.find("module ", at)) {
    const size_t name_end = idl.find(tail, at);
    if (name_end == std::string::npos) break;
    const std::string package = idl.substr(at + 7, name_end - at - 7);
    const size_t end = idl.find("}; }; };", name_end);
    AddStructs(idl.substr(name_end, end - name_end), package + "/", out);
    at = end;
  }
  return out;
}

// The fields of each "pkg/Type" of the .msg text "text" (the top-level type's first, named
// "top"; then each "MSG: pkg/Type" section's).
void AddMsgSections(const std::string& text, const std::string& top,
                    std::map<std::string, Fields>& out) {
  std::stringstream in(text);
  std::string line, current = top;
  while (std::getline(in, line)) {
    if (line.starts_with("===")) continue;
    if (line.starts_with("MSG: ")) {
      current = line.substr(5);
      out[current].clear();
      continue;
    }
    line = line.substr(0, line.find('#'));
    std::stringstream words(line);
    std::string type, name;
    if (words >> type >> name) out[current].emplace_back(type, name);
  }
}

Fields MsgFields(const std::filesystem::path& path) {
  Fields fields;
  std::stringstream in(Read(path));
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));
    std::stringstream words(line);
    std::string type, name;
    if (words >> type >> name) fields.emplace_back(type, name);
  }
  return fields;
}

TEST(Ros2MsgsTest, EveryMsgFileDeclaresTheIdlStructsFieldsInOrder) {
  const std::map<std::string, Fields> idl = IdlStructs();
  ASSERT_GE(idl.size(), 14u);
  int files = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(Dir() / "ros2" / "vorex_msgs" / "msg")) {
    const std::string name = entry.path().stem().string();
    ++files;
    auto it = idl.find(name);
    ASSERT_NE(it, idl.end()) << name << ".msg has no struct " << name << "_ in vorex_msgs.idl";
    EXPECT_EQ(MsgFields(entry.path()), it->second) << name;
  }
  EXPECT_EQ(static_cast<size_t>(files), idl.size()) << "a struct of vorex_msgs.idl has no .msg";
}

TEST(Ros2MsgsTest, TheRos2TypesIdlDeclaresRos2sFieldsInOrder) {
  // ROS 2's .msg files of every topic type the MCAP export writes, with their dependencies.
  std::map<std::string, Fields> msgs;
  for (std::string_view type : {vorex::ros2::kTfMessageType, vorex::ros2::kOccupancyGridType,
                                vorex::ros2::kPoseStampedType, vorex::ros2::kLaserScanType}) {
    const std::string key = std::string(type.substr(0, type.find('/'))) + "/" +
                            std::string(type.substr(type.rfind('/') + 1));
    AddMsgSections(vorex::ros2::Ros2MsgDefinition(type), key, msgs);
  }
  int checked = 0;
  for (const auto& [name, fields] : Ros2IdlStructs()) {
    auto it = msgs.find(name);
    if (it == msgs.end()) continue;  // geometry_msgs/Pose2D: not exported
    ++checked;
    EXPECT_EQ(fields, it->second) << name;
  }
  for (const char* needed : {"tf2_msgs/TFMessage", "geometry_msgs/TransformStamped",
                             "geometry_msgs/Transform", "geometry_msgs/Vector3"}) {
    EXPECT_TRUE(msgs.contains(needed) && Ros2IdlStructs().contains(needed)) << needed;
  }
  EXPECT_GE(checked, 13);
}

TEST(Ros2MsgsTest, ThePackageExplainsItselfWithoutFilesOutsideIt) {
  // A robot vendor gets the ROS 2 package alone: nothing in it may send the reader elsewhere.
  const std::filesystem::path package = Dir() / "ros2" / "vorex_msgs";
  ASSERT_TRUE(std::filesystem::exists(package / "README.md"));
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(package)) {
    if (!entry.is_regular_file()) continue;
    ++files;
    const std::string text = Read(entry.path());
    for (const char* outside : {"proto/", ".idl", "vorex.proto"}) {
      EXPECT_EQ(text.find(outside), std::string::npos)
          << entry.path().filename() << " refers to " << outside;
    }
  }
  EXPECT_GE(files, 17);  // 14 .msg, CMakeLists.txt, package.xml, README.md
  const std::string readme = Read(package / "README.md");
  for (const char* term : {"seq", "observations_before", "await_discovery", "participant_guid",
                           "/vorex/hello", "REP-117"}) {
    EXPECT_NE(readme.find(term), std::string::npos) << "README.md does not explain " << term;
  }
}

}  // namespace
