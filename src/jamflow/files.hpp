// Files: crash-safe writing. writeFileAtomically writes a temporary file beside the target, flushes and
// fsyncs it, renames it over the target and fsyncs the directory, so a reader sees the old or the new
// file, never half of one. Errors (disk full, permission) throw InputError naming the path.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace jamflow {

void writeFileAtomically(const std::string& path, std::string_view contents);
// rename(tmp, path) followed by an fsync of the directory.
void replaceFile(const std::string& tmp, const std::string& path);
std::string readFile(const std::string& path);  // throws InputError when missing/unreadable
bool fileExists(const std::string& path);

// Appends to a log-like file (thermo.csv), fsync on demand; truncates to a given length on resume.
class AppendFile {
 public:
  AppendFile() = default;
  ~AppendFile();
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;
  void open(const std::string& path, std::uint64_t truncate_to);
  void append(std::string_view text);
  void sync();  // write out and fsync
  std::uint64_t size() const { return size_; }
  void close();

 private:
  int fd_ = -1;
  std::string path_;
  std::string buffer_;
  std::uint64_t size_ = 0;
};

// One writer per directory: an advisory flock(2) on DIR/.jamflow.lock, held while the object lives. The kernel
// drops the lock when its process dies, so a run killed with SIGKILL never blocks its --resume (the empty file
// it leaves is no lock). Another process that wants the directory gets InputError naming the holder's pid
// (read from /proc/locks). The directory is created if needed; on release the lock file is removed, and so is
// the directory when this lock created it and nothing else was written there (a start that failed).
class DirectoryLock {
 public:
  static constexpr const char* kFileName = ".jamflow.lock";
  DirectoryLock() = default;
  // `what` names the writer in the error ("run", "study", "analyze").
  DirectoryLock(const std::string& dir, const std::string& what);
  ~DirectoryLock();
  DirectoryLock(DirectoryLock&& o) noexcept;
  DirectoryLock& operator=(DirectoryLock&& o) noexcept;
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;
  bool held() const { return fd_ >= 0; }
  void release();

 private:
  int fd_ = -1;
  std::string dir_, path_;
  bool created_dir_ = false;
};
// Whether DIR holds nothing but (possibly) a lock file.
bool directoryEmptyButLock(const std::string& dir);

std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc = 0);

}  // namespace jamflow
