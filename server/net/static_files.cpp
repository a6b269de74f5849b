#include "server/net/static_files.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <system_error>

namespace teleop::server::net {

namespace fs = std::filesystem;

std::string MimeType(std::string_view path) {
  static const std::map<std::string, std::string, std::less<>> kTypes = {
      {".html", "text/html; charset=utf-8"},
      {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},
      {".gif", "image/gif"},
      {".svg", "image/svg+xml"},
      {".ico", "image/vnd.microsoft.icon"},
      {".webp", "image/webp"},
      {".txt", "text/plain; charset=utf-8"},
      {".urdf", "application/xml"},
      {".xml", "application/xml"},
      {".xacro", "application/xml"},
      {".dae", "model/vnd.collada+xml"},
      {".obj", "model/obj"},
      {".mtl", "model/mtl"},
      {".stl", "model/stl"},
      {".wasm", "application/wasm"},
      {".yml", "application/yaml"},
      {".yaml", "application/yaml"},
      {".glb", "model/gltf-binary"},
      {".gltf", "model/gltf+json"},
      {".bin", "application/octet-stream"},
  };
  const size_t dot = path.rfind('.');
  const size_t slash = path.rfind('/');
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash)) {
    return "application/octet-stream";
  }
  std::string ext(path.substr(dot));
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  const auto it = kTypes.find(ext);
  return it == kTypes.end() ? "application/octet-stream" : it->second;
}

std::optional<std::string> PercentDecode(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (c == '%') {
      if (i + 2 >= text.size()) return std::nullopt;
      const auto hex = [](char h) -> int {
        if (h >= '0' && h <= '9') return h - '0';
        if (h >= 'a' && h <= 'f') return h - 'a' + 10;
        if (h >= 'A' && h <= 'F') return h - 'A' + 10;
        return -1;
      };
      const int hi = hex(text[i + 1]), lo = hex(text[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    }
    if (c == '\0') return std::nullopt;
    out += c;
  }
  return out;
}

std::optional<fs::path> ResolveUnder(const fs::path& root, std::string_view url_path) {
  const auto decoded = PercentDecode(url_path);
  if (!decoded || decoded->find('\\') != std::string::npos) return std::nullopt;
  fs::path relative;
  size_t start = 0;
  const std::string& text = *decoded;
  while (start <= text.size()) {
    const size_t end = std::min(text.find('/', start), text.size());
    const std::string segment = text.substr(start, end - start);
    start = end + 1;
    if (segment.empty()) continue;
    if (segment == "." || segment == ".." || segment.front() == '.') return std::nullopt;
    relative /= segment;
  }
  std::error_code ec;
  const fs::path canonical_root = fs::weakly_canonical(root, ec);
  if (ec) return std::nullopt;
  fs::path candidate = canonical_root / relative;
  if (fs::is_directory(candidate, ec)) candidate /= "index.html";
  const fs::path resolved = fs::weakly_canonical(candidate, ec);
  if (ec || !fs::is_regular_file(resolved, ec)) return std::nullopt;
  // The resolved file (symlinks followed) must still lie under the root.
  const auto [root_end, unused] =
      std::mismatch(canonical_root.begin(), canonical_root.end(), resolved.begin(), resolved.end());
  if (root_end != canonical_root.end()) return std::nullopt;
  return resolved;
}

std::optional<fs::path> ResolveRobotAsset(const fs::path& urdf, std::string_view uri) {
  const fs::path root = urdf.parent_path();
  std::string relative;
  if (uri.starts_with("package://")) {
    const size_t slash = uri.find('/', 10);
    if (slash == std::string_view::npos) return std::nullopt;
    relative = uri.substr(slash + 1);
  } else if (uri.starts_with("file://")) {
    const fs::path absolute = fs::path(std::string(uri.substr(7))).lexically_normal();
    const fs::path inside = absolute.lexically_relative(fs::absolute(root).lexically_normal());
    if (!absolute.is_absolute() || inside.empty() || *inside.begin() == "..") return std::nullopt;
    relative = inside.generic_string();
  } else if (uri.find("://") == std::string_view::npos && !uri.starts_with("/")) {
    relative = uri;
  } else {
    return std::nullopt;
  }
  return ResolveUnder(root, relative);
}

StaticFiles::StaticFiles(fs::path web_dir, std::vector<std::string> allowed_packages)
    : web_dir_(std::move(web_dir)), allowed_packages_(std::move(allowed_packages)) {}

std::optional<fs::path> StaticFiles::Resolve(std::string_view url_path) const {
  const auto decoded = PercentDecode(url_path);
  if (!decoded) return std::nullopt;
  // Collapse repeated slashes for the node_modules check; ResolveUnder does the rest.
  std::string normal;
  for (char c : *decoded) {
    if (c == '/' && !normal.empty() && normal.back() == '/') continue;
    normal += c;
  }
  if (normal.empty() || normal.front() != '/') normal.insert(normal.begin(), '/');
  constexpr std::string_view kModules = "/node_modules";
  if (normal.compare(0, kModules.size(), kModules) == 0 &&
      (normal.size() == kModules.size() || normal[kModules.size()] == '/')) {
    const std::string rest =
        normal.size() > kModules.size() + 1 ? normal.substr(kModules.size() + 1) : "";
    const std::string package = rest.substr(0, rest.find('/'));
    if (std::find(allowed_packages_.begin(), allowed_packages_.end(), package) ==
            allowed_packages_.end() ||
        rest.find('/') == std::string::npos) {
      return std::nullopt;
    }
  }
  // Decode once only: pass the already-decoded text on with '%' re-escaped.
  std::string reencoded;
  for (char c : normal) {
    if (c == '%')
      reencoded += "%25";
    else
      reencoded += c;
  }
  return ResolveUnder(web_dir_, reencoded);
}

}  // namespace teleop::server::net
