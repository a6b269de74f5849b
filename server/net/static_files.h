#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace teleop::server::net {

/// The Content-Type for a file name by its extension (".js" -> "text/javascript",
/// ".urdf" -> "application/xml", ...); "application/octet-stream" if unknown.
std::string MimeType(std::string_view path);

/// Percent-decodes a URL component; nullopt on a malformed escape or a NUL byte.
std::optional<std::string> PercentDecode(std::string_view text);

/// Maps a URL path (without query, e.g. "/js/app.js" or "meshes/a.stl") to a file
/// under `root`. Refuses (nullopt) anything that could leave `root` or is unusual:
/// "..", "." segments after decoding, backslashes, NUL, malformed %-escapes, hidden
/// names ("/.git"). "/" and folder paths map to their index.html. The file must
/// exist and be a regular file. Symlinks are resolved and must stay inside `root`.
std::optional<std::filesystem::path> ResolveUnder(const std::filesystem::path& root,
                                                  std::string_view url_path);

/// The file under the URDF's folder that a mesh URI of URDF `urdf` names, as the page's
/// /api/v1/robot/files/ does: "package://PKG/REL" and a relative "REL" are REL under the
/// URDF's folder, "file:///ABS" only if ABS lies under it; anything else (http://, an
/// absolute path elsewhere, "..") is refused (nullopt), as is a file that does not exist.
std::optional<std::filesystem::path> ResolveRobotAsset(const std::filesystem::path& urdf,
                                                       std::string_view uri);

/// Static file policy for the page: files of `web_dir`, except that under
/// "node_modules/" only the packages in `allowed_packages` are served.
class StaticFiles {
 public:
  /// `web_dir`: the page's folder; `allowed_packages`: e.g. {"three","urdf-loader","uplot"}.
  StaticFiles(std::filesystem::path web_dir, std::vector<std::string> allowed_packages);
  /// The file for URL path `url_path`, or nullopt (404) if refused or absent.
  std::optional<std::filesystem::path> Resolve(std::string_view url_path) const;
  /// The page's folder.
  const std::filesystem::path& web_dir() const { return web_dir_; }

 private:
  std::filesystem::path web_dir_;
  std::vector<std::string> allowed_packages_;
};

}  // namespace teleop::server::net
