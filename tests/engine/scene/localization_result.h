#pragma once
// Localisation alone as a frame result (boxes only, no bodies), for scoring with evaluateFrame.
#include "hmr/scene/localize.h"
#include "hmr/scene/pipeline.h"

namespace hmr::test {

inline FrameResult candidatesOnly(const Localization& loc) {
  FrameResult r;
  for (const PersonCandidate& c : loc.persons) {
    PersonResult p;
    p.box = c.box;
    r.persons.push_back(p);
  }
  return r;
}

}  // namespace hmr::test
