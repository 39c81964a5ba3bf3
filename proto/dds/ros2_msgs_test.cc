// proto/dds/ros2/vorex_msgs (the ROS 2 package) must declare, message for message, the same
// fields in the same order with the same types as proto/dds/vorex_msgs.idl, or a ROS 2 robot's
// samples would not be the CDR vorexd reads.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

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

// The IDL's type in .msg spelling.
std::string MsgType(std::string idl, std::string& name) {
  static const std::map<std::string, std::string> kPrimitives = {
      {"uint32", "uint32"}, {"uint64", "uint64"}, {"double", "float64"},
      {"string", "string"}, {"boolean", "bool"},  {"octet", "uint8"}};
  std::string array;
  const size_t bracket = name.find('[');
  if (bracket != std::string::npos) {
    array = name.substr(bracket);
    name = name.substr(0, bracket);
  }
  std::smatch m;
  if (std::regex_match(idl, m, std::regex(R"(sequence<(.*)>)"))) {
    idl = m[1];
    array = "[]";
  }
  if (auto it = kPrimitives.find(idl); it != kPrimitives.end()) return it->second + array;
  if (std::regex_match(idl, m, std::regex(R"(vorex_msgs::msg::dds_::(\w+)_)"))) {
    return std::string(m[1]) + array;
  }
  if (std::regex_match(idl, m, std::regex(R"((\w+)::msg::dds_::(\w+)_)"))) {
    return std::string(m[1]) + "/" + std::string(m[2]) + array;
  }
  return "?" + idl;
}

std::map<std::string, Fields> IdlStructs() {
  std::string idl = std::regex_replace(Read(Dir() / "vorex_msgs.idl"), std::regex("//[^\n]*"), "");
  idl = idl.substr(idl.find("module vorex_msgs"));
  std::map<std::string, Fields> out;
  const std::regex structs(R"(struct (\w+)_ \{([^}]*)\};)");
  for (auto it = std::sregex_iterator(idl.begin(), idl.end(), structs); it != std::sregex_iterator();
       ++it) {
    Fields fields;
    std::stringstream body((*it)[2].str());
    std::string decl;
    while (std::getline(body, decl, ';')) {
      std::smatch m;
      if (!std::regex_search(decl, m, std::regex(R"((\S+)\s+(\S+)\s*$)"))) continue;
      std::string name = m[2];
      const std::string type = MsgType(m[1], name);
      fields.emplace_back(type, name);
    }
    out[(*it)[1]] = fields;
  }
  return out;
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
  ASSERT_GE(idl.size(), 13u);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(Dir() / "ros2" / "vorex_msgs" / "msg")) {
    const std::string name = entry.path().stem().string();
    ++files;
    auto it = idl.find(name);
    ASSERT_NE(it, idl.end()) << name << ".msg has no struct " << name << "_ in vorex_msgs.idl";
    EXPECT_EQ(MsgFields(entry.path()), it->second) << name;
  }
  EXPECT_EQ(static_cast<size_t>(files), idl.size()) << "a struct of vorex_msgs.idl has no .msg";
}

}  // namespace
