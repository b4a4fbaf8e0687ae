// Hostile clouds and parameters at the library level: what users' sensors
// and pipelines really produce (NaN/Inf, millimetres, absurd resolutions and
// hands, out-of-range indices). Every case asserts the exact outcome:
// compute() returning false (PCL_ERROR) / true with no grasp (PCL_WARN), an
// exception with a message naming the problem, or detection that works on the
// usable part and matches a clean reference.
#include <graspability/graspability_estimation.h>
#include <graspability/hand/hand_model.h>
#include <graspability/synthetic/synthetic.h>

#include <gtest/gtest.h>
#include <pcl/common/transforms.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/grasp_checks.h"
#include "support/hostile_files.h"

namespace gr = graspability;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using gr::test::messageOf;

namespace {

constexpr double kDeg = M_PI / 180.0;
const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

// ---------------------------------------------------------------------------
// Clouds given to GraspabilityEstimation.

gr::SearchParams coarseSearch() {
  gr::SearchParams p;
  p.width_step_m = 0.005;
  p.angle_step_rad = 15 * kDeg;
  p.level_step_m = 0.005;
  p.max_levels = 6;
  return p;
}

struct Outcome {
  bool ok = false;
  std::vector<gr::Grasp> grasps;
  std::string log;  ///< what PCL printed (PCL_ERROR / PCL_WARN go to stderr)
};

Outcome detect(const Cloud::ConstPtr& cloud, const gr::HandModel& hand, double resolution_m = 0.002,
               const gr::SearchParams& search = coarseSearch(),
               const Eigen::Vector3d& approach = Eigen::Vector3d::UnitZ()) {
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  est.setInputCloud(cloud);
  est.setHand(hand);
  est.setResolution(resolution_m);
  est.setSearchParams(search);
  est.setApproachAxis(approach);
  Outcome out;
  testing::internal::CaptureStderr();
  out.ok = est.compute(out.grasps);
  out.log = testing::internal::GetCapturedStderr();
  return out;
}

Cloud::Ptr boxScene() { return gr::renderScene(gr::makeNamedScene("box", 1), 1); }

Cloud::Ptr scaled(const Cloud& cloud, float factor) {
  Cloud::Ptr out(new Cloud(cloud));
  for (auto& p : *out) {
    p.x *= factor;
    p.y *= factor;
    p.z *= factor;
  }
  return out;
}

void expectSameGrasps(const std::vector<gr::Grasp>& a, const std::vector<gr::Grasp>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].score, b[i].score) << "rank " << i + 1;
    EXPECT_EQ(a[i].position_m, b[i].position_m) << "rank " << i + 1;
    EXPECT_EQ(a[i].opening_width_m, b[i].opening_width_m) << "rank " << i + 1;
  }
}

TEST(HostileCloud, AllNaNGivesNoGraspAndAWarning) {
  Cloud::Ptr cloud(new Cloud(64, 48, pcl::PointXYZ(kNaN, kNaN, kNaN)));
  cloud->is_dense = true;  // lying flag: must not be trusted
  const Outcome out = detect(cloud, gr::defaultParallelHand());
  EXPECT_TRUE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "no usable point");
}

TEST(HostileCloud, InfAndHugeCoordinatesAreIgnored) {
  // Every 101st point becomes garbage: ±Inf, NaN mixed with numbers, or finite
  // values far beyond any sensor (1e7 m up to FLT_MAX). Detection must give
  // exactly what it gives when those points are NaN (no data), for a top-down
  // and for a tilted approach axis.
  const Cloud::Ptr clean = boxScene();
  Cloud::Ptr hostile(new Cloud(*clean)), reference(new Cloud(*clean));
  const float garbage[][3] = {
      {kInf, 0.1f, 0.8f},   {-kInf, -kInf, -kInf},       {0.f, kNaN, 0.8f}, {1e30f, 1e30f, 1e30f},
      {0.f, 0.f, -3.4e38f}, {3.4e38f, 3.4e38f, 3.4e38f}, {1e7f, 0.f, 0.8f}};
  int k = 0;
  for (std::size_t i = 0; i < clean->size(); i += 101, ++k) {
    const float* g = garbage[k % 7];
    (*hostile)[i] = pcl::PointXYZ(g[0], g[1], g[2]);
    (*reference)[i] = pcl::PointXYZ(kNaN, kNaN, kNaN);
  }
  hostile->is_dense = true;  // lying flag
  reference->is_dense = false;
  const gr::HandModel hand = gr::defaultParallelHand();
  for (const Eigen::Vector3d& approach :
       {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.05, -0.04, 1.0)}) {
    const Outcome got = detect(hostile, hand, 0.002, coarseSearch(), approach);
    const Outcome want = detect(reference, hand, 0.002, coarseSearch(), approach);
    ASSERT_TRUE(got.ok) << got.log;
    ASSERT_TRUE(want.ok) << want.log;
    ASSERT_FALSE(got.grasps.empty()) << got.log;
    expectSameGrasps(got.grasps, want.grasps);
    for (const auto& g : got.grasps) {
      const auto check = gr::test::bruteForceCheck(*reference, g, hand);
      EXPECT_EQ(check.finger_points, 0) << "rank " << g.rank;
      EXPECT_GT(check.gap_points, 0) << "rank " << g.rank;
    }
  }
}

TEST(HostileCloud, OnlyGarbageCoordinatesGiveNoGrasp) {
  Cloud::Ptr cloud(new Cloud(8, 8, pcl::PointXYZ(1e30f, -1e30f, 1e30f)));
  (*cloud)[5] = pcl::PointXYZ(kInf, 0, 0);
  const Outcome out = detect(cloud, gr::defaultParallelHand());
  EXPECT_TRUE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "no usable point");
}

TEST(HostileCloud, MillimetreSceneIsRefusedWithTheFix) {
  const Cloud::Ptr metres = boxScene();
  const Cloud::Ptr millimetres = scaled(*metres, 1000.0f);
  const Outcome out = detect(millimetres, gr::defaultParallelHand());
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "looks like millimetres; scale by 0.001");
  EXPECT_CONTAINS(out.log, "[graspability::GraspabilityEstimation::compute]");
  // The advertised fix works: scaled back, the same cloud gives grasps.
  const Outcome fixed = detect(scaled(*millimetres, 0.001f), gr::defaultParallelHand());
  EXPECT_TRUE(fixed.ok);
  EXPECT_FALSE(fixed.grasps.empty());
}

TEST(HostileCloud, MillimetreCropIsRefusedWithTheFix) {
  // A 60 mm patch around the box, in millimetres: "60 m" wide, under the
  // 100 m rule, but 1000 hand radii wide with a height map far too large.
  const gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
  const Cloud::Ptr full = gr::renderScene(scene, 1);
  const Eigen::Vector3d c = scene.boxes.at(0).pose.translation();
  Cloud::Ptr crop(new Cloud);
  for (const auto& p : *full) {
    if (std::isfinite(p.x) && std::abs(p.x - c.x()) < 0.03 && std::abs(p.y - c.y()) < 0.03)
      crop->push_back(pcl::PointXYZ(p.x * 1000, p.y * 1000, p.z * 1000));
  }
  ASSERT_GT(crop->size(), 100u);
  const Outcome out = detect(crop, gr::defaultParallelHand());
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "looks like millimetres; scale by 0.001");
  EXPECT_CONTAINS(out.log, "1000 times the hand's radius");
}

TEST(HostileCloud, EnormousHeightMapIsRefusedBeforeAllocating) {
  // A 2.6 m × 1.9 m scene in metres at the finest allowed resolution (0.2 mm):
  // about 1.2e8 cells, above max_cells = 5e7. Not millimetres: the message
  // says what is too large and how to fix it.
  const Cloud::Ptr wide = scaled(*boxScene(), 6.0f);
  const Outcome out = detect(wide, gr::defaultParallelHand(), 0.0002);
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "more than max_cells");
  EXPECT_CONTAINS(out.log, "coarser resolution");
  EXPECT_NOT_CONTAINS(out.log, "millimetres");
}

TEST(HostileCloud, HandLargerThanTheSceneGivesNoGraspAndAWarning) {
  // Openings of 0.9–1.0 m on a 0.85 m × 0.64 m view: a finger always lands
  // outside the map (unknown = obstacle).
  const gr::HandModel giant = gr::HandModel::parallel(0.05, 0.1, 0.9, 1.0, 0.05);
  gr::SearchParams search = coarseSearch();
  search.width_step_m = 0.05;
  search.angle_step_rad = 30 * kDeg;
  search.max_levels = 3;
  const Outcome out = detect(boxScene(), giant, 0.01, search);
  EXPECT_TRUE(out.ok) << out.log;
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "No collision-free grasp");
}

TEST(HostileCloud, HandTooLargeForTemplatesIsRefused) {
  // 1e300 mm fingers are finite and positive, but no hand reaches beyond
  // 100 m: the hand file is refused when it is read.
  try {
    gr::HandModel::fromYamlString(
        "type: parallel\nfinger_width_mm: 1e300\nfinger_breadth_mm: 20\nopening_min_mm: 20\n"
        "opening_max_mm: 60\ninsertion_depth_mm: 30\n");
    ADD_FAILURE() << "a 1e300 mm finger was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_CONTAINS(std::string(e.what()), "at most 100 m is supported");
  }
  // 50 m fingers load, but no template at 2 mm cells can hold them.
  const gr::HandModel absurd = gr::HandModel::fromYamlString(
      "type: parallel\nfinger_width_mm: 50000\nfinger_breadth_mm: 20\nopening_min_mm: 20\n"
      "opening_max_mm: 60\ninsertion_depth_mm: 30\n");
  const Outcome out = detect(boxScene(), absurd);
  EXPECT_FALSE(out.ok);
  EXPECT_TRUE(out.grasps.empty());
  EXPECT_CONTAINS(out.log, "px on a side");
  EXPECT_CONTAINS(out.log, "coarser resolution or a smaller hand");
}

TEST(HostileCloud, InconsistentWidthAndHeightDoNotMatter) {
  // width × height that disagree with the point count (a pipeline that
  // forgot to update them): the geometry is the same, so are the grasps.
  const Cloud::Ptr clean = boxScene();
  Cloud::Ptr lying(new Cloud(*clean));
  lying->width = 7;
  lying->height = 3;
  const Outcome got = detect(lying, gr::defaultParallelHand());
  const Outcome want = detect(clean, gr::defaultParallelHand());
  ASSERT_TRUE(got.ok) << got.log;
  ASSERT_FALSE(got.grasps.empty());
  expectSameGrasps(got.grasps, want.grasps);
}

TEST(HostileCloud, SinglePointAndEmptyCloud) {
  Cloud::Ptr one(new Cloud);
  one->push_back(pcl::PointXYZ(0.f, 0.f, 0.8f));
  const Outcome single = detect(one, gr::defaultParallelHand());
  EXPECT_TRUE(single.ok) << single.log;
  EXPECT_TRUE(single.grasps.empty());
  EXPECT_CONTAINS(single.log, "No collision-free grasp");

  const Outcome empty = detect(Cloud::Ptr(new Cloud), gr::defaultParallelHand());
  EXPECT_FALSE(empty.ok);
  EXPECT_CONTAINS(empty.log, "empty");
}

TEST(HostileCloud, OutOfRangeIndicesAreRefused) {
  const Cloud::Ptr cloud = boxScene();
  for (const pcl::index_t bad : {static_cast<pcl::index_t>(cloud->size()), pcl::index_t(-1)}) {
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    est.setInputCloud(cloud);
    pcl::IndicesPtr roi(new pcl::Indices{0, 1, bad});
    est.setIndices(roi);
    std::vector<gr::Grasp> grasps(3);
    testing::internal::CaptureStderr();
    EXPECT_FALSE(est.compute(grasps));
    const std::string log = testing::internal::GetCapturedStderr();
    EXPECT_TRUE(grasps.empty());
    EXPECT_CONTAINS(log, "Index " + std::to_string(bad) + " is outside the cloud of " +
                             std::to_string(cloud->size()) + " points");
  }
}

// ---------------------------------------------------------------------------
// Search parameters: the setter refuses what compute() would refuse later.

TEST(HostileParams, SetSearchParamsRefusesWhatTheEvaluatorRefuses) {
  struct Case {
    const char* field;
    void (*set)(gr::SearchParams&);
  };
  const Case cases[] = {
      {"min_contact_ratio", [](gr::SearchParams& p) { p.min_contact_ratio = -0.5; }},
      {"min_contact_ratio", [](gr::SearchParams& p) { p.min_contact_ratio = 1.5; }},
      {"min_contact_area_m2", [](gr::SearchParams& p) { p.min_contact_area_m2 = -1e-6; }},
      {"min_contact_area_m2",
       [](gr::SearchParams& p) { p.min_contact_area_m2 = 25.0; }},  // mm² as m²: a cap of the class
      {"collision_tolerance_cells", [](gr::SearchParams& p) { p.collision_tolerance_cells = -1; }},
      {"stop_score", [](gr::SearchParams& p) { p.stop_score = std::nan(""); }},
      {"threads", [](gr::SearchParams& p) { p.threads = -1; }},
      {"width_step_m", [](gr::SearchParams& p) { p.width_step_m = 0.0; }},
      {"max_levels", [](gr::SearchParams& p) { p.max_levels = 5000; }},  // a cap of the class
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.field);
    gr::SearchParams p = coarseSearch();
    c.set(p);
    gr::GraspabilityEstimation<pcl::PointXYZ> est;
    const std::string msg = messageOf<std::invalid_argument>([&] { est.setSearchParams(p); });
    EXPECT_CONTAINS(msg, "[graspability::GraspabilityEstimation::setSearchParams]");
    EXPECT_CONTAINS(msg, c.field);
    EXPECT_EQ(est.getSearchParams().max_levels, gr::SearchParams().max_levels);  // old value kept
  }
  // The largest accepted ratio and the paper's T > 0 are accepted.
  gr::SearchParams p = coarseSearch();
  p.min_contact_ratio = 1.0;
  p.min_contact_area_m2 = 0.0;
  gr::GraspabilityEstimation<pcl::PointXYZ> est;
  EXPECT_NO_THROW(est.setSearchParams(p));
}

}  // namespace
