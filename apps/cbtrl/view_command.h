#pragma once
// `cbtrl view RUN --serve PORT`: the live view of a run directory until Ctrl-C,
// and the --serve option `cbtrl train` and `cbtrl launch` share.

#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include "cbtrl/view/live_server.h"

namespace cbtrl::apps {

struct ServeRequest {
  std::optional<int> port;  ///< unset: no live view; 0: any free port
  std::string bind = "127.0.0.1";
};

/// Starts the live view of `run_dir` if `request` asks for one and says where on
/// `err`; null otherwise. Throws naming the address if it cannot listen.
std::unique_ptr<view::LiveServer> startLiveView(const ServeRequest& request, const std::string& run_dir, const char* who,
                                                std::ostream& err);

struct ViewOptions {
  std::string run_dir;
  ServeRequest serve;
};
int runView(const ViewOptions& options, std::ostream& out, std::ostream& err);

}  // namespace cbtrl::apps
