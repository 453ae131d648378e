#include "outputs.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <system_error>

#include "uwbsim/error.h"

namespace uwbsim {
namespace fs = std::filesystem;

void check_output_path(const std::string& path, const std::string& option) {
  const std::string where = "command line";
  if (path.empty()) throw InputError(where, option, "empty file name", "a file name");
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw InputError(where, option, "'" + path + "' is a directory", "a file name, not a folder");
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec))
    throw InputError(where, option, "'" + path + "': folder '" + dir.string() + "' does not exist", "a path in an existing folder");
  // Why access(): a read-only mount or a folder without write permission fails here, before the run.
  if (::access(dir.c_str(), W_OK) != 0)
    throw InputError(where, option, "'" + path + "': cannot write in folder '" + dir.string() + "' (" + std::strerror(errno) + ")",
                     "a writable folder");
  if (fs::exists(path, ec) && ::access(path.c_str(), W_OK) != 0)
    throw InputError(where, option, "'" + path + "' exists and is not writable", "a writable file");
}

namespace {
// One spelling per file: absolute, symlinks of the existing part resolved, "." and ".." folded.
fs::path identity(const std::string& p) {
  std::error_code ec;
  fs::path abs = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? fs::absolute(p).lexically_normal() : abs;
}
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);  // hard links too
  return identity(a) == identity(b);
}
}  // namespace

void check_outputs_distinct(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  const std::string where = "command line";
  for (size_t i = 0; i < outputs.size(); ++i) {
    for (size_t j = i + 1; j < outputs.size(); ++j)
      if (same_file(outputs[i].second, outputs[j].second))
        throw InputError(where, outputs[i].first, "'" + outputs[i].second + "' is also the " + outputs[j].first + " output",
                         "a different file for each output");
    for (const NamedPath& in : inputs)
      if (same_file(outputs[i].second, in.second))
        throw InputError(where, outputs[i].first, "'" + outputs[i].second + "' is the " + in.first + " input; it would be overwritten",
                         "an output path that is not an input");
  }
}

namespace {
std::string host_name() {
  char b[256] = {0};
  if (::gethostname(b, sizeof b - 1) != 0 || !b[0]) return "host";
  std::string h(b);
  for (char& c : h)
    if (c == '/' || c == '.') c = '_';  // one name component, no dots: the prefix parses back
  return h;
}

// A new file `<prefix><pid>.<6 random characters>` made with O_EXCL, so it never names an existing
// file (mkstemp's idea, with the process's umask for the mode the output will keep). -1 on failure.
int create_unique(const std::string& prefix, std::string& name) {
  static thread_local std::mt19937_64 gen{std::random_device{}() ^ static_cast<uint64_t>(::getpid())};
  static const char kChars[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  for (int attempt = 0; attempt < 100; ++attempt) {
    name = prefix + std::to_string(::getpid()) + ".";
    for (int k = 0; k < 6; ++k) name += kChars[gen() % (sizeof kChars - 1)];
    const int fd = ::open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

// A hard link to `path` under a new unique name (the older file kept while the new one is renamed
// over it); a file system without hard links gets a rename instead (`moved` true). False on failure.
bool keep_older(const std::string& path, std::string& backup, bool& moved) {
  const std::string prefix = path + ".old." + host_name() + ".";
  std::string name;
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = create_unique(prefix, name);
    if (fd < 0) return false;
    ::close(fd);
    ::unlink(name.c_str());  // only the unique name was wanted; link() needs it free
    if (::link(path.c_str(), name.c_str()) == 0) {
      backup = name;
      moved = false;
      return true;
    }
    if (errno == EEXIST) continue;
    if (::rename(path.c_str(), name.c_str()) == 0) {
      backup = name;
      moved = true;
      return true;
    }
    return false;
  }
  return false;
}
}  // namespace

std::string temp_prefix(const std::string& path) { return path + ".tmp." + host_name() + "."; }

int remove_stale_temporaries(const std::string& path) {
  const fs::path p(path);
  fs::path dir = p.parent_path();
  if (dir.empty()) dir = ".";
  const std::string prefix = fs::path(temp_prefix(path)).filename().string();
  int removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // <pid>.<6 characters>
    const size_t dot = rest.find('.');
    if (dot == 0 || dot == std::string::npos || rest.size() - dot - 1 != 6) continue;
    if (rest.find_first_not_of("0123456789") != dot) continue;
    const long pid = std::strtol(rest.substr(0, dot).c_str(), nullptr, 10);
    if (pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    // Only a process that no longer exists: a live one (or a reused pid) keeps its file.
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    if (::unlink(it->path().c_str()) == 0) ++removed;
  }
  return removed;
}

CheckedFile::CheckedFile(const std::string& path) : path_(path) {
  remove_stale_temporaries(path);
  const int fd = create_unique(temp_prefix(path), tmp_);
  if (fd < 0) throw OutputError(path, std::string("cannot create a temporary file beside it: ") + std::strerror(errno));
  f_ = ::fdopen(fd, "w");
  if (!f_) {
    const int e = errno;
    ::close(fd);
    ::unlink(tmp_.c_str());
    throw OutputError(tmp_, std::string("cannot open: ") + std::strerror(e));
  }
}

CheckedFile::~CheckedFile() {
  if (f_) std::fclose(f_);
  if (!placed_) ::unlink(tmp_.c_str());  // not placed: the run failed, leave nothing behind
}

void CheckedFile::printf(const char* fmt, ...) {
  if (err_ || !f_) return;
  errno = 0;
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vfprintf(f_, fmt, ap);
  va_end(ap);
  if (n < 0) err_ = errno ? errno : EIO;
}

void CheckedFile::write(const std::string& text) {
  if (err_ || !f_) return;
  errno = 0;
  if (std::fwrite(text.data(), 1, text.size(), f_) != text.size()) err_ = errno ? errno : EIO;
}

void CheckedFile::complete() {
  if (completed_) return;
  if (!f_) throw OutputError(path_, "the temporary file was closed before it was complete");
  // A full disk often shows only at the flush or the close: check both, and fsync so
  // the data is on the device before the rename makes it visible.
  errno = 0;
  if (!err_ && std::fflush(f_) != 0) err_ = errno ? errno : EIO;
  if (!err_ && std::ferror(f_)) err_ = EIO;
  if (!err_ && ::fsync(fileno(f_)) != 0 && errno != EINVAL) err_ = errno;
  if (std::fclose(f_) != 0 && !err_) err_ = errno ? errno : EIO;
  f_ = nullptr;
  if (err_) {
    ::unlink(tmp_.c_str());
    throw OutputError(path_, std::string("cannot write: ") + std::strerror(err_));
  }
  completed_ = true;
}

void CheckedFile::finish() {
  if (placed_) throw OutputError(path_, "finished twice");
  complete();
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp_.c_str());
    throw OutputError(path_, std::string("cannot rename the finished file into place: ") + std::strerror(e));
  }
  placed_ = true;
}

OutputTransaction::~OutputTransaction() = default;  // each CheckedFile not placed removes its temporary

CheckedFile& OutputTransaction::file(const std::string& path) {
  if (committed_) throw std::logic_error("OutputTransaction: an output added after the commit");
  files_.push_back(std::make_unique<CheckedFile>(path));
  return *files_.back();
}

void OutputTransaction::text(const std::string& path, const std::string& content) { file(path).write(content); }

void OutputTransaction::commit() {
  if (committed_) return;
  for (auto& f : files_) f->complete();  // throws: nothing renamed yet, the destructors clean up
  struct Step {
    std::string backup;  // the older file, kept until every output is in place
    bool moved = false;  // the older file was renamed away (no hard links), not linked
    bool placed = false;
  };
  std::vector<Step> steps(files_.size());
  // Puts every older file back and takes every new one away (a placed file's temporary is gone;
  // the others' go with their destructors).
  auto roll_back = [&](size_t upto) {
    for (size_t j = upto + 1; j-- > 0;) {
      const CheckedFile& f = *files_[j];
      Step& s = steps[j];
      if (s.placed || s.moved) {
        if (!s.backup.empty()) std::rename(s.backup.c_str(), f.path_.c_str());
        else if (s.placed) ::unlink(f.path_.c_str());
      } else if (!s.backup.empty()) {
        ::unlink(s.backup.c_str());
      }
    }
  };
  for (size_t i = 0; i < files_.size(); ++i) {
    CheckedFile& f = *files_[i];
    Step& s = steps[i];
    struct stat st;
    const bool older = ::lstat(f.path_.c_str(), &st) == 0;
    if (older && S_ISDIR(st.st_mode)) {  // became a folder after the checks: never moved away
      roll_back(i);
      throw OutputError(f.path_, "cannot replace a folder with the finished file");
    }
    if (older && !keep_older(f.path_, s.backup, s.moved)) {
      const int e = errno;
      roll_back(i);
      throw OutputError(f.path_, std::string("cannot keep the older file while replacing it: ") + std::strerror(e));
    }
    if (std::rename(f.tmp_.c_str(), f.path_.c_str()) != 0) {
      const int e = errno;
      roll_back(i);
      throw OutputError(f.path_, std::string("cannot rename the finished file into place: ") + std::strerror(e));
    }
    s.placed = true;
    f.placed_ = true;
  }
  for (const Step& s : steps)
    if (!s.backup.empty()) ::unlink(s.backup.c_str());
  committed_ = true;
}

std::string unique_log_name(const std::string& dir, std::time_t now, long pid) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d_%H%M%S", std::localtime(&now));
  const std::string base = dir + "/log_" + stamp + "_" + std::to_string(pid);
  for (int k = 1;; ++k) {
    const std::string name = base + (k == 1 ? "" : "_" + std::to_string(k)) + ".csv";
    const std::string stem = name.substr(0, name.size() - 4);
    if (!fs::exists(name, ec) && !fs::exists(stem + ".params.xml", ec)) return name;
  }
}

void write_file_atomically(const std::string& path, const std::string& text) {
  CheckedFile f(path);
  f.write(text);
  f.finish();
}

}  // namespace uwbsim
