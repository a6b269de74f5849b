#include "server/api/services.h"

#include <gtest/gtest.h>

#include <set>
#include <utility>

#include "server/net/hub.h"

namespace teleop::server {
namespace {

using nlohmann::json;

TEST(ServiceTable, NamesRosNamesAndRoutesAreUnique) {
  std::set<std::string> names, ros_names;
  std::set<std::pair<HttpMethod, std::string>> routes;
  for (const auto& spec : Services()) {
    EXPECT_TRUE(names.insert(spec.name).second) << spec.name;
    EXPECT_TRUE(ros_names.insert(spec.ros_name).second) << spec.ros_name;
    if (!spec.ros_alias.empty()) {
      EXPECT_TRUE(ros_names.insert(spec.ros_alias).second) << spec.ros_alias;
    }
    EXPECT_TRUE(routes.insert({spec.method, spec.path}).second) << spec.path;
  }
  EXPECT_EQ(names.size(), 36u);
}

TEST(ServiceTable, RosNamesFollowTheRule) {
  for (const auto& spec : Services()) {
    std::string expected = "/bh4/" + spec.name;
    for (char& c : expected)
      if (c == '.') c = '/';
    EXPECT_EQ(spec.ros_name, expected);
  }
  EXPECT_EQ(FindService("state.get")->ros_name, "/bh4/state/get");
  EXPECT_EQ(FindService("estop")->ros_alias, "/estop");
  EXPECT_EQ(FindService("resume")->ros_alias, "/resume");
  EXPECT_EQ(FindService("init")->ros_alias, "");
}

// The network's own services (the lease itself, audit, sessions) are exempt: they are how a
// caller gets the lease, and a session starts without any role.
TEST(ServiceTable, EveryMutatingServiceNeedsTheOperatorAndTheLeaseButEstop) {
  for (const auto& spec : Services()) {
    if (spec.network) continue;
    const bool mutating = spec.method != HttpMethod::kGet;
    EXPECT_EQ(spec.role, mutating ? Role::kOperator : Role::kObserver) << spec.name;
    EXPECT_EQ(spec.needs_lease, mutating && spec.name != "estop") << spec.name;
    EXPECT_EQ(spec.body == BodyKind::kNone, !mutating) << spec.name;
  }
  const ServiceSpec* estop = FindService("estop");
  ASSERT_NE(estop, nullptr);
  EXPECT_EQ(estop->role, Role::kOperator);
  EXPECT_FALSE(estop->needs_lease);
  EXPECT_TRUE(FindService("resume")->needs_lease);
}

TEST(ServiceTable, TriggerServicesTakeNoArguments) {
  std::set<std::string> triggers;
  for (const auto& spec : Services()) {
    if (spec.ros_type == "std_srvs/Trigger") {
      triggers.insert(spec.name);
      EXPECT_FALSE(spec.request_schema.contains("required")) << spec.name;
    } else {
      EXPECT_EQ(spec.ros_type, "bh4_teleop/Json") << spec.name;
    }
  }
  EXPECT_EQ(triggers, (std::set<std::string>{"estop", "init", "record.stop", "resume"}));
}

TEST(ServiceTable, SchemasAreObjectsWithTypedRequiredKeys) {
  for (const auto& spec : Services()) {
    for (const json* schema : {&spec.request_schema, &spec.response_schema}) {
      EXPECT_EQ((*schema)["type"], "object") << spec.name;
      for (const auto& key : schema->value("required", json::array()))
        EXPECT_TRUE((*schema)["properties"].contains(key.get<std::string>())) << spec.name;
    }
    EXPECT_EQ(SchemaViolation(spec.request_schema, json::array()), "must be of type object");
  }
}

TEST(ServiceTable, LookupsFindTheSameEntry) {
  const ServiceSpec* estop = FindService("estop");
  ASSERT_NE(estop, nullptr);
  EXPECT_EQ(FindServiceByRosName("/estop"), estop);
  EXPECT_EQ(FindServiceByRosName("/bh4/estop"), estop);
  EXPECT_EQ(ResolveService("/estop"), estop);
  EXPECT_EQ(ResolveService("estop"), estop);
  EXPECT_EQ(FindServiceByHttp(HttpMethod::kPost, "estop"), estop);
  EXPECT_EQ(FindServiceByHttp(HttpMethod::kGet, "estop"), nullptr);
  EXPECT_EQ(ResolveService("/bh4/calibration/capture"), FindService("calibration.capture"));
  EXPECT_EQ(FindServiceByHttp(HttpMethod::kPost, "calibration/capture")->name,
            "calibration.capture");
  EXPECT_EQ(ResolveService("/state.get"), nullptr);
  EXPECT_EQ(ResolveService("bh4/state/get"), nullptr);
  EXPECT_EQ(ResolveService(""), nullptr);
  EXPECT_EQ(FindServiceByRosName("/init/"), nullptr);
  const auto config = ServicesAtPath("config");
  ASSERT_EQ(config.size(), 2u);
  EXPECT_EQ(config[0]->name, "config.get");
  EXPECT_EQ(config[1]->name, "config.put");
  EXPECT_TRUE(ServicesAtPath("robot/urdf").empty());
  EXPECT_EQ(HttpMethodName(HttpMethod::kPut), "PUT");
  EXPECT_EQ(RoleName(Role::kObserver), "observer");
}

TEST(ServiceTable, SchemaViolationNamesTheMissingOrWrongKey) {
  const ServiceSpec& record = *FindService("record.start");
  EXPECT_EQ(SchemaViolation(record.request_schema, json::object()), "needs 'dir'");
  EXPECT_EQ(SchemaViolation(record.request_schema, {{"dir", 3}}), "'dir' must be of type string");
  EXPECT_EQ(SchemaViolation(record.request_schema, {{"dir", "/tmp/r"}, {"extra", 1}}), "");
  const ServiceSpec& clutch = *FindService("clutch");
  EXPECT_EQ(SchemaViolation(clutch.request_schema, {{"engaged", "yes"}}),
            "'engaged' must be of type boolean");
  EXPECT_EQ(SchemaViolation(clutch.response_schema, {{"engaged", true}}), "");
  const ServiceSpec& save = *FindService("config.save");
  EXPECT_EQ(SchemaViolation(save.request_schema, json::object()), "");  // path is optional
  EXPECT_EQ(SchemaViolation(save.request_schema, {{"path", false}}),
            "'path' must be of type string");
  const ServiceSpec& solve = *FindService("calibration.solve");
  EXPECT_EQ(SchemaViolation(solve.response_schema, {{"rms", 0.2},
                                                    {"epipolar_error", 0.1},
                                                    {"baseline_m", 0.06},
                                                    {"pairs_used", 12.5},
                                                    {"report", json::object()}}),
            "'pairs_used' must be of type integer");
  EXPECT_EQ(SchemaViolation(
                solve.response_schema,
                {{"rms", 0.2}, {"epipolar_error", 0.1}, {"baseline_m", 0.06}, {"pairs_used", 12}}),
            "needs 'report'");
}

TEST(ServiceTable, AuditKeepsListedValuesAndReducesBlobsToTheirSize) {
  const std::string yaml(5000, 'y');
  const json put = AuditArgs(*FindService("calibration.put"), {{"yaml", yaml}});
  EXPECT_EQ(put, json({{"keys", {"yaml"}}, {"bytes", {{"yaml", 5000}}}}));
  const json record = AuditArgs(*FindService("record.start"), {{"dir", "/tmp/r"}, {"x", 1}});
  EXPECT_EQ(record, json({{"keys", {"dir", "x"}}, {"values", {{"dir", "/tmp/r"}}}}));
  const json long_dir = AuditArgs(*FindService("record.start"), {{"dir", std::string(300, 'd')}});
  EXPECT_EQ(long_dir["bytes"]["dir"], 300);
  EXPECT_FALSE(long_dir.contains("values"));
  const json config = AuditArgs(*FindService("config.put"), {{"filter", {{"beta", 3}}}});
  EXPECT_EQ(config, json({{"keys", {"filter"}}}));
  EXPECT_EQ(AuditArgs(*FindService("estop"), json::array()), json({{"keys", json::array()}}));
}

TEST(TopicTable, NamesTypesAndPeriodicTopics) {
  std::set<std::string> names;
  std::vector<std::string> periodic;
  for (const auto& topic : Topics()) {
    EXPECT_TRUE(names.insert(topic.name).second) << topic.name;
    EXPECT_EQ(topic.binary, topic.name == "/camera/left" || topic.name == "/camera/right")
        << topic.name;
    EXPECT_EQ(topic.schema["type"], "object") << topic.name;
    EXPECT_FALSE(topic.type.empty());
    if (topic.periodic) periodic.push_back(topic.name);
  }
  EXPECT_LE(Topics().size(), 64u);  // a session's subscriptions are one 64-bit mask
  EXPECT_EQ(Topics()[0].name, "/hand/joint_states");  // the hub's latency probe topic
  EXPECT_EQ(FindTopic("/hand/joint_states")->type, "sensor_msgs/msg/JointState");
  EXPECT_EQ(FindTopic("/camera/left")->type, "bh4_teleop/msg/JpegFrame");
  EXPECT_EQ(FindTopic("/nope"), nullptr);
  EXPECT_EQ(periodic, (std::vector<std::string>{"/hand/joint_states", "/vision/markers", "/status",
                                                "/scene", "/stats"}));
  std::vector<std::string> all;
  for (const auto& topic : Topics()) all.push_back(topic.name);
  EXPECT_EQ(net::Hub::Topics(), all);
  EXPECT_TRUE(net::Hub::IsTopic("/calibration/board"));
  EXPECT_TRUE(net::Hub::IsTopic("/tf"));
  EXPECT_FALSE(net::Hub::IsTopic("/tf_static"));
}

}  // namespace
}  // namespace teleop::server
