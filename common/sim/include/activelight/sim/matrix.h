// The thesis' test matrix (Appendix D, Tables 5-16) as scenarios, plus
// obstacle-free runs on every surface, lighting and speed for false alarms.
#pragma once

#include "activelight/sim/scenario.h"

#include <vector>

namespace activelight::sim {

// Every scenario once per seed 1..seeds; runs shared by several tables appear
// once with all their table names in Scenario::tables. Sorted by folder name.
std::vector<Scenario> thesisMatrix(int seeds);

}  // namespace activelight::sim
