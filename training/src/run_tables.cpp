#include "cbtrl/training/run_tables.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "cbtrl/io/bounded_file.h"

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
  if (!fs::exists(path)) throw std::runtime_error(path.string() + ": missing");
  const std::string text = io::readRegularFile(path, io::kMaxTextInputBytes, "a run's JSON file");
  try {
    return nlohmann::ordered_json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

std::size_t CsvTable::column(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) throw std::runtime_error(path + ": no column '" + name + "'");
  return static_cast<std::size_t>(it - columns.begin());
}

double CsvTable::number(std::size_t row, std::size_t c) const {
  const std::string& cell = rows.at(row).at(c);
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(cell, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != cell.size()) {
    throw std::runtime_error(path + ":" + std::to_string(row + 2) + ": " + columns.at(c) + " '" + cell + "' is not a number");
  }
  return value;
}

CsvTable readRunCsv(const fs::path& path) {
  if (!fs::exists(path)) throw std::runtime_error(path.string() + ": missing");
  std::istringstream in(io::readRegularFile(path, io::kMaxTextInputBytes, "a run's table"));
  auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::string cell;
    std::istringstream ss(line);
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
  };
  CsvTable t;
  t.path = path.string();
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(t.path + ": empty (no header)");
  t.columns = cells(line);
  for (int n = 2; std::getline(in, line); ++n) {
    t.rows.push_back(cells(line));
    if (t.rows.back().size() != t.columns.size()) {
      throw std::runtime_error(t.path + ":" + std::to_string(n) + ": " + std::to_string(t.rows.back().size()) +
                               " cells, the header has " + std::to_string(t.columns.size()));
    }
  }
  return t;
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
