#pragma once

// The two streams a connection runs on: plain TCP, or TLS over TCP (Boost.Asio's OpenSSL
// stream). The HTTP and WebSocket sessions are templates over them.

#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/ssl/ssl_stream.hpp>
#include <type_traits>

namespace teleop::server::net {

/// A plain TCP connection.
using PlainStream = boost::beast::tcp_stream;
/// A TLS connection over TCP.
using TlsStream = boost::beast::ssl_stream<boost::beast::tcp_stream>;

/// Whether `Stream` is the TLS one.
template <class Stream>
inline constexpr bool kIsTls = std::is_same_v<Stream, TlsStream>;

}  // namespace teleop::server::net
