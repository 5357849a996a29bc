#include "cbtrl/training/warehouse/environment.h"

#include "cbtrl/envs/warehouse.h"
#include "cbtrl/training/warehouse/figures.h"
#include "cbtrl/training/warehouse/summary_table.h"

namespace cbtrl::training::warehouse {

EnvironmentEntry environmentEntry() {
  EnvironmentEntry e;
  e.name = "warehouse";
  e.make = [] { return std::make_unique<envs::Warehouse>(); };
  e.evaluation_figure = [](const EvaluationFigure& f, const EvalResult& r) {
    writeTrajectories(f.path, r, f.setup == "task_eval", f.progression_names, f.title);
  };
  e.summary_table = writeSummaryTable;
  return e;
}

}  // namespace cbtrl::training::warehouse
