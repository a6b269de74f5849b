#pragma once

#include <string>

namespace teleop::common {

/// Writes `text` to `path` atomically: a temp file in the same folder, fsync, rename over
/// `path`, fsync of the folder. On any failure the previous file is left intact and no temp
/// file remains. Throws std::runtime_error naming `path`.
void WriteFileAtomically(const std::string& path, const std::string& text);

/// Fault injection for tests of the atomic writer: the next atomic writes fail after
/// `fail_after_bytes` bytes of the temp file (or, with `fail_at_rename`, just before the
/// rename), as a crash or a full disk would. Negative / false: off (the default).
void SetAtomicWriteFaultForTesting(long long fail_after_bytes, bool fail_at_rename = false);

}  // namespace teleop::common
