#pragma once
// `cbtrl summarize DIR`: the table of several runs (DIR/<method>/seed*/), mean and
// sd over seeds, as Markdown (for the warehouse, the paper's Table I and each
// controller alone in its set-up). With `figures`, also the training curves of
// every stage, one line per method, as PNGs in that directory.

#include <iosfwd>
#include <string>

namespace cbtrl::apps {
int runSummarize(const std::string& dir, std::ostream& out, std::ostream& err, const std::string& figures = "");
}
