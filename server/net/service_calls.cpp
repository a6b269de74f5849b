#include "server/net/service_calls.h"

#include <algorithm>

#include "common/steady_clock.h"

namespace teleop::server::net {

namespace {

nlohmann::json ControlState(ServerContext& context, const Caller& caller) {
  return context.lease.State(common::SteadyNowNs(), caller.id);
}

ServiceResult LeaseHeld(ServerContext& context) {
  const auto holder = context.lease.HolderLabel(common::SteadyNowNs());
  return ServiceResult::Error(
      409, "lease_held",
      "control is held by " + holder.value_or("another operator") +
          ": ask for a takeover (control.takeover) or wait until it is released");
}

ServiceResult CallNetworkService(const ServiceSpec& spec, const nlohmann::json& args,
                                 const Caller& caller, ServerContext& context) {
  const int64_t now = common::SteadyNowNs();
  ControlLease& lease = context.lease;
  if (spec.name == "control.get") return ServiceResult::Ok(ControlState(context, caller));
  if (spec.name == "audit.get") {
    const int64_t limit = args.contains("limit") && args["limit"].is_number_integer()
                              ? args["limit"].get<int64_t>()
                              : 100;
    if (limit < 1 || limit > 1000)
      return ServiceResult::Error(400, "bad_request", "'limit' must be 1..1000");
    return ServiceResult::Ok({{"entries", context.audit.Tail(static_cast<size_t>(limit))},
                              {"file", context.audit.path().string()}});
  }
  if (caller.id.starts_with("call:"))
    return ServiceResult::Error(400, "no_lease_identity",
                                spec.name +
                                    " needs a lease identity: call control.acquire "
                                    "first and send its lease id as X-Control-Lease");
  bool ok = false;
  if (spec.name == "control.acquire") {
    ok = lease.Acquire(caller.id, caller.label, now);
    if (!ok) return LeaseHeld(context);
  } else if (spec.name == "control.heartbeat") {
    ok = lease.Touch(caller.id, now);
    if (!ok) return ServiceResult::Error(409, "not_holder", "you do not hold control (any more)");
  } else if (spec.name == "control.release") {
    ok = lease.Release(caller.id, now);
  } else if (spec.name == "control.takeover") {
    lease.RequestTakeover(caller.id, caller.label, now);
  } else if (spec.name == "control.grant") {
    if (!lease.Grant(caller.id, now))
      return ServiceResult::Error(409, "nothing_to_grant",
                                  "you do not hold control, or no one asked to take over");
  } else {
    return ServiceResult::Error(400, "rest_only", spec.name + " is a REST call (cookies)");
  }
  nlohmann::json state = ControlState(context, caller);
  if (spec.name == "control.acquire" && caller.id.starts_with("lease:"))
    state["lease"] = caller.id.substr(6);
  return ServiceResult::Ok(state);
}

}  // namespace

void AuditRefusal(ServerContext& context, const std::string& address, const std::string& what,
                  const std::string& transport, int status, const std::string& reason) {
  context.audit.Append({{"event", "refused"},
                        {"service", what},
                        {"client", address},
                        {"transport", transport},
                        {"status", status},
                        {"ok", false},
                        {"reason", reason}});
}

ServiceResult CallService(const ServiceSpec& spec, const nlohmann::json& args, const Caller& caller,
                          ServerContext& context) {
  ServiceResult result;
  bool temporary_lease = false;
  if (spec.role == Role::kOperator && caller.role != Role::kOperator) {
    result = ServiceResult::Error(403, "forbidden",
                                  "service '" + spec.name + "' needs the operator role");
  } else if (spec.network) {
    result = CallNetworkService(spec, args, caller, context);
  } else {
    const int64_t now = common::SteadyNowNs();
    if (caller.role == Role::kOperator) context.lease.Touch(caller.id, now);
    bool allowed = true;
    if (spec.needs_lease && !context.lease.Touch(caller.id, now)) {
      allowed = context.lease.Acquire(caller.id, caller.label, now);
      temporary_lease = allowed && caller.id.starts_with("call:");
    }
    if (!allowed) {
      result = LeaseHeld(context);
    } else {
      try {
        result = context.controller.Call(spec.name, args);
      } catch (const std::exception& e) {
        result = ServiceResult::Error(500, "internal", e.what());
      }
    }
  }
  if (spec.role == Role::kOperator || result.status == 403 || result.status == 409) {
    const auto holder = context.lease.HolderLabel(common::SteadyNowNs());
    nlohmann::json entry = {{"event", "call"},
                            {"service", spec.name},
                            {"args", AuditArgs(spec, args)},
                            {"role", std::string(RoleName(caller.role))},
                            {"caller", caller.label},
                            {"client", caller.address},
                            {"transport", caller.transport},
                            {"lease_holder", holder ? nlohmann::json(*holder) : nlohmann::json()},
                            {"status", result.status},
                            {"ok", result.status < 300}};
    if (result.status >= 300 && result.body.contains("error"))
      entry["reason"] = result.body["error"].value("message", "");
    context.audit.Append(std::move(entry));
  }
  if (temporary_lease) context.lease.Release(caller.id, common::SteadyNowNs());
  return result;
}

}  // namespace teleop::server::net
