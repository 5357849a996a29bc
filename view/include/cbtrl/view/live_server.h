#pragma once
// The live view over HTTP: the page (HTML, JS and CSS built into the binary, no
// network at run time) and its JSON API (/api/run, /api/tree, /api/metrics,
// /api/processes, /api/feasibility, /api/mask), read-only: GET only, nothing
// the requests say is written anywhere. Bound to 127.0.0.1 unless told otherwise.

#include <filesystem>
#include <memory>
#include <string>

namespace cbtrl::view {

struct ServeOptions {
  std::string bind = "127.0.0.1";  ///< the address to listen on; 0.0.0.0 shows the run to the network
  int port = 8765;                 ///< 0: any free port (port() says which)
};

class LiveServer {
 public:
  /// Binds and starts answering on a thread of its own. Throws std::runtime_error
  /// naming the address and port if it cannot bind, or if `run_dir` is no directory.
  LiveServer(const std::filesystem::path& run_dir, const ServeOptions& options);
  ~LiveServer();  ///< stops and joins
  LiveServer(const LiveServer&) = delete;
  LiveServer& operator=(const LiveServer&) = delete;

  int port() const;
  std::string url() const;  ///< http://ADDRESS:PORT/
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cbtrl::view
