#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "server/api/controller.h"
#include "server/api/services.h"
#include "server/net/http_context.h"

namespace teleop::server::net {

/// Who makes a service call: what the role check, the control lease and the audit log need.
struct Caller {
  Role role = Role::kObserver;
  std::string address;    ///< the client's IP address
  std::string id;         ///< lease identity: "ws:12", "session:ab12cd34", "lease:ID", or
                          ///< "call:ADDRESS" (a REST call holding the lease for itself only)
  std::string label;      ///< who, for people: "operator ws:12 (127.0.0.1)"
  std::string transport;  ///< "rest" or "ws"
};

/// Runs one call of `spec` (any transport) under the rules of DESIGN.md §7-8: the role
/// (403), the control lease for spec.needs_lease (409 naming the holder; a free lease is
/// taken by the caller, for a "call:" caller for this call only; a holder's every call is a
/// heartbeat), the server's own services (control.*, audit.get) answered here, every other
/// one by the controller (an exception is a 500). Every operator service called, and every
/// refusal, is appended to the audit log with the args summarised (AuditArgs). May block
/// on the controller: run it off the socket threads.
ServiceResult CallService(const ServiceSpec& spec, const nlohmann::json& args, const Caller& caller,
                          ServerContext& context);

/// Appends a refused authentication (`status` 401/403/429) from `address` to the audit log:
/// what was asked (`what`: a service name or a path) and why, never the credential.
void AuditRefusal(ServerContext& context, const std::string& address, const std::string& what,
                  const std::string& transport, int status, const std::string& reason);

}  // namespace teleop::server::net
