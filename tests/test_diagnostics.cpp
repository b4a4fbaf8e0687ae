// When no grasp is found, compute() says which stage removed the candidates
// and the likely fix (GraspabilityEstimation::getDiagnosis()); hand files that
// look like metres are refused.
#include <graspability/graspability_estimation.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <pcl/point_types.h>

#include <cmath>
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
  return est.getDiagnosis();
}

}  // namespace

TEST(Diagnostics, HandTooLargeForThePartsSaysNoLevelFillsTheGap) {
  const Cloud::Ptr cloud = gr::renderScene(gr::makeNamedScene("box", 1), 1);
  // A 0.12 × 0.04 m box between fingers opening 0.3–0.4 m: it never fills half the gap.
  const gr::HandModel huge = gr::HandModel::parallel(0.02, 0.05, 0.30, 0.40, 0.03);
  const std::string why = diagnose(cloud, huge);
  EXPECT_NE(why.find("no level fills the hand's gap"), std::string::npos) << why;
  EXPECT_NE(why.find("smaller hand"), std::string::npos) << why;
}

TEST(Diagnostics, UnknownCellsAsObstaclesSayEveryPlaceCollides) {
  // A tall box seen from the side of the optical axis: its shadow lies where
  // one finger must go; with unknown = obstacle every grasp across it collides.
  gr::SyntheticScene s;
  s.camera.width = 320;
  s.camera.height = 240;
  s.camera.fx = s.camera.fy = 300.0;
  s.camera.cx = 159.5;
  s.camera.cy = 119.5;
  s.floor_offset_m = -0.6;
  gr::SceneBox tall;
  tall.size_m = {0.03, 0.12, 0.15};
  tall.pose.translation() = Eigen::Vector3d(0.15, 0.0, 0.6 - 0.075);
  s.boxes = {tall};
  const Cloud::Ptr cloud = gr::renderScene(s, 2);
  const std::string why = diagnose(cloud, gr::defaultParallelHand(), gr::UnknownCells::Obstacle);
  EXPECT_NE(why.find("collides with the fingers"), std::string::npos) << why;
  EXPECT_NE(why.find("unknown"), std::string::npos) << why;
}

TEST(Diagnostics, EmptyBinHasNothingToGrasp) {
  const Cloud::Ptr cloud = gr::renderScene(gr::makeNamedScene("bin-empty", 103), 103);
  const std::string why = diagnose(cloud, gr::defaultParallelHand());
  // The floor is below every level that still grips; the walls are excluded.
  EXPECT_FALSE(why.empty());
  EXPECT_TRUE(why.find("no level") != std::string::npos) << why;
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
