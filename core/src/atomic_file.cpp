#include "monoscope/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "monoscope/error.h"

namespace monoscope {

namespace fs = std::filesystem;

namespace {

std::string sysError(const std::string& path, const std::string& what, int err) {
  return path + ": " + what + ": " + std::strerror(err);
}

// Follows symbolic links (also dangling ones: the file is then created at the link's end).
std::string resolveLinks(const std::string& path) {
  std::string p = path;
  for (int depth = 0; depth < 40; ++depth) {
    struct stat st;
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    std::string buf(4096, '\0');
    const ssize_t n = ::readlink(p.c_str(), buf.data(), buf.size());
    if (n < 0) throw Error(sysError(path, "cannot read the symbolic link", errno));
    buf.resize(static_cast<std::size_t>(n));
    const fs::path link(buf);
    p = link.is_absolute() ? link.string() : (fs::path(p).parent_path() / link).string();
  }
  throw Error(path + ": too many levels of symbolic links");
}

mode_t currentUmask() {
  const mode_t m = ::umask(0);
  ::umask(m);
  return m;
}

}  // namespace

AtomicFile::AtomicFile(const std::string& path) : path_(path) {
  if (path.empty()) throw Error("cannot write a file with an empty name");
  target_ = resolveLinks(path);
  struct stat st;
  const bool exists = ::stat(target_.c_str(), &st) == 0;
  if (exists) {
    if (S_ISDIR(st.st_mode)) throw Error(path + ": is a folder, not a file");
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      direct_ = true;
      f_ = std::fopen(target_.c_str(), "w");
      if (!f_) throw Error(sysError(path, "cannot open for writing", errno));
      return;
    }
    if (!S_ISREG(st.st_mode))
      throw Error(path + ": is neither a regular file nor a character device; refusing to "
                         "replace it");
  }
  const fs::path t(target_);
  const fs::path dir = t.has_parent_path() ? t.parent_path() : fs::path(".");
  std::string tmpl = (dir / ("." + t.filename().string() + ".XXXXXX")).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw Error(sysError(path, "cannot create a temporary file in " + dir.string(), errno));
  tmp_ = tmpl;
  const mode_t mode = exists ? (st.st_mode & 07777) : (0666 & ~currentUmask());
  if (::fchmod(fd, mode) != 0) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp_.c_str());
    throw Error(sysError(path, "cannot set the mode of the temporary file", err));
  }
  f_ = ::fdopen(fd, "w");
  if (!f_) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp_.c_str());
    throw Error(sysError(path, "cannot open the temporary file", err));
  }
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::discard() {
  if (f_) std::fclose(f_);
  f_ = nullptr;
  if (!tmp_.empty()) ::unlink(tmp_.c_str());
  tmp_.clear();
}

void AtomicFile::write(const std::string& bytes) {
  if (!f_) throw Error(path_ + ": write after the file was closed");
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f_) != bytes.size())
    throw Error(sysError(path_, "write failed", errno));
}

void AtomicFile::commit() {
  if (!f_) throw Error(path_ + ": the file was already closed");
  int err = 0;
  if (std::ferror(f_)) err = errno ? errno : EIO;
  if (!err && std::fflush(f_) != 0) err = errno;
  // fsync fails with EINVAL on pipes and most character devices: that is not a write error.
  if (!err && ::fsync(fileno(f_)) != 0 && !(direct_ && (errno == EINVAL || errno == EROFS)))
    err = errno;
  if (std::fclose(f_) != 0 && !err) err = errno;
  f_ = nullptr;
  if (err) {
    discard();
    throw Error(sysError(path_, "write failed", err));
  }
  if (direct_) return;
  if (std::rename(tmp_.c_str(), target_.c_str()) != 0) {
    err = errno;
    discard();
    throw Error(sysError(path_, "cannot replace the file", err));
  }
  tmp_.clear();
  // The rename itself is durable once the folder is synced (best effort: not every file
  // system lets a folder be opened for it).
  const fs::path t(target_);
  const std::string dir = t.has_parent_path() ? t.parent_path().string() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

void writeFileAtomic(const std::string& path, const std::string& bytes) {
  AtomicFile f(path);
  f.write(bytes);
  f.commit();
}

}  // namespace monoscope
