// dem-replay --serve: serves on 127.0.0.1 only exactly the files --html writes, nothing else,
// and stops cleanly on SIGINT; a port in use is refused with exit 2.
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "synthetic_log.h"
#include "tool_run.h"

namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  fs::path p = fs::path(DEM_TEST_SCRATCH) / "serve" / name;
  fs::create_directories(p.parent_path());
  fs::remove_all(p);
  return p;
}

std::string file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// dem-replay --serve as a child process, its stderr on a pipe.
struct Server {
  pid_t pid = -1;
  int err = -1;
  std::string said;  // its stderr so far

  Server(const std::string& log, int port) {
    int fds[2];
    REQUIRE(pipe(fds) == 0);
    pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      dup2(fds[1], 2);
      close(fds[0]), close(fds[1]);
      const std::string p = std::to_string(port);
      execl(DEM_REPLAY_EXE, DEM_REPLAY_EXE, log.c_str(), "--serve", "--port", p.c_str(), "--frames", "20",
            static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    err = fds[0];
  }
  // Reads stderr until `re` matches it or `seconds` pass (or the process closes it).
  std::smatch wait_for(const std::regex& re, int seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    std::smatch m;
    while (!std::regex_search(said, m, re) && std::chrono::steady_clock::now() < end) {
      pollfd p{err, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      char buf[512];
      const ssize_t n = read(err, buf, sizeof buf);
      if (n <= 0) break;
      said.append(buf, static_cast<std::size_t>(n));
    }
    std::regex_search(said, m, re);
    return m;
  }
  // Waits for the process to exit up to `seconds`; its exit status, or -1 if still running.
  int wait_exit(int seconds) {
    for (int i = 0; i < 20 * seconds; ++i) {
      int st = 0;
      if (waitpid(pid, &st, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return -1;
  }
  ~Server() {
    if (pid > 0) kill(pid, SIGKILL), waitpid(pid, nullptr, 0);
    if (err >= 0) close(err);
  }
};

// The local address (hex, as /proc/net/tcp writes it) of the socket listening on `port`.
std::string listening_address(int port) {
  std::ifstream tcp("/proc/net/tcp");
  std::string line;
  std::getline(tcp, line);  // header
  char want[8];
  std::snprintf(want, sizeof want, ":%04X", port);
  while (std::getline(tcp, line)) {
    std::istringstream in(line);
    std::string slot, local, remote, state;
    in >> slot >> local >> remote >> state;
    if (state == "0A" && local.ends_with(want)) return local.substr(0, local.size() - 5);
  }
  return "";
}

}  // namespace

TEST_CASE("dem-replay --serve serves on 127.0.0.1 only the files --html writes, and stops on SIGINT", "[html][serve]") {
  const fs::path db = scratch("run.db"), page = scratch("page");
  dem::testing::write_planted_log(db.string(), dem::testing::PlantedRun{});
  REQUIRE(dem::test::run_tool(DEM_REPLAY_EXE, db.string() + " --html " + page.string() + " --frames 20",
                              scratch("html-stderr.txt")).status == 0);

  Server server(db.string(), 0);
  const auto m = server.wait_for(std::regex("at http://127\\.0\\.0\\.1:([0-9]+)/ \\(Ctrl-C stops\\)\n"), 60);
  REQUIRE(!m.empty());
  const int port = std::stoi(m[1]);
  CHECK(listening_address(port) == "0100007F");  // 127.0.0.1, not every interface

  httplib::Client client("127.0.0.1", port);
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(page)) {
    const std::string name = entry.path().filename().string();
    auto res = client.Get(("/" + name).c_str());
    REQUIRE(res);
    CHECK(res->status == 200);
    CHECK(res->body.size() == fs::file_size(entry.path()));
    CHECK(res->body == file_text(entry.path()));
    CHECK(res->get_header_value("Content-Type") ==
          (name.ends_with(".html") ? "text/html; charset=utf-8" : "text/javascript; charset=utf-8"));
    ++files;
  }
  CHECK(files >= 4);  // index.html, viewer.js, data.js, snapshot-0.js
  auto root = client.Get("/");
  REQUIRE(root);
  CHECK(root->body == file_text(page / "index.html"));
  for (const char* other : {"/run.db", "/../run.db", "/data.jsx", "/xdata.js"}) {
    auto res = client.Get(other);
    REQUIRE(res);
    CHECK(res->status == 404);
  }

  REQUIRE(kill(server.pid, SIGINT) == 0);
  CHECK(server.wait_exit(10) == 0);
  CHECK(!server.wait_for(std::regex("dem-replay: stopped\n$"), 5).empty());
}

TEST_CASE("dem-replay --serve refuses a port in use", "[html][serve]") {
  const fs::path db = scratch("busy.db");
  dem::testing::write_planted_log(db.string(), dem::testing::PlantedRun{});
  const int held = socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(held >= 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(bind(held, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  REQUIRE(listen(held, 1) == 0);
  socklen_t len = sizeof a;
  getsockname(held, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);

  Server server(db.string(), port);
  CHECK(server.wait_exit(60) == 2);
  CHECK(!server.wait_for(std::regex("dem-replay: cannot listen on 127\\.0\\.0\\.1:" + std::to_string(port)), 5).empty());
  close(held);
}
