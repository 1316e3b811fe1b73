#include "hmr/core/control.h"

namespace hmr {

bool Control::report(const Progress& p) const {
  if (cancelled()) return true;
  if (progress && !progress(p)) return true;
  return cancelled();
}

const char* terminationName(Termination t) {
  switch (t) {
    case Termination::kConverged:
      return "converged";
    case Termination::kNoConvergence:
      return "no_convergence";
    case Termination::kFailure:
      return "failure";
    case Termination::kCancelled:
      return "cancelled";
  }
  return "failure";
}

std::optional<Termination> terminationFromName(std::string_view name) {
  for (const Termination t : {Termination::kConverged, Termination::kNoConvergence,
                              Termination::kFailure, Termination::kCancelled}) {
    if (name == terminationName(t)) return t;
  }
  return std::nullopt;
}

}  // namespace hmr
