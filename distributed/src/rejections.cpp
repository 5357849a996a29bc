#include "cbtrl/distributed/rejections.h"

namespace cbtrl::distributed {

namespace {
// Sender names end up in logs and JSON keys: keep them short and printable.
std::string printable(const std::string& name) {
  std::string out;
  for (const char c : name.substr(0, 64)) out += (c >= 32 && c < 127) ? c : '?';
  return out;
}
constexpr std::size_t kMaxSenders = 256;
}  // namespace

Rejections::Rejections(std::string consumer, std::ostream& log) : consumer_(std::move(consumer)), log_(log) {}

void Rejections::add(const std::string& from, const std::string& item, const std::string& reason) {
  ++count_;
  const std::string sender = printable(from);
  const bool known = senders_.count(sender) > 0;
  Sender& s = known || senders_.size() < kMaxSenders ? senders_[sender] : senders_["(other senders)"];
  if (s.rejected++ == 0) {
    s.first_reason = reason;
    log_ << consumer_ << ": dropped " << item << " from '" << sender << "': " << reason
         << " (later ones from it are only counted)" << std::endl;
  }
}

nlohmann::ordered_json Rejections::toJson() const {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [sender, s] : senders_) j[sender] = {{"rejected", s.rejected}, {"first_reason", s.first_reason}};
  return j;
}

}  // namespace cbtrl::distributed
