// TLS on the real server: https:// and wss:// with a client that verifies the certificate
// as a browser would (OpenSSL's chain and host-name checks), and what it must refuse.
#include "server/net/tls.h"

#include <gtest/gtest.h>

#include <boost/asio/ssl.hpp>
#include <boost/beast/ssl.hpp>
#include <filesystem>

#include "tests/support/http_client_test.h"

namespace teleop::server::testing {
namespace {

namespace ssl = asio::ssl;

struct TlsFiles {
  std::filesystem::path dir, cert, key;
};

TlsFiles MakeCert(const std::string& name, net::CertificateRequest request) {
  TlsFiles files;
  files.dir = std::filesystem::temp_directory_path() /
              ("bh4_tls_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(files.dir);
  net::WriteSelfSignedCertificate(files.dir, request);
  files.cert = files.dir / "cert.pem";
  files.key = files.dir / "key.pem";
  return files;
}

net::ServerOptions TlsOptions(const TlsFiles& files) {
  net::ServerOptions options = WithToken("tls-token");
  options.tls_cert = files.cert;
  options.tls_key = files.key;
  return options;
}

/// A verifying TLS client: trusts `ca` only, checks the certificate is for `host`.
struct TlsClient {
  TlsClient(const std::filesystem::path& ca, const std::string& host,
            ssl::context::method method = ssl::context::tls_client)
      : context(method), stream(io, context) {
    context.load_verify_file(ca.string());
    stream.set_verify_mode(ssl::verify_peer);  // the stream's own mode (copied at creation)
    stream.set_verify_callback(ssl::host_name_verification(host));
    SSL_set_tlsext_host_name(stream.native_handle(), host.c_str());
  }
  /// Connects and handshakes; returns the error (empty on success).
  beast::error_code Connect(unsigned short port) {
    beast::error_code ec;
    beast::get_lowest_layer(stream).connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), port), ec);
    if (ec) return ec;
    beast::get_lowest_layer(stream).expires_after(std::chrono::seconds(10));
    stream.handshake(ssl::stream_base::client, ec);
    return ec;
  }
  int Get(const std::string& target, std::string* body = nullptr) {
    http::request<http::empty_body> request{http::verb::get, target, 11};
    request.set(http::field::host, "127.0.0.1");
    http::write(stream, request);
    beast::flat_buffer buffer;
    http::response<http::string_body> response;
    http::read(stream, buffer, response);
    if (body) *body = response.body();
    return response.result_int();
  }
  asio::io_context io;
  ssl::context context;
  beast::ssl_stream<beast::tcp_stream> stream;
};

net::CertificateRequest ForLocalhost() {
  net::CertificateRequest request;
  request.hosts = {"localhost", "127.0.0.1"};
  return request;
}

TEST(Tls, HttpsAndWssWorkWithAClientThatTrustsTheGeneratedCertificate) {
  const TlsFiles files = MakeCert("ok", ForLocalhost());
  FakeServed served(TlsOptions(files));
  TlsClient client(files.cert, "127.0.0.1");
  ASSERT_FALSE(client.Connect(served.port())) << "handshake failed";
  EXPECT_EQ(SSL_version(client.stream.native_handle()) >= TLS1_2_VERSION, true);
  std::string body;
  EXPECT_EQ(client.Get("/healthz", &body), 200);
  EXPECT_NE(body.find("true"), std::string::npos);

  TlsClient ws_client(files.cert, "localhost");
  ASSERT_FALSE(ws_client.Connect(served.port()));
  websocket::stream<beast::ssl_stream<beast::tcp_stream>&> ws(ws_client.stream);
  ws.handshake("localhost", "/ws?token=tls-token");
  beast::flat_buffer buffer;
  ws.read(buffer);
  const auto hello = nlohmann::json::parse(beast::buffers_to_string(buffer.data()));
  EXPECT_EQ(hello["op"], "hello");
  EXPECT_EQ(hello["role"], "operator");
  EXPECT_TRUE(served.WaitClients(1));
}

TEST(Tls, WrongHostExpiredCertificateAndOldProtocolsAreRefusedByTheClientOrServer) {
  const TlsFiles files = MakeCert("host", ForLocalhost());
  FakeServed served(TlsOptions(files));
  EXPECT_TRUE(TlsClient(files.cert, "lab.example.org").Connect(served.port()));  // wrong host
  EXPECT_TRUE(TlsClient(files.cert, "127.0.0.1", ssl::context::tlsv11_client)
                  .Connect(served.port()));  // TLS 1.1: the server refuses

  net::CertificateRequest old = ForLocalhost();
  old.starts_ago = std::chrono::hours(48);
  old.valid_for = std::chrono::hours(24);  // ended a day ago
  const TlsFiles expired = MakeCert("expired", old);
  FakeServed served_expired(TlsOptions(expired));
  EXPECT_TRUE(TlsClient(expired.cert, "127.0.0.1").Connect(served_expired.port()));
}

TEST(Tls, PlainHttpToTheTlsPortGetsOneClearRefusal) {
  const TlsFiles files = MakeCert("plain", ForLocalhost());
  FakeServed served(TlsOptions(files));
  EXPECT_EQ(RawStatus(served.port(), "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"), 400);
  // The server is still fine afterwards.
  TlsClient client(files.cert, "127.0.0.1");
  ASSERT_FALSE(client.Connect(served.port()));
  EXPECT_EQ(client.Get("/healthz"), 200);
}

TEST(Tls, BadCertificateFilesAreOneClearError) {
  const TlsFiles files = MakeCert("bad", ForLocalhost());
  net::ServerOptions options = TlsOptions(files);
  options.tls_key = files.dir / "missing.pem";
  try {
    FakeServed served(options);
    FAIL() << "a missing key was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.pem"), std::string::npos) << e.what();
  }
  EXPECT_THROW(net::WriteSelfSignedCertificate(files.dir, {{"not a host!"}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace teleop::server::testing
