// The viewer's HTTP server; see viewer_server.h.
#include "viewer_server.h"

#include <httplib.h>
#include <pthread.h>

#include <csignal>
#include <stdexcept>
#include <string>
#include <thread>

namespace dem::replay {
namespace {

const char* content_type(const std::string& name) {
  if (name.ends_with(".html")) return "text/html; charset=utf-8";
  if (name.ends_with(".js")) return "text/javascript; charset=utf-8";
  return "application/octet-stream";
}

// The route of /NAME: httplib's route patterns are regular expressions, and file names have dots.
std::string route(const std::string& name) {
  std::string o = "/";
  for (char c : name) {
    if (std::string_view("\\^$.|?*+()[]{}").find(c) != std::string_view::npos) o += '\\';
    o += c;
  }
  return o;
}

}  // namespace

void serve_viewer(const std::vector<ViewerFile>& files, int port, const std::function<void(int port)>& listening) {
  // The stop signals are taken by sigwait() below rather than by a handler, since stopping the
  // server is not async-signal-safe; blocked before the server's threads start, which inherit it.
  sigset_t stop_signals, previous;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, &previous);

  httplib::Server server;
  // A browser holds its connections open; stop() waits for them up to this long.
  server.set_keep_alive_timeout(1);
  for (const ViewerFile& f : files) {
    auto send = [&f](const httplib::Request&, httplib::Response& res) { res.set_content(f.body, content_type(f.name)); };
    server.Get(route(f.name), send);
    if (f.name == "index.html") server.Get("/", send);
  }
  const int bound = port == 0 ? server.bind_to_any_port("127.0.0.1") : server.bind_to_port("127.0.0.1", port) ? port : -1;
  if (bound <= 0) {
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    throw std::runtime_error("cannot listen on 127.0.0.1:" + std::to_string(port) + " (in use? --port 0 takes a free one)");
  }
  std::thread listener([&server] { server.listen_after_bind(); });
  listening(bound);
  int signal = 0;
  sigwait(&stop_signals, &signal);
  server.stop();
  listener.join();
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
}

}  // namespace dem::replay
