#include "cbtrl/bt/status.h"

namespace cbtrl::bt {

std::string_view toString(Status status) {
  switch (status) {
    case Status::Running:
      return "RUNNING";
    case Status::Success:
      return "SUCCESS";
    case Status::Failure:
      return "FAILURE";
  }
  return "UNKNOWN";
}

}  // namespace cbtrl::bt
