#include "cbtrl/training/run_tables.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace cbtrl::training {

namespace fs = std::filesystem;

std::string SeedStat::str(double scale, int precision) const {
  if (values.empty()) return "-";
  double m = 0;
  for (const double x : values) m += x;
  m /= static_cast<double>(values.size());
  double s = 0;
  for (const double x : values) s += (x - m) * (x - m);
  s = values.size() > 1 ? std::sqrt(s / static_cast<double>(values.size() - 1)) : 0.0;
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(precision > 0 ? 1 : 0);
  o << m * scale << " ± " << s * scale;
  return o.str();
}

nlohmann::ordered_json readRunJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": missing");
  try {
    return nlohmann::ordered_json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

std::vector<fs::path> runsOf(const fs::path& method_dir, const char* file) {
  std::vector<fs::path> runs;
  if (!fs::is_directory(method_dir)) return runs;
  for (const auto& e : fs::directory_iterator(method_dir)) {
    if (e.is_directory() && fs::exists(e.path() / file)) runs.push_back(e.path());
  }
  // By the name's text before its trailing number, then the number.
  auto key = [](const fs::path& p) {
    const std::string name = p.filename().string();
    std::size_t digits = name.size();
    while (digits > 0 && std::isdigit(static_cast<unsigned char>(name[digits - 1]))) --digits;
    const std::string number = name.substr(digits);
    return std::make_tuple(name.substr(0, digits), number.size(), number);
  };
  std::sort(runs.begin(), runs.end(), [&](const fs::path& a, const fs::path& b) { return key(a) < key(b); });
  return runs;
}

std::vector<std::string> methodsIn(const fs::path& dir, std::initializer_list<const char*> known) {
  std::vector<std::string> methods(known.begin(), known.end());
  std::vector<std::string> others;
  if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (e.is_directory() && std::find(methods.begin(), methods.end(), name) == methods.end()) others.push_back(name);
    }
  }
  std::sort(others.begin(), others.end());
  methods.insert(methods.end(), others.begin(), others.end());
  return methods;
}

std::string runsEnvironment(const fs::path& dir) {
  for (const std::string& method : methodsIn(dir, {})) {
    for (const fs::path& run : runsOf(dir / method, "config.yaml")) {
      std::ifstream in(run / "config.yaml");
      // The resolved config writes `env: NAME` at the top level, unquoted.
      for (std::string line; std::getline(in, line);) {
        if (line.rfind("env: ", 0) == 0) return line.substr(5);
      }
    }
  }
  return {};
}

}  // namespace cbtrl::training
