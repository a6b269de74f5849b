#include "common/data_paths.h"

#include <cstdlib>
#include <system_error>

namespace teleop::common {

std::filesystem::path DataDir() {
  if (const char* dir = std::getenv("BH4_TELEOP_DATA"); dir != nullptr && *dir != '\0') return dir;
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return "share/bh4-teleop";
  return (exe.parent_path().parent_path() / "share" / "bh4-teleop").lexically_normal();
}

std::filesystem::path WebDir() { return DataDir() / "web"; }

std::filesystem::path DefaultUrdfPath() { return DataDir() / "urdf" / "bh4.urdf"; }

std::filesystem::path UserStateDir() {
  if (const char* dir = std::getenv("XDG_STATE_HOME"); dir != nullptr && *dir == '/')
    return std::filesystem::path(dir) / "bh4-teleop";
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0')
    return std::filesystem::path(home) / ".local" / "state" / "bh4-teleop";
  return "bh4-teleop-state";
}

std::filesystem::path DefaultAuditPath() { return UserStateDir() / "audit.jsonl"; }

}  // namespace teleop::common
