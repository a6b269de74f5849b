# The network: Beast HTTP/WebSocket, REST routing, the hub, auth, metrics. Never OpenCV,
# Eigen or the application (checked by cmake/check_dependencies.cmake).
add_library(teleop_net
  access.cpp
  audit_log.cpp
  auth.cpp
  connection_start.cpp
  control_lease.cpp
  foxglove_protocol.cpp
  http_server.cpp
  http_session.cpp
  hub.cpp
  listener.cpp
  metrics.cpp
  rest_auth.cpp
  rest_routes.cpp
  rosapi.cpp
  rosbridge_protocol.cpp
  security_headers.cpp
  service_calls.cpp
  static_files.cpp
  tls.cpp
  websocket_connection.cpp
  websocket_session.cpp
  websocket_session_write.cpp
  ws_batch_writer.cpp
  ws_client.cpp
  ws_framing.cpp)
target_include_directories(teleop_net PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_net
  PUBLIC teleop_api teleop_common Boost::headers nlohmann_json::nlohmann_json Threads::Threads OpenSSL::SSL OpenSSL::Crypto
  PRIVATE teleop_options)
# Beast's TLS and WebSocket templates under ASan: websocket_connection.cpp compiles in 107 s at
# -O0 against 260 s at -O1 (scripts/lib.sh sets this for the sanitizer and fuzz build).
if(TELEOP_NET_O0)
  target_compile_options(teleop_net PRIVATE -O0)
endif()
