#include "common/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace teleop::common {

namespace {

[[noreturn]] void FailErrno(const std::string& what) {
  throw std::runtime_error(what + ": " + std::strerror(errno));
}

std::atomic<long long> fault_after_bytes{-1};
std::atomic<bool> fault_at_rename{false};

void WriteAll(int fd, const std::string& text, const std::string& tmp) {
  size_t limit = text.size();
  const long long fault = fault_after_bytes.load();
  if (fault >= 0) limit = std::min(limit, static_cast<size_t>(fault));
  size_t done = 0;
  while (done < limit) {
    const ssize_t n = ::write(fd, text.data() + done, limit - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) FailErrno("cannot write " + tmp);
    done += static_cast<size_t>(n);
  }
  if (done < text.size()) {
    errno = EIO;
    FailErrno("cannot write " + tmp + " (injected fault after " + std::to_string(done) + " bytes)");
  }
  if (::fsync(fd) != 0) FailErrno("cannot sync " + tmp);
}

}  // namespace

void SetAtomicWriteFaultForTesting(long long fail_after_bytes, bool fail_at_rename) {
  fault_after_bytes = fail_after_bytes;
  fault_at_rename = fail_at_rename;
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  std::string tmp = (dir / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0)
    FailErrno("cannot save " + path + ": cannot create a temporary file in '" + dir.string() + "'");
  try {
    WriteAll(fd, text, tmp);
    ::fchmod(fd, 0644);
    if (::close(fd) != 0) FailErrno("cannot close " + tmp);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (fault_at_rename.load() || ::rename(tmp.c_str(), path.c_str()) != 0) {
    const int saved = fault_at_rename.load() ? EIO : errno;
    ::unlink(tmp.c_str());
    errno = saved;
    FailErrno("cannot save " + path + ": rename failed");
  }
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);  // best effort: makes the rename durable
    ::close(dir_fd);
  }
}

}  // namespace teleop::common
