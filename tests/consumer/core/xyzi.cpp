// Consumer of the installed core alone (no io component), built with
// PCL_NO_PRECOMPILE: GraspabilityEstimation<pcl::PointXYZI>, a point type the
// library is not precompiled for, compiles header-only here and finds grasps on
// the synthetic box scene. Exits 0 only if it does.
//   graspability_consumer_core [hand.yaml]
#include <graspability/graspability_estimation.h>
#include <graspability/synthetic/synthetic.h>
#include <graspability/version.h>

#include <pcl/common/io.h>
#include <pcl/point_types.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#ifndef PCL_NO_PRECOMPILE
#error "this consumer tests the header-only path: build it with PCL_NO_PRECOMPILE"
#endif

int main(int argc, char** argv) {
  try {
    // The installed version header and the package's version agree.
    if (std::strcmp(GRASPABILITY_VERSION, GRASPABILITY_CONSUMER_PACKAGE_VERSION) != 0) {
      std::fprintf(stderr, "graspability_consumer_core: version.h says %s, the package %s\n",
                   GRASPABILITY_VERSION, GRASPABILITY_CONSUMER_PACKAGE_VERSION);
      return 1;
    }
    const auto xyz = graspability::renderScene(graspability::makeNamedScene("box", 1), 1);
    pcl::PointCloud<pcl::PointXYZI>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZI>);
    pcl::copyPointCloud(*xyz, *cloud);  // keeps the organized layout
    const std::string hand_file =
        argc > 1 ? std::string(argv[1])
                 : std::string(GRASPABILITY_CONSUMER_HANDS_DIR) + "/parallel.yaml";

    graspability::GraspabilityEstimation<pcl::PointXYZI> estimation;
    estimation.setInputCloud(cloud);
    estimation.setHand(graspability::HandModel::fromFile(hand_file));
    estimation.setResolution(0.002);
    std::vector<graspability::Grasp> grasps;
    if (!estimation.compute(grasps) || grasps.empty()) {
      std::fprintf(stderr,
                   "graspability_consumer_core: no grasp on the synthetic box scene (PointXYZI)\n");
      return 1;
    }
    std::printf(
        "graspability_consumer_core: graspability %s (core only, PCL_NO_PRECOMPILE): %zu "
        "grasps with PointXYZI on the synthetic box scene, best score %.3f\n",
        GRASPABILITY_VERSION, grasps.size(), grasps.front().score);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspability_consumer_core: error: %s\n", e.what());
    return 1;
  }
}
