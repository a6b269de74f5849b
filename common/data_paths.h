#pragma once

#include <filesystem>

namespace teleop::common {

/// The folder of the program's data (the page, the default hand): $BH4_TELEOP_DATA if set,
/// else `<folder of the running executable>/../share/bh4-teleop`. The build tree has the
/// install tree's layout (build/bin/, build/share/bh4-teleop/), so both find it the same way.
std::filesystem::path DataDir();

/// The page's folder: DataDir()/web.
std::filesystem::path WebDir();

/// The default robot hand: DataDir()/urdf/bh4.urdf.
std::filesystem::path DefaultUrdfPath();

/// The user's state folder for bh4-teleop: $XDG_STATE_HOME/bh4-teleop, else
/// $HOME/.local/state/bh4-teleop, else ./bh4-teleop-state (no home).
std::filesystem::path UserStateDir();

/// Where `serve` appends its audit trail by default: UserStateDir()/audit.jsonl.
std::filesystem::path DefaultAuditPath();

}  // namespace teleop::common
