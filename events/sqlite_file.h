// Whether a file starts with SQLite's 16-byte header: checked before opening, so that a path
// that is not a database is never created, touched or overwritten.
#pragma once
#include <algorithm>
#include <fstream>
#include <string>

namespace dem::events {

inline bool has_sqlite_header(const std::string& path) {
  static constexpr char kMagic[16] = {'S', 'Q', 'L', 'i', 't', 'e', ' ', 'f',
                                      'o', 'r', 'm', 'a', 't', ' ', '3', '\0'};
  std::ifstream in(path, std::ios::binary);
  char head[16] = {};
  if (!in.read(head, sizeof head)) return false;
  return std::equal(head, head + 16, kMagic);
}

}  // namespace dem::events
