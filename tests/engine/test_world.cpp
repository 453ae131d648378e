// The world's neighbour lists (src/engine/world.cpp, refresh_neighbours): range-limited ranging's "who
// hears whom", built through a spatial hash, against every pair of agents.
#include <gtest/gtest.h>

#include <vector>

#include "engine/world.h"
#include "test_util.h"
#include "uwbsim/geometry.h"

namespace uwbsim {
namespace {

void expect_lists_are_every_pair_in_range(const Scenario& s) {
  const std::unique_ptr<World> w = make_world(s, false);
  const double r = s.prefs.twr_range_m;
  size_t pairs = 0;
  for (size_t i = 0; i < w->agents.size(); ++i) {
    const Kinematics& ki = w->agents[i].vehicle->kin();
    std::vector<int> want;
    for (size_t j = 0; j < w->agents.size(); ++j) {
      const Kinematics& kj = w->agents[j].vehicle->kin();
      if (j != i && distance_m(ki.x_m - kj.x_m, ki.y_m - kj.y_m) <= r) want.push_back(static_cast<int>(j));
    }
    ASSERT_EQ(w->agents[i].neighbours, want) << "agent " << i << ", range " << r;  // ascending ids
    EXPECT_EQ(w->neighbour_count[i], static_cast<int>(want.size()) + 1);
    pairs += want.size();
  }
  EXPECT_GT(pairs, 0u);
}

TEST(World, NeighbourListsAreEveryPairWithinRangeInIdOrder) {
  // conf/large.xml's loop (cells on both sides of 0, ~100 neighbours at 12 m, a few at 1 m) and the
  // default trajectory crowded (many agents per cell, cells of 0.3 m).
  for (const char* range : {"twr_range_m=12", "twr_range_m=3", "twr_range_m=1"}) {
    Params p = load_params_file("conf/large.xml");
    apply_override(p, "agents=1024", "test");
    apply_override(p, range, "test");
    expect_lists_are_every_pair_in_range(*compile_scenario(p, "test"));
  }
  expect_lists_are_every_pair_in_range(*test::scenario({"agents=300", "twr_range_m=0.3", "ranging_hz=10"}));
}

}  // namespace
}  // namespace uwbsim
