#include "server/api/services.h"

#include <algorithm>
#include <optional>

#include "server/api/service_table.h"

namespace teleop::server {

namespace {

using nlohmann::json;

/// The segment of `path` that the "{id}" segment of `pattern` matches, if `pattern` has one
/// and every other segment is equal.
std::optional<std::string> MatchTemplate(std::string_view pattern, std::string_view path) {
  constexpr std::string_view kId = "{id}";
  const size_t at = pattern.find(kId);
  if (at == std::string_view::npos) return std::nullopt;
  const std::string_view before = pattern.substr(0, at), after = pattern.substr(at + kId.size());
  if (path.size() <= before.size() + after.size() || !path.starts_with(before) ||
      !path.ends_with(after))
    return std::nullopt;
  const std::string_view id =
      path.substr(before.size(), path.size() - before.size() - after.size());
  if (id.find('/') != std::string_view::npos) return std::nullopt;
  return std::string(id);
}

bool HasType(const json& value, const std::string& type) {
  if (type == "object") return value.is_object();
  if (type == "array") return value.is_array();
  if (type == "string") return value.is_string();
  if (type == "boolean") return value.is_boolean();
  if (type == "integer") return value.is_number_integer();
  if (type == "number") return value.is_number();
  if (type == "null") return value.is_null();
  return false;
}

}  // namespace

const std::vector<ServiceSpec>& Services() {
  static const std::vector<ServiceSpec> kServices = BuildServices();
  return kServices;
}

const ServiceSpec* FindService(std::string_view name) {
  for (const auto& spec : Services())
    if (spec.name == name) return &spec;
  return nullptr;
}

const ServiceSpec* FindServiceByRosName(std::string_view ros_name) {
  for (const auto& spec : Services())
    if (spec.ros_name == ros_name || (!spec.ros_alias.empty() && spec.ros_alias == ros_name))
      return &spec;
  return nullptr;
}

const ServiceSpec* ResolveService(std::string_view name) {
  return name.starts_with('/') ? FindServiceByRosName(name) : FindService(name);
}

const ServiceSpec* FindServiceByHttp(HttpMethod method, std::string_view path, std::string* id) {
  if (id) id->clear();
  for (const auto& spec : Services())
    if (spec.method == method && spec.path == path) return &spec;
  for (const auto& spec : Services()) {
    if (spec.method != method) continue;
    if (auto matched = MatchTemplate(spec.path, path)) {
      if (id) *id = std::move(*matched);
      return &spec;
    }
  }
  return nullptr;
}

std::vector<const ServiceSpec*> ServicesAtPath(std::string_view path) {
  std::vector<const ServiceSpec*> found;
  for (const auto& spec : Services())
    if (spec.path == path) found.push_back(&spec);
  if (!found.empty()) return found;
  for (const auto& spec : Services())
    if (MatchTemplate(spec.path, path)) found.push_back(&spec);
  return found;
}

std::string_view HttpMethodName(HttpMethod method) {
  switch (method) {
    case HttpMethod::kGet:
      return "GET";
    case HttpMethod::kPut:
      return "PUT";
    case HttpMethod::kPost:
      return "POST";
    case HttpMethod::kDelete:
      return "DELETE";
  }
  return "";
}

std::string_view RoleName(Role role) { return role == Role::kOperator ? "operator" : "observer"; }

std::string SchemaViolation(const json& schema, const json& value) {
  const std::string type = schema.value("type", "");
  if (!type.empty() && !HasType(value, type)) return "must be of type " + type;
  if (!value.is_object()) return "";
  const json required = schema.value("required", json::array());
  for (const auto& key : required) {
    if (!value.contains(key.get<std::string>())) return "needs '" + key.get<std::string>() + "'";
  }
  const json properties = schema.value("properties", json::object());
  for (const auto& [key, property] : properties.items()) {
    const std::string want = property.value("type", "");
    if (value.contains(key) && !want.empty() && !HasType(value[key], want))
      return "'" + key + "' must be of type " + want;
  }
  return "";
}

json AuditArgs(const ServiceSpec& spec, const json& args) {
  json summary = {{"keys", json::array()}};
  if (!args.is_object()) return summary;
  for (const auto& item : args.items()) {
    const std::string& key = item.key();
    const json& value = item.value();
    summary["keys"].push_back(key);  // items() of an nlohmann object run in key order
    const auto listed = [&key](const std::vector<std::string>& keys) {
      return std::find(keys.begin(), keys.end(), key) != keys.end();
    };
    // Never a strict dump: args may hold invalid UTF-8 (the audit log must not throw on it).
    const auto dumped_size = [](const json& v) {
      return v.dump(-1, ' ', false, json::error_handler_t::replace).size();
    };
    const bool small = value.is_primitive() && (!value.is_string() || dumped_size(value) <= 256);
    if (listed(spec.audit.keep) && small) {
      summary["values"][key] = value;
    } else if (listed(spec.audit.keep) || listed(spec.audit.size)) {
      summary["bytes"][key] =
          value.is_string() ? value.get_ref<const std::string&>().size() : dumped_size(value);
    }
  }
  return summary;
}

const std::vector<TopicSpec>& Topics() {
  static const std::vector<TopicSpec> kTopics = BuildTopics();
  return kTopics;
}

const TopicSpec* FindTopic(std::string_view name) {
  for (const auto& topic : Topics())
    if (topic.name == name) return &topic;
  return nullptr;
}

}  // namespace teleop::server
