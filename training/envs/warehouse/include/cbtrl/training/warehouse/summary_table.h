#pragma once
// `cbtrl summarize DIR` for warehouse runs: the paper's Table I over seeds (rows
// BTRL, BTRL w. pc, BT-Penalty, BT-Penalty w. pc, CBTRL; mean ± sd), where the
// evaluations' time went and ended by node, and each controller alone in its set-up.

#include <filesystem>
#include <iosfwd>

namespace cbtrl::training::warehouse {

void writeSummaryTable(const std::filesystem::path& dir, std::ostream& out);

}  // namespace cbtrl::training::warehouse
