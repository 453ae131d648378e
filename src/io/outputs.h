// Output files of a run (summary, CSV log, saved preferences, flight log): checked before the
// run, written under unique temporary names with every write checked, committed together at the
// end (OutputTransaction), and never allowed to be an input or each other.
#pragma once
#include <cstdio>
#include <ctime>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace uwbsim {

/// An output that could not be written (disk full, I/O error): exit status 3.
class OutputError : public std::runtime_error {
 public:
  OutputError(const std::string& path, const std::string& what) : std::runtime_error(path + ": " + what) {}
};

// Exit statuses (kExitWriteError for an OutputError): include/uwbsim/error.h.

/// Throws InputError (exit 2) unless `path` names a file that can be created:
/// not a directory, its folder exists and is writable. `option` names the flag.
void check_output_path(const std::string& path, const std::string& option);

/// A named file: (option or preference that names it, path).
using NamedPath = std::pair<std::string, std::string>;

/// Throws InputError if two outputs are the same file, or an output is one of the inputs.
void check_outputs_distinct(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

/// The prefix of the temporary files made for `path` by this host: `<path>.tmp.<host>.`; a
/// temporary is `<prefix><pid>.<6 random characters>` (mkstemp), so it never names an existing file.
std::string temp_prefix(const std::string& path);

/// Removes the temporaries of `path` (temp_prefix) left by processes of this host that no longer
/// exist (a run killed with kill -9); those of live processes and of other hosts are kept.
/// Returns how many were removed.
int remove_stale_temporaries(const std::string& path);

/// A FILE* whose every write is checked: the first failure (errno) is kept, later
/// writes are skipped, and complete()/finish() report it. Writes never throw, so it can be
/// used where an exception must not escape (the engine's between-epochs step).
class CheckedFile {
 public:
  /// Creates a new temporary file beside `path` (temp_prefix); throws OutputError if it cannot.
  explicit CheckedFile(const std::string& path);
  ~CheckedFile();  // not placed: removes the temporary file
  CheckedFile(const CheckedFile&) = delete;
  CheckedFile& operator=(const CheckedFile&) = delete;

  void printf(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  void write(const std::string& text);
  bool failed() const { return err_ != 0; }
  /// Flushes, syncs and closes the temporary file; on any failure removes it and throws OutputError.
  void complete();
  /// complete(), then renames the temporary onto the path (one file alone; a run's outputs go
  /// through OutputTransaction::commit instead). Throws OutputError.
  void finish();
  const std::string& path() const { return path_; }
  const std::string& temp() const { return tmp_; }

 private:
  friend class OutputTransaction;
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  int err_ = 0;
  bool completed_ = false, placed_ = false;
};

/// All the outputs of one run, committed together (README "Outputs"). Each is written under its
/// own unique temporary in its destination folder; commit() completes them all, then renames each
/// into place, keeping a hard link to the older file it replaces until every rename has succeeded:
/// if one fails, the outputs already placed are taken back and the older files put back. So after
/// an error (an exception, a failed write, a failed rename) no output exists that did not exist
/// before, and every older file at an output path is as it was. Used by swarmulator (simulated and
/// replayed runs) and by anything else that writes a run's files.
class OutputTransaction {
 public:
  OutputTransaction() = default;
  ~OutputTransaction();  // not committed: every temporary removed, no destination touched
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;

  /// A new output at `path` (stale temporaries of it removed first); written until commit().
  CheckedFile& file(const std::string& path);
  /// An output whose whole content is known.
  void text(const std::string& path, const std::string& content);
  /// Every output into place, or none (see the class comment). Throws OutputError.
  void commit();
  bool committed() const { return committed_; }

 private:
  std::vector<std::unique_ptr<CheckedFile>> files_;
  bool committed_ = false;
};

/// LOG=ON's name for a run's log: `<dir>/log_<YYYYmmdd_HHMMSS>_<pid>[_<k>].csv` (local time), the
/// first k whose log and preferences copy do not exist, so runs started in the same second (a loop
/// over seeds, parallel runs) each keep their own log. Creates `dir`.
std::string unique_log_name(const std::string& dir, std::time_t now, long pid);

/// Writes `text` to `path` through CheckedFile (temporary name, checked, renamed).
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace uwbsim
