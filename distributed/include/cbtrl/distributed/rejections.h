#pragma once
// Messages from the network that a process drops because they do not fit the run,
// counted per sender: the first of each sender is named in the process log, the
// rest only counted, and the table goes into the run's reports. Sender names are
// made printable and the table is bounded, so a flood of invented names cannot
// grow it (256 names, then one shared row).

#include <map>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

namespace cbtrl::distributed {

class Rejections {
 public:
  /// `consumer` names this process in the log.
  Rejections(std::string consumer, std::ostream& log);
  /// Counts a dropped message; `item` says which one ("batch 3", "version 7").
  void add(const std::string& sender, const std::string& item, const std::string& reason);
  long count() const { return count_; }
  /// Per sender: {"rejected": n, "first_reason": "..."}.
  nlohmann::ordered_json toJson() const;

 private:
  struct Sender {
    long rejected = 0;
    std::string first_reason;
  };
  std::string consumer_;
  std::ostream& log_;
  std::map<std::string, Sender> senders_;
  long count_ = 0;
};

}  // namespace cbtrl::distributed
