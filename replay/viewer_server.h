// dem-replay --serve: the browser viewer's files, the ones --html writes, made in memory and
// served over HTTP on the loopback interface only (cpp-httplib), for logs too large to copy
// around as a folder or to open from the file system comfortably.
#pragma once
#include <functional>
#include <vector>

#include "html_viewer.h"

namespace dem::replay {

// Serves each file at /NAME, and index.html at /, on 127.0.0.1:`port` (0: any free port); calls
// `listening` with the port once connections are accepted and returns after SIGINT or SIGTERM.
// Throws std::runtime_error when the port cannot be bound.
void serve_viewer(const std::vector<ViewerFile>& files, int port, const std::function<void(int port)>& listening);

}  // namespace dem::replay
