// Files: atomic replace (tmp + fsync + rename + dir fsync), an fsync-able append log, CRC-32.
#include "jamflow/files.hpp"

#include <zlib.h>

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "jamflow/errors.hpp"

namespace jamflow {

namespace {
void writeAll(int fd, const char* data, std::size_t n, const std::string& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw InputError(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
}

void syncDirectoryOf(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}
}  // namespace

void writeFileAtomically(const std::string& path, std::string_view contents) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(fmt::format("cannot create '{}': {}", tmp, std::strerror(errno)));
  try {
    writeAll(fd, contents.data(), contents.size(), tmp);
    if (::fsync(fd) != 0) throw InputError(fmt::format("cannot write '{}': {}", tmp, std::strerror(errno)));
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  ::close(fd);
  replaceFile(tmp, path);
}

void replaceFile(const std::string& tmp, const std::string& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    throw InputError(fmt::format("cannot replace '{}': {}", path, std::strerror(e)));
  }
  syncDirectoryOf(path);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot read '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool fileExists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

AppendFile::~AppendFile() {
  try {
    close();
  } catch (...) {
  }
}

void AppendFile::open(const std::string& path, std::uint64_t truncate_to) {
  path_ = path;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(fmt::format("cannot open '{}': {}", path, std::strerror(errno)));
  if (::ftruncate(fd_, static_cast<off_t>(truncate_to)) != 0)
    throw InputError(fmt::format("cannot truncate '{}': {}", path, std::strerror(errno)));
  ::lseek(fd_, static_cast<off_t>(truncate_to), SEEK_SET);
  size_ = truncate_to;
}

void AppendFile::append(std::string_view text) {
  buffer_.append(text);
  size_ += text.size();
  if (buffer_.size() > (1u << 16)) {
    writeAll(fd_, buffer_.data(), buffer_.size(), path_);
    buffer_.clear();
  }
}

void AppendFile::sync() {
  if (fd_ < 0) return;
  writeAll(fd_, buffer_.data(), buffer_.size(), path_);
  buffer_.clear();
  if (::fsync(fd_) != 0) throw InputError(fmt::format("cannot write '{}': {}", path_, std::strerror(errno)));
}

void AppendFile::close() {
  if (fd_ < 0) return;
  sync();
  ::close(fd_);
  fd_ = -1;
}

std::uint32_t crc32(const void* data, std::size_t n, std::uint32_t crc) {
  // zlib's CRC-32 (same polynomial and convention as the bytewise table, several times faster). Nothing to
  // add for n = 0: zlib would take the null data() of an empty vector as a request for the initial value 0.
  if (n == 0) return crc;
  return static_cast<std::uint32_t>(::crc32_z(crc, static_cast<const Bytef*>(data), n));
}

namespace {
// The pid holding a flock on the file with this inode, from /proc/locks ("1: FLOCK ADVISORY WRITE pid
// maj:min:inode start end"); 0 when it cannot be told.
long lockHolder(const struct stat& st) {
  std::ifstream locks("/proc/locks");
  std::string line;
  while (std::getline(locks, line)) {
    std::istringstream in(line);
    std::string slot, kind, mode, access, dev;
    long pid = 0;
    if (!(in >> slot >> kind)) continue;
    if (kind == "->") in >> kind;  // a waiter's line
    if (!(in >> mode >> access >> pid >> dev) || kind != "FLOCK") continue;
    const auto last = dev.rfind(':');
    if (last != std::string::npos && std::strtoull(dev.c_str() + last + 1, nullptr, 10) == st.st_ino) return pid;
  }
  return 0;
}
}  // namespace

DirectoryLock::DirectoryLock(const std::string& dir, const std::string& what) : dir_(dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    created_dir_ = fs::create_directories(dir, ec);
    if (ec) throw InputError(fmt::format("cannot create directory '{}': {}", dir, ec.message()));
  }
  path_ = (fs::path(dir) / kFileName).string();
  // The lock file may be removed by its holder between our open and our flock: then we hold a lock on a
  // file nobody else will see, so check that the path still names our file, and try again if not.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw InputError(fmt::format("cannot create the lock file '{}': {}", path_, std::strerror(errno)));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      struct stat st {};
      const long pid = ::fstat(fd, &st) == 0 ? lockHolder(st) : 0;
      ::close(fd);
      if (err != EWOULDBLOCK) throw InputError(fmt::format("cannot lock '{}': {}", path_, std::strerror(err)));
      throw InputError(fmt::format("{}: directory '{}' is in use by another jamflow process{}; one writer per "
                                   "directory: wait for it to finish or stop it",
                                   what, dir, pid > 0 ? fmt::format(" (pid {})", pid) : ""));
    }
    struct stat mine {}, named {};
    if (::fstat(fd, &mine) == 0 && ::stat(path_.c_str(), &named) == 0 && mine.st_ino == named.st_ino &&
        mine.st_dev == named.st_dev) {
      fd_ = fd;
      return;
    }
    ::close(fd);
  }
  throw InputError(fmt::format("cannot lock '{}': its lock file keeps being replaced", dir));
}

void DirectoryLock::release() {
  if (fd_ < 0) return;
  std::error_code ec;
  std::filesystem::remove(path_, ec);  // while still holding it: no newcomer can lock the old file
  ::close(fd_);
  fd_ = -1;
  if (created_dir_ && std::filesystem::is_empty(dir_, ec)) std::filesystem::remove(dir_, ec);
}

DirectoryLock::~DirectoryLock() { release(); }

DirectoryLock::DirectoryLock(DirectoryLock&& o) noexcept
    : fd_(o.fd_), dir_(std::move(o.dir_)), path_(std::move(o.path_)), created_dir_(o.created_dir_) {
  o.fd_ = -1;
}

DirectoryLock& DirectoryLock::operator=(DirectoryLock&& o) noexcept {
  if (this != &o) {
    release();
    fd_ = o.fd_;
    dir_ = std::move(o.dir_);
    path_ = std::move(o.path_);
    created_dir_ = o.created_dir_;
    o.fd_ = -1;
  }
  return *this;
}

bool directoryEmptyButLock(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().filename() != DirectoryLock::kFileName) return false;
  return true;
}

}  // namespace jamflow
