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

}  // namespace teleop::common
