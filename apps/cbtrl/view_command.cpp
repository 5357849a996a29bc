#include "cbtrl/view_command.h"

#include <csignal>
#include <filesystem>
#include <thread>

namespace cbtrl::apps {

namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void onViewSignal(int) { g_stop = 1; }
}  // namespace

std::unique_ptr<view::LiveServer> startLiveView(const ServeRequest& request, const std::string& run_dir, const char* who,
                                                std::ostream& err) {
  if (!request.port) return nullptr;
  std::filesystem::create_directories(run_dir);  // the run writes into it; the view shows what is there so far
  view::ServeOptions o;
  o.bind = request.bind;
  o.port = *request.port;
  auto server = std::make_unique<view::LiveServer>(run_dir, o);
  err << who << ": live view of " << run_dir << " at " << server->url() << std::endl;
  return server;
}

int runView(const ViewOptions& options, std::ostream& out, std::ostream& err) {
  try {
    if (!std::filesystem::is_directory(options.run_dir)) throw std::runtime_error(options.run_dir + ": not a directory");
    ServeRequest serve = options.serve;
    if (!serve.port) serve.port = 8765;
    std::signal(SIGINT, onViewSignal);
    std::signal(SIGTERM, onViewSignal);
    const auto server = startLiveView(serve, options.run_dir, "cbtrl view", err);
    out << server->url() << std::endl;  // the first line of stdout: scripts read the port here
    while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    server->stop();
    return 0;
  } catch (const std::exception& e) {
    err << "cbtrl view: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace cbtrl::apps
