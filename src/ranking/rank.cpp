/// @file ranking/rank.cpp
/// @brief The final ranking: NMS among 3D-checked candidates, top-K,
///        back-projection (ranking/rank.h).

#include "ranking/rank.h"

#include <algorithm>
#include <vector>

namespace graspability::detail {

namespace {
bool sameCandidate(const Candidate& a, const Candidate& b) {
  return a.state_index == b.state_index && a.level_index == b.level_index && a.row == b.row &&
         a.col == b.col && a.state.opening_width_m == b.state.opening_width_m &&
         a.state.angle_rad == b.state.angle_rad;
}
}  // namespace

std::vector<Grasp> rankAndVerify(const std::vector<Candidate>& sorted_candidates,
                                 const HeightMap& map, const HandModel& hand,
                                 const RankingParams& ranking, const GraspVerifier* verifier,
                                 int& rejected) {
  rejected = 0;
  // NMS runs among the candidates not (yet) rejected by the 3D check, so a
  // colliding candidate never suppresses a valid neighbour. Each pass rejects
  // at least one candidate or ends, and a verified survivor stays a survivor
  // (removing a candidate only removes suppressors).
  std::vector<Candidate> remaining = sorted_candidates;
  for (;;) {
    const std::vector<Candidate> survivors =
        suppressNonMaxima(remaining, hand, ranking, ranking.top_k);
    std::vector<Grasp> grasps;
    std::vector<Candidate> colliding;
    for (const Candidate& c : survivors) {
      Grasp g = backProject(c, map, hand);
      const GraspCheck check = verifier ? verifier->check(g) : GraspCheck{0, 1, 1};
      if (!check.collisionFree() || !check.closesOnPoints()) {
        colliding.push_back(c);
        continue;
      }
      g.rank = static_cast<int>(grasps.size()) + 1;
      grasps.push_back(g);
    }
    if (colliding.empty()) return grasps;
    rejected += static_cast<int>(colliding.size());
    remaining.erase(std::remove_if(remaining.begin(), remaining.end(),
                                   [&](const Candidate& c) {
                                     return std::any_of(
                                         colliding.begin(), colliding.end(),
                                         [&](const Candidate& x) { return sameCandidate(c, x); });
                                   }),
                    remaining.end());
  }
}

}  // namespace graspability::detail
