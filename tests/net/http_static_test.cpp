#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "server/net/http_server.h"
#include "server/net/static_files.h"
#include "tests/support/http_client_test.h"

namespace teleop::server::net {
namespace {

namespace fs = std::filesystem;
using testing::Request;

void WriteFile(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

/// A web folder made by the test, plus a secret file next to it.
class HttpStatic : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("teleop_http_static_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    web_ = root_ / "web";
    WriteFile(web_ / "index.html", "<html>page</html>");
    WriteFile(web_ / "app.js", "export const a = 1;");
    WriteFile(web_ / "style.css", "body{}");
    WriteFile(web_ / "node_modules/three/build/three.module.js", "export const three = 1;");
    WriteFile(web_ / "node_modules/playwright-core/index.js", "secret tool");
    WriteFile(web_ / ".hidden", "hidden");
    WriteFile(root_ / "secret.txt", "top secret");
    fs::create_symlink(root_ / "secret.txt", web_ / "link.txt");
    ServerOptions options = testing::WithToken("operator-token");
    options.web_dir = web_;
    served_ = std::make_unique<testing::FakeServed>(options);
  }
  void TearDown() override {
    served_.reset();
    fs::remove_all(root_);
  }
  int Get(const std::string& target) {
    return testing::RawStatus(
        served_->port(), "GET " + target + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  }

  fs::path root_, web_;
  std::unique_ptr<testing::FakeServed> served_;
};

TEST(HttpMime, TypesByExtension) {
  EXPECT_EQ(MimeType("a/b.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(MimeType("x.mjs"), "text/javascript; charset=utf-8");
  EXPECT_EQ(MimeType("x.CSS"), "text/css; charset=utf-8");
  EXPECT_EQ(MimeType("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(MimeType("a.png"), "image/png");
  EXPECT_EQ(MimeType("a.svg"), "image/svg+xml");
  EXPECT_EQ(MimeType("meshes/palm.glb"), "model/gltf-binary");
  EXPECT_EQ(MimeType("meshes/palm.gltf"), "model/gltf+json");
  EXPECT_EQ(MimeType("meshes/palm.dae"), "model/vnd.collada+xml");
  EXPECT_EQ(MimeType("meshes/palm.STL"), "model/stl");
  EXPECT_EQ(MimeType("a.json"), "application/json");
  EXPECT_EQ(MimeType("bh4.urdf"), "application/xml");
  EXPECT_EQ(MimeType("a.xml"), "application/xml");
  EXPECT_EQ(MimeType("m.obj"), "model/obj");
  EXPECT_EQ(MimeType("m.stl"), "model/stl");
  EXPECT_EQ(MimeType("m.dae"), "model/vnd.collada+xml");
  EXPECT_EQ(MimeType("dir.d/noext"), "application/octet-stream");
}

TEST(HttpMime, PercentDecodeRefusesBadEscapesAndNul) {
  EXPECT_EQ(PercentDecode("a%2Fb").value(), "a/b");
  EXPECT_FALSE(PercentDecode("a%2").has_value());
  EXPECT_FALSE(PercentDecode("a%zz").has_value());
  EXPECT_FALSE(PercentDecode("a%00b").has_value());
}

TEST_F(HttpStatic, ServesPageFilesWithTheirTypes) {
  auto page = Request(served_->port(), testing::http::verb::get, "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_EQ(page.body, "<html>page</html>");
  EXPECT_EQ(page.headers["Content-Type"], "text/html; charset=utf-8");
  auto js = Request(served_->port(), testing::http::verb::get, "/app.js");
  EXPECT_EQ(js.status, 200);
  EXPECT_EQ(js.headers["Content-Type"], "text/javascript; charset=utf-8");
  EXPECT_EQ(
      Request(served_->port(), testing::http::verb::get, "/style.css").headers["Content-Type"],
      "text/css; charset=utf-8");
  EXPECT_EQ(Request(served_->port(), testing::http::verb::get, "/missing.js").status, 404);
  EXPECT_EQ(Request(served_->port(), testing::http::verb::post, "/app.js").status, 405);
}

TEST_F(HttpStatic, ServesOnlyThePackagesThePageImports) {
  EXPECT_EQ(Get("/node_modules/three/build/three.module.js"), 200);
  EXPECT_EQ(Get("/node_modules/playwright-core/index.js"), 404);
  EXPECT_EQ(Get("/node_modules/"), 404);
  EXPECT_EQ(Get("/node_modules//playwright-core/index.js"), 404);
  EXPECT_EQ(Get("/node_modules/%70laywright-core/index.js"), 404);
}

TEST_F(HttpStatic, RefusesPathTraversal) {
  EXPECT_EQ(Get("/../secret.txt"), 404);
  EXPECT_EQ(Get("/%2e%2e/secret.txt"), 404);
  EXPECT_EQ(Get("/%2E%2E%2Fsecret.txt"), 404);
  EXPECT_EQ(Get("/node_modules/three/../../../secret.txt"), 404);
  EXPECT_EQ(Get("/..%5csecret.txt"), 404);
  EXPECT_EQ(Get("/a\\..\\secret.txt"), 404);
  EXPECT_EQ(Get("/app.js%00.png"), 404);
  EXPECT_EQ(Get("/.hidden"), 404);
  EXPECT_EQ(Get("/link.txt"), 404);  // symlink out of the web folder
  EXPECT_EQ(Get("/%252e%252e/secret.txt"), 404);
  EXPECT_EQ(Get("/..%2fsecret.txt"), 404);
  EXPECT_EQ(Get("/%2e./secret.txt"), 404);
  EXPECT_EQ(Get("/.%2e/secret.txt"), 404);
  EXPECT_EQ(Get("/node_modules/three/%2e%2e%2f%2e%2e%2f..%2fsecret.txt"), 404);
  EXPECT_EQ(Get("/%c0%ae%c0%ae/secret.txt"), 404);  // overlong UTF-8 dots
  EXPECT_EQ(Get("/%25%32%65%25%32%65/secret.txt"), 404);
  EXPECT_EQ(Get("/app.js"), 200);  // the same server still serves the page
}

TEST_F(HttpStatic, HealthzAndHeadAnswer) {
  EXPECT_EQ(Request(served_->port(), testing::http::verb::get, "/healthz").status, 200);
  auto head = Request(served_->port(), testing::http::verb::head, "/app.js");
  EXPECT_EQ(head.status, 200);
}

}  // namespace
}  // namespace teleop::server::net
