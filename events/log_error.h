// The one error type of the run log: every failure to create, write, open or read it.
#pragma once
#include <stdexcept>
#include <string>

namespace dem::events {

// Any failure of the log (cannot create, disk full, read-only...): the message names the file.
// `sqlite_code` is SQLite's primary result code when SQLite reported it (0 otherwise): it
// decides what remedy() advises.
class LogError : public std::runtime_error {
 public:
  explicit LogError(const std::string& what, int sqlite_code = 0)
      : std::runtime_error(what), sqlite_code_(sqlite_code) {}
  int sqlite_code() const { return sqlite_code_; }
  // What to do before `dem-sim resume` can continue, for this kind of failure.
  std::string remedy() const;

 private:
  int sqlite_code_;
};

}  // namespace dem::events
