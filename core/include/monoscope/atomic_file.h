// Monoscope: atomic output files. A file is complete or absent, never half-written.
//
//   AtomicFile f(path);                 // opens a unique temporary next to the target
//   std::fprintf(f.get(), "...");       // or f.write(bytes)
//   f.commit();                         // checks every write, flushes, fsyncs, renames
//
// Without commit() (an exception, a cancelled run) the destructor deletes the temporary and
// the target keeps its earlier contents. writeFileAtomic(path, bytes) does all of it at once.
//
// What the path names decides how it is written:
//   - nothing, or a regular file: temporary "<dir>/.<name>.XXXXXX" in the same folder, fsync,
//     rename over the target (a new file gets mode 0666 minus the umask, an existing one keeps
//     its mode), then the folder is fsynced;
//   - a symbolic link: written through to its final target (the link stays a link);
//   - a character device or a FIFO (/dev/null, /dev/stdout, a pipe): written directly, every
//     write checked; nothing is renamed, so the node is never replaced;
//   - a folder, a socket or a block device: refused with an Error.
// Every failure throws monoscope::Error naming the file and the system's reason.
#pragma once

#include <cstdio>
#include <string>

namespace monoscope {

class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // The stream to write to (a temporary, or the device itself).
  std::FILE* get() { return f_; }
  // Writes bytes; throws Error when the write fails.
  void write(const std::string& bytes);
  // Flushes, checks, fsyncs, closes and renames onto the target. Throws Error naming the
  // target on any failure (the temporary is then removed and the target left as it was).
  void commit();
  // Removes the temporary without touching the target (the destructor does it too).
  void discard();

  // The path as given, and the file that is finally written (a symlink's target).
  const std::string& path() const { return path_; }
  const std::string& target() const { return target_; }

 private:
  std::string path_, target_, tmp_;
  std::FILE* f_ = nullptr;
  bool direct_ = false;  // a device or FIFO: written in place
};

// The whole contents at once, with AtomicFile's rules.
void writeFileAtomic(const std::string& path, const std::string& bytes);

}  // namespace monoscope
