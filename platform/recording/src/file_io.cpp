#include "tissuetrack/recording/file_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace tt::recording {
namespace {

[[noreturn]] void fail_errno(const std::string& name, const char* what, int err) {
  throw RecordingError(name + ": " + what + ": " + std::strerror(err));
}

}  // namespace

void write_all(int fd, const void* data, std::size_t size, const std::string& name) {
  const auto* p = static_cast<const unsigned char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_errno(name, "write failed", errno);
    }
    if (n == 0) fail_errno(name, "write failed", ENOSPC);
    p += n;
    size -= static_cast<std::size_t>(n);
  }
}

void write_file(const std::filesystem::path& file, const void* data, std::size_t size) {
  const std::string name = file.string();
  const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail_errno(name, "cannot create", errno);
  try {
    write_all(fd, data, size, name);
  } catch (...) {
    ::close(fd);
    ::unlink(name.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(name.c_str());
    fail_errno(name, "close failed", err);
  }
}

AppendFile::AppendFile(const std::filesystem::path& file) : name_(file.string()) {
  fd_ = ::open(name_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) fail_errno(name_, "cannot open for appending", errno);
}

AppendFile::~AppendFile() {
  if (fd_ >= 0) ::close(fd_);
}

AppendFile::AppendFile(AppendFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), name_(std::move(other.name_)) {}

AppendFile& AppendFile::operator=(AppendFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    name_ = std::move(other.name_);
  }
  return *this;
}

void AppendFile::append(std::string_view text) {
  if (fd_ < 0) throw RecordingError(name_ + ": append on a closed file");
  write_all(fd_, text.data(), text.size(), name_);
}

void AppendFile::sync() {
  if (fd_ >= 0 && ::fdatasync(fd_) != 0) fail_errno(name_, "fdatasync failed", errno);
}

void AppendFile::close() {
  if (fd_ < 0) return;
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) fail_errno(name_, "close failed", errno);
}

void sync_filesystem(const std::filesystem::path& dir) {
  const std::string name = dir.string();
  const int fd = ::open(name.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail_errno(name, "cannot open directory", errno);
  const int rc = ::syncfs(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) fail_errno(name, "syncfs failed", err);
}

}  // namespace tt::recording
