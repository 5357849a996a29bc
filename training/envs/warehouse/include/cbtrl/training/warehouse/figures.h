#pragma once
// The warehouse's figure of an evaluation.

#include <filesystem>
#include <string>
#include <vector>

namespace cbtrl::training {
struct EvalResult;
}  // namespace cbtrl::training

namespace cbtrl::training::warehouse {

/// The warehouse from above: the layout (evaluation layout or training layout),
/// the forklift's route, and each recorded episode's path coloured by the acting
/// node (node_names: the progression, 1-based nodes).
void writeTrajectories(const std::filesystem::path& path, const EvalResult& result, bool evaluation_layout,
                       const std::vector<std::string>& node_names, const std::string& title);

}  // namespace cbtrl::training::warehouse
