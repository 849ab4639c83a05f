// Files: atomic replace (tmp + fsync + rename + dir fsync), an fsync-able append log, CRC-32.
#include "jamflow/files.hpp"

#include <zlib.h>

#include <fcntl.h>
#include <fmt/format.h>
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

}  // namespace jamflow
