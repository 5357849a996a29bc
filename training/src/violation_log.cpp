#include "cbtrl/training/violation_log.h"

#include <algorithm>
#include <fstream>
#include <stdexcept>

namespace cbtrl::training {

ViolationLog::ViolationLog(std::filesystem::path path, std::vector<std::string> observation_names, std::string actor)
    : path_(std::move(path)), observation_names_(std::move(observation_names)), actor_(std::move(actor)) {
  std::filesystem::remove(path_);
}

void ViolationLog::record(std::size_t stage, const std::string& controller, long env_steps,
                          const std::vector<actors::EpisodeRecord>& episodes) {
  for (const auto& e : episodes) {
    for (const auto& v : e.violation_events) {
      if (!out_) {
        std::vector<std::string> columns;
        if (!actor_.empty()) columns.push_back("actor");
        for (const char* c :
             {"stage", "controller", "env_steps", "episode", "step", "node", "action", "mask_fallback", "blamed"}) {
          columns.emplace_back(c);
        }
        for (const auto& n : observation_names_) columns.push_back("obs_" + n);
        std::filesystem::create_directories(path_.parent_path());
        out_.emplace(path_, std::move(columns));
      }
      std::string blamed;
      for (const auto& c : v.blamed) blamed += (blamed.empty() ? "" : ";") + c;
      std::vector<std::string> row;
      if (!actor_.empty()) row.push_back(actor_);
      for (std::string cell :
           {std::to_string(stage), controller, std::to_string(env_steps), std::to_string(e.id), std::to_string(v.step), v.node,
            std::to_string(v.action), std::string(v.mask_fallback ? "1" : "0"), blamed}) {
        row.push_back(std::move(cell));
      }
      for (const float x : v.observation) row.push_back(formatNumber(x, 6));
      out_->row(row);
      ++rows_;
    }
  }
}

long mergeViolationLogs(const std::filesystem::path& actors_dir, const std::filesystem::path& merged) {
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(actors_dir)) {
    for (const auto& entry : std::filesystem::directory_iterator(actors_dir)) {
      const std::string name = entry.path().filename().string();
      if (name.size() > 15 && name.ends_with("_violations.csv")) files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  std::filesystem::remove(merged);
  if (files.empty()) return 0;
  std::string header, contents;
  long rows = 0;
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string line;
    if (!std::getline(in, line)) continue;
    if (header.empty()) {
      header = line;
    } else if (line != header) {
      throw std::runtime_error(f.string() + ": its header differs from the other actors' violation logs");
    }
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      contents += line + "\n";
      ++rows;
    }
  }
  if (header.empty()) return 0;
  writeFileAtomically(merged, header + "\n" + contents);
  return rows;
}

}  // namespace cbtrl::training
