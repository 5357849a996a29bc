#include "cbtrl/view/live_server.h"

#include <httplib.h>

#include <charconv>
#include <cmath>
#include <thread>

#include "cbtrl/view/run_view.h"
#include "web_assets.h"

namespace cbtrl::view {

namespace {

using Json = nlohmann::ordered_json;

void sendJson(httplib::Response& res, const Json& j, int status = 200) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(j.dump(), "application/json");
}

// A query parameter as a number: absent -> fallback; anything but a whole number is a RequestError.
template <typename T>
T parameter(const httplib::Request& req, const char* name, std::optional<T> fallback = std::nullopt) {
  if (!req.has_param(name)) {
    if (fallback) return *fallback;
    throw RequestError(std::string("the query needs ") + name);
  }
  const std::string text = req.get_param_value(name);
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) {
    throw RequestError(std::string(name) + "=" + text.substr(0, 40) + " is not a number");
  }
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value)) throw RequestError(std::string(name) + " is not finite");
  }
  return value;
}

// Runs an API handler: a RequestError is the client's (400), anything else the run's (500); neither stops the server.
template <typename F>
httplib::Server::Handler api(F&& answer) {
  return [answer = std::forward<F>(answer)](const httplib::Request& req, httplib::Response& res) {
    try {
      sendJson(res, answer(req));
    } catch (const RequestError& e) {
      sendJson(res, Json{{"error", e.what()}}, 400);
    } catch (const std::exception& e) {
      sendJson(res, Json{{"error", e.what()}}, 500);
    }
  };
}

}  // namespace

struct LiveServer::Impl {
  explicit Impl(const std::filesystem::path& dir) : view(dir) {}
  RunView view;
  httplib::Server server;
  std::thread thread;
  std::string address;
  int port = 0;
};

LiveServer::LiveServer(const std::filesystem::path& run_dir, const ServeOptions& options)
    : impl_(std::make_unique<Impl>(run_dir)) {
  httplib::Server& s = impl_->server;
  RunView& v = impl_->view;
  for (const WebAsset& a : webAssets()) {
    const std::string path(a.path);
    s.Get(path == "/index.html" ? "/" : path, [&a](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(a.body), std::string(a.type).c_str());
    });
  }
  s.Get("/api/run", api([&v](const httplib::Request&) { return v.run(); }));
  s.Get("/api/tree", api([&v](const httplib::Request&) { return v.tree(); }));
  s.Get("/api/metrics", api([&v](const httplib::Request&) { return v.metrics(); }));
  s.Get("/api/processes", api([&v](const httplib::Request&) { return v.processes(); }));
  s.Get("/api/feasibility", api([&v](const httplib::Request& req) {
          return v.feasibility(parameter<int>(req, "node"), parameter<int>(req, "columns", 100), parameter<int>(req, "rows", 50));
        }));
  s.Get("/api/mask", api([&v](const httplib::Request& req) {
          const double state[4] = {parameter<double>(req, "x"), parameter<double>(req, "y"), parameter<double>(req, "vx", 0.0),
                                   parameter<double>(req, "vy", 0.0)};
          return v.mask(parameter<int>(req, "node"), state);
        }));
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (res.status == 404) sendJson(res, Json{{"error", "no such page: " + req.path}}, 404);
  });
  // Nothing the view serves changes a run: every other method is refused.
  const auto refuse = [](const httplib::Request&, httplib::Response& res) {
    sendJson(res, Json{{"error", "the live view is read-only"}}, 405);
  };
  s.Post(".*", refuse);
  s.Put(".*", refuse);
  s.Delete(".*", refuse);
  s.Patch(".*", refuse);
  // httplib's default also sets SO_REUSEPORT, with which a second server (any
  // process of this user) could bind the same port and take half the requests.
  s.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  impl_->address = options.bind;
  if (options.port < 0 || options.port > 65535)
    throw std::runtime_error("port " + std::to_string(options.port) + " is not 0..65535");
  if (options.port == 0) {
    impl_->port = s.bind_to_any_port(options.bind);
  } else {
    impl_->port = s.bind_to_port(options.bind, options.port) ? options.port : -1;
  }
  if (impl_->port <= 0) {
    throw std::runtime_error("cannot listen on " + options.bind + ":" + std::to_string(options.port) +
                             " (in use, or not an address of this host)");
  }
  impl_->thread = std::thread([this] { impl_->server.listen_after_bind(); });
}

LiveServer::~LiveServer() { stop(); }

void LiveServer::stop() {
  if (!impl_ || !impl_->thread.joinable()) return;
  impl_->server.stop();
  impl_->thread.join();
}

int LiveServer::port() const { return impl_->port; }

std::string LiveServer::url() const {
  const bool v6 = impl_->address.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + impl_->address + "]" : impl_->address) + ":" + std::to_string(impl_->port) + "/";
}

}  // namespace cbtrl::view
