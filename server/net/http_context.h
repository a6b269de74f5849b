#pragma once

#include <algorithm>
#include <boost/asio/thread_pool.hpp>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/data_paths.h"
#include "server/api/controller.h"
#include "server/net/access.h"
#include "server/net/audit_log.h"
#include "server/net/control_lease.h"
#include "server/net/hub.h"
#include "server/net/metrics.h"
#include "server/net/security_headers.h"
#include "server/net/static_files.h"
#include "server/net/tls.h"

namespace teleop::server::net {

/// Settings of the HTTP + WebSocket server (DESIGN.md §7).
struct ServerOptions {
  std::string bind = "127.0.0.1";  ///< address to listen on
  unsigned short port = 8080;      ///< 0 picks an ephemeral port
  std::string token;               ///< operator token; empty means no one has control
  /// Readers: open (anyone who reaches the port; the default on loopback) or only with
  /// `observer_token` (or the operator token, or a session cookie for either).
  bool observers_open = true;
  std::string observer_token;                   ///< the read-only token when !observers_open
  std::chrono::seconds session_ttl{12 * 3600};  ///< a browser session cookie lasts this long
  /// The control lease lapses after this long without a heartbeat or call from its holder.
  std::chrono::milliseconds lease_timeout{5000};
  std::filesystem::path audit_path;          ///< audit.jsonl; empty: no audit log
  int max_failed_auth = 10;                  ///< failed authentications per address per minute
  int max_connections_per_address = 256;     ///< open connections per client address
  std::vector<std::string> allowed_origins;  ///< extra Origins allowed for control WebSockets
  /// PEM certificate chain and private key: both set, the port serves https:// and wss://
  /// only (TLS 1.2 at least, server/net/tls.h); both empty, plain http:// and ws://.
  std::filesystem::path tls_cert;
  std::filesystem::path tls_key;
  std::filesystem::path web_dir = common::WebDir();  ///< the page's folder
  std::vector<std::string> web_packages = {"three", "urdf-loader",
                                           "uplot"};  ///< node_modules served
  size_t header_limit = 16 * 1024;      ///< request line + headers, bytes (431 beyond)
  size_t body_limit = 1024 * 1024;      ///< request body, bytes (413 beyond)
  size_t ws_message_limit = 64 * 1024;  ///< client WebSocket message, bytes (error reply beyond)
  /// A request (line, headers and body) must arrive within this, else the connection
  /// closes: a client trickling bytes (slowloris) cannot hold a connection open.
  std::chrono::milliseconds request_timeout{30000};
  /// A response or WebSocket message the client does not take within this closes the
  /// connection (a client that stopped reading); checked every write_timeout / 4.
  std::chrono::milliseconds write_timeout{10000};
  /// A WebSocket with nothing received for this long is closed (pings go out at half).
  std::chrono::milliseconds ws_idle_timeout{300000};
  /// A WebSocket upgraded without a credential where one is needed must authenticate
  /// (rosbridge's auth op) within this, else it is closed.
  std::chrono::milliseconds ws_auth_deadline{10000};
  /// How WebSocket batches are written (WsBatchWriter): true, the publisher's thread sends
  /// each client's batch with one non-blocking sendmsg() (the rest from the strand); false,
  /// Beast's async_write of each message on the strand. A TLS stream can only take false.
  bool ws_direct_send = true;
  /// If set, called for every published message once it is out on a client's socket, with
  /// its topic and the steady-clock ns it reached the hub (a benchmark's probe). Called on
  /// any thread, concurrently; it must be quick and must not throw.
  std::function<void(const std::string& topic, int64_t published_ns)> on_written;
  int io_threads = 2;      ///< threads running the sockets
  int worker_threads = 2;  ///< threads running service calls (they may wait on the pipeline)
};

/// What every HTTP and WebSocket session shares; lives as long as the last session.
struct ServerContext {
  ServerContext(ServerOptions options_in, Controller& controller_in, std::shared_ptr<Hub> hub_in)
      : options(std::move(options_in)),
        controller(controller_in),
        hub(std::move(hub_in)),
        static_files(options.web_dir, options.web_packages),
        page_script_hashes(PageScriptHashes(options.web_dir)),
        access(Access::Options{options.token, options.observer_token, options.observers_open,
                               options.session_ttl, options.max_failed_auth,
                               std::chrono::seconds(60), options.max_connections_per_address}),
        lease(options.lease_timeout),
        audit(options.audit_path),
        tls(options.tls_cert.empty() ? nullptr
                                     : MakeServerTlsContext(options.tls_cert, options.tls_key)),
        workers(static_cast<size_t>(std::max(1, options.worker_threads))) {}

  ServerOptions options;
  Controller& controller;
  std::shared_ptr<Hub> hub;
  Metrics metrics;
  StaticFiles static_files;
  std::vector<std::string> page_script_hashes;  ///< the page's inline scripts, for its CSP
  Access access;                                ///< tokens, sessions, attempt and connection limits
  ControlLease lease;                           ///< one operator in control at a time
  AuditLog audit;                               ///< every control action
  std::unique_ptr<boost::asio::ssl::context> tls;  ///< null: plain HTTP
  boost::asio::thread_pool workers;                ///< runs Controller::Call off the socket threads
};

}  // namespace teleop::server::net
