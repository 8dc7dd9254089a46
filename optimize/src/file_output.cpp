#include "safeprio/optimize/file_output.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace safeprio::optimize {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& path, const std::string& what, int error) {
  throw WriteError(path.string() + ": " + what + ": " + std::strerror(error));
}

// SAFEPRIO_FAIL_WRITE=NAME: writes to files named NAME (or NAME.tmp) fail
// with ENOSPC, as on a full disk.
bool injected_failure(const fs::path& path) {
  const char* name = std::getenv("SAFEPRIO_FAIL_WRITE");
  if (name == nullptr || *name == '\0') return false;
  const std::string file = path.filename().string();
  return file == name || file == std::string(name) + ".tmp";
}

void write_all(int fd, const fs::path& path, std::string_view bytes) {
  if (injected_failure(path)) fail(path, "cannot write", ENOSPC);
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(path, "cannot write", errno);
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

int open_checked(const fs::path& path, int flags) {
  int fd;
  do {
    fd = ::open(path.c_str(), flags | O_CLOEXEC, 0644);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) fail(path, "cannot open for writing", errno);
  return fd;
}

}  // namespace

void sync_folder(const fs::path& folder) {
  const fs::path dir = folder.empty() ? fs::path(".") : folder;
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail(dir, "cannot open the folder to sync it", errno);
  const int result = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  // Some file systems cannot sync a folder (EINVAL): the rename is then as
  // durable as they make it.
  if (result != 0 && error != EINVAL) fail(dir, "cannot sync the folder", error);
}

void write_file_atomic(const fs::path& path, std::string_view bytes, Durability durability) {
  const fs::path temporary = path.string() + ".tmp";
  const int fd = open_checked(temporary, O_WRONLY | O_CREAT | O_TRUNC);
  try {
    write_all(fd, temporary, bytes);
    if (durability == Durability::kSync && ::fsync(fd) != 0) fail(temporary, "cannot sync", errno);
  } catch (...) {
    ::close(fd);
    ::unlink(temporary.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(temporary.c_str());
    fail(temporary, "cannot close", error);
  }
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(temporary.c_str());
    fail(path, "cannot replace", error);
  }
  if (durability == Durability::kSync) sync_folder(path.parent_path());
}

AppendFile::AppendFile(fs::path path, bool truncate) : path_(std::move(path)) {
  fd_ = open_checked(path_, O_WRONLY | O_CREAT | O_APPEND | (truncate ? O_TRUNC : 0));
}

AppendFile::~AppendFile() {
  if (fd_ >= 0) ::close(fd_);
}

AppendFile::AppendFile(AppendFile&& other) noexcept : path_(std::move(other.path_)), fd_(other.fd_) {
  other.fd_ = -1;
}

void AppendFile::append(std::string_view bytes) { write_all(fd_, path_, bytes); }

void AppendFile::sync() const {
  if (::fsync(fd_) != 0) fail(path_, "cannot sync", errno);
}

}  // namespace safeprio::optimize
