#pragma once
// Checked POSIX file output for the recorder: every short write, ENOSPC, EIO and failing close() is
// a RecordingError naming the file and the system's reason. Not real-time safe.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "tissuetrack/recording/error.hpp"

namespace tt::recording {

// Writes all of `data` to `fd` (retrying EINTR and short writes); `name` is used in messages.
void write_all(int fd, const void* data, std::size_t size, const std::string& name);

// Creates or truncates `file` and writes `data`; on any failure the partial file is removed.
void write_file(const std::filesystem::path& file, const void* data, std::size_t size);

// An index file opened for appending. Each append() is a single write(2) straight to the kernel (no
// user-space buffer), so a line is either in the file or, after a crash mid-write, a truncated last
// line that the parsers drop.
class AppendFile {
 public:
  AppendFile() = default;
  explicit AppendFile(const std::filesystem::path& file);
  ~AppendFile();
  AppendFile(AppendFile&& other) noexcept;
  AppendFile& operator=(AppendFile&& other) noexcept;
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;

  void append(std::string_view text);
  void sync();   // fdatasync
  void close();  // reports a failing close (NFS, delayed write errors)
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  int fd_ = -1;
  std::string name_;
};

// syncfs(2) on the filesystem holding `dir`: makes everything written so far durable.
void sync_filesystem(const std::filesystem::path& dir);

}  // namespace tt::recording
