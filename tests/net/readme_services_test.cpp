// The README's service table is generated from server/api/services.h: this test renders
// it and fails, printing the expected table, when README.md's copy differs.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "server/api/services.h"

namespace teleop::server {
namespace {

constexpr std::string_view kBegin = "<!-- services:begin -->";
constexpr std::string_view kEnd = "<!-- services:end -->";

/// The args column: the schema's description, else its properties ({"key"?: type}).
std::string ArgsCell(const ServiceSpec& spec) {
  const nlohmann::json& schema = spec.request_schema;
  if (schema.contains("description")) return schema["description"];
  if (!schema.contains("properties")) return "—";
  const nlohmann::json required = schema.value("required", nlohmann::json::array());
  std::string cell = "`{";
  for (const auto& [key, property] : schema["properties"].items()) {
    if (cell.size() > 2) cell += ", ";
    const bool needed = std::find(required.begin(), required.end(), key) != required.end();
    cell += "\"" + key + "\"" + (needed ? "" : "?") + ": " + property["type"].get<std::string>();
  }
  return cell + "}`";
}

std::string RoleCell(const ServiceSpec& spec) {
  std::string cell(RoleName(spec.role));
  if (spec.needs_lease) cell += ", lease";
  return cell;
}

std::string RenderServiceTable() {
  std::string out =
      "| service | REST `/api/v1/…` | ROS service (type) | role | args | what it does |\n"
      "|---|---|---|---|---|---|\n";
  for (const auto& spec : Services()) {
    std::string ros = "`" + spec.ros_name + "`";
    if (!spec.ros_alias.empty()) ros += ", `" + spec.ros_alias + "`";
    out += "| `" + spec.name + "` | `" + std::string(HttpMethodName(spec.method)) + " " +
           spec.path + "` | " + ros + " (`" + spec.ros_type + "`) | " + RoleCell(spec) + " | " +
           ArgsCell(spec) + " | " + spec.summary + " |\n";
  }
  return out;
}

TEST(ReadmeServices, TableMatchesTheServiceTable) {
  std::ifstream in(std::string(TELEOP_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in) << "README.md not readable";
  std::stringstream text;
  text << in.rdbuf();
  const std::string readme = text.str();
  const size_t begin = readme.find(kBegin);
  const size_t end = readme.find(kEnd);
  const std::string expected = RenderServiceTable();
  ASSERT_TRUE(begin != std::string::npos && end != std::string::npos && begin < end)
      << "README.md needs the service table between " << kBegin << " and " << kEnd << ":\n"
      << expected;
  const size_t from = begin + kBegin.size() + 1;  // after the marker's line
  const std::string actual = readme.substr(from, end - from);
  // BH4_UPDATE_README=1 writes the table into README.md (for whoever changed the table).
  if (const char* update = std::getenv("BH4_UPDATE_README"); update && actual != expected) {
    std::ofstream out(std::string(TELEOP_SOURCE_DIR) + "/README.md", std::ios::binary);
    out << readme.substr(0, from) << expected << readme.substr(end);
  }
  EXPECT_EQ(actual, expected) << "README.md's service table differs; it should read:\n" << expected;
}

TEST(ReadmeServices, EveryServiceHasOneRow) {
  const std::string table = RenderServiceTable();
  for (const auto& spec : Services())
    EXPECT_NE(table.find("| `" + spec.name + "` |"), std::string::npos) << spec.name;
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'),
            static_cast<std::ptrdiff_t>(Services().size() + 2));
}

}  // namespace
}  // namespace teleop::server
