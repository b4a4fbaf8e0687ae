// When no grasp is found, compute() says which stage removed the candidates
// and the likely fix (GraspabilityEstimation::getDiagnosis()); hand files that
// look like metres are refused.
#include <graspability/graspability_estimation.h>
#include <graspability/scene/container.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

constexpr double kDeg = M_PI / 180.0;

std::string diagnose(const Cloud::ConstPtr& cloud, const gr::HandModel& hand,
                     gr::UnknownCells unknown = gr::UnknownCells::ShadowCeiling) {
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  gr::SearchParams p = est.getSearchParams();
  p.width_step_m = 0.02;
  p.angle_step_rad = 30 * kDeg;
  est.setSearchParams(p);
  est.setHand(hand);
  est.setUnknownCells(unknown);
  est.setInputCloud(cloud);
  std::vector<gr::Grasp> grasps;
  EXPECT_TRUE(est.compute(grasps));
  EXPECT_TRUE(grasps.empty());
  EXPECT_EQ(est.getDiagnosis().empty(), !grasps.empty());
  return est.getDiagnosis() + " [" + est.getContainer().summary() + "]";
}

}  // namespace

TEST(Diagnostics, PartTooLowForTheGripSaysNoLevelFillsTheGap) {
  // A 5 mm thin plate on the floor: the fingers, stopping 3 mm above the
  // floor, cannot reach the hand's 10 mm minimum grip depth below its top.
  gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
  gr::SceneBox& plate = scene.boxes.at(0);
  plate.size_m.z() = 0.005;
  plate.pose.translation().z() = 0.8 - 0.0025;
  const Cloud::Ptr cloud = gr::renderScene(scene, 1);
  const std::string why = diagnose(cloud, gr::defaultParallelHand());
  EXPECT_NE(why.find("no level fills the hand's gap"), std::string::npos) << why;
  EXPECT_NE(why.find("min_grip_depth_mm"), std::string::npos) << why;
}

TEST(Diagnostics, UnknownCellsAsObstaclesSayEveryPlaceCollides) {
  // The box on its floor with every floor point within 40 mm of the box
  // removed (no data): with unknown = obstacle every finger placement next to
  // the box lies in unknown cells.
  const gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
  const gr::SceneBox& box = scene.boxes.at(0);
  Cloud::Ptr cloud = gr::renderScene(scene, 1);
  const Eigen::Isometry3d to_box = box.pose.inverse();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (auto& p : *cloud) {
    if (!std::isfinite(p.z)) continue;
    const Eigen::Vector3d local = to_box * Eigen::Vector3d(p.x, p.y, p.z);
    const bool on_box = p.z < 0.8 - 0.002;  // the floor lies at z = 0.8 m
    const double outside = std::max(std::abs(local.x()) - box.size_m.x() / 2,
                                    std::abs(local.y()) - box.size_m.y() / 2);
    if (!on_box && outside < 0.04) p.x = p.y = p.z = nan;
  }
  const std::string why = diagnose(cloud, gr::defaultParallelHand(), gr::UnknownCells::Obstacle);
  EXPECT_NE(why.find("collides with the fingers"), std::string::npos) << why;
  EXPECT_NE(why.find("unknown"), std::string::npos) << why;
}

TEST(Diagnostics, EmptyBinHasNothingToGrasp) {
  const Cloud::Ptr cloud = gr::renderScene(gr::makeNamedScene("bin-empty", 103), 103);
  const std::string why = diagnose(cloud, gr::defaultParallelHand());
  // Nothing rises above the floor; the walls are excluded.
  EXPECT_FALSE(why.empty());
  EXPECT_TRUE(why.find("nothing above the support") != std::string::npos) << why;
}

TEST(Diagnostics, HandFileInMetresIsRefused) {
  const std::string yaml =
      "type: parallel\nfinger_width_mm: 0.01\nfinger_breadth_mm: 0.02\nopening_min_mm: 0.02\n"
      "opening_max_mm: 0.06\ninsertion_depth_mm: 0.03\n";
  try {
    gr::HandModel::fromYamlString(yaml, "metres.yaml");
    FAIL() << "a hand in metres under _mm keys was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("metres.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("look like metres"), std::string::npos) << what;
  }
}

TEST(Diagnostics, MinGripDepthKeyIsReadAndChecked) {
  const std::string base =
      "type: parallel\nfinger_width_mm: 10\nfinger_breadth_mm: 20\nopening_min_mm: 20\n"
      "opening_max_mm: 60\ninsertion_depth_mm: 30\n";
  EXPECT_DOUBLE_EQ(gr::HandModel::fromYamlString(base).minGripDepth_m(), 0.010);
  const gr::HandModel h = gr::HandModel::fromYamlString(base + "min_grip_depth_mm: 6\n");
  EXPECT_DOUBLE_EQ(h.minGripDepth_m(), 0.006);
  EXPECT_EQ(gr::HandModel::fromYamlString(h.toYamlString()), h);  // round trip
  EXPECT_THROW(gr::HandModel::fromYamlString(base + "min_grip_depth_mm: 40\n"), std::runtime_error);
}
