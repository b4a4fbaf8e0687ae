// Consumer of the installed graspability package: runs
// GraspabilityEstimation<pcl::PointXYZ> on a cloud and exits 0 only if it
// returns at least one grasp.
//   graspability_consumer [cloud.pcd] [hand.yaml]
// Without a cloud it renders the synthetic "box" scene; without a hand it uses
// the installed hands/parallel.yaml.
#include <graspability/graspability.h>
#include <graspability/io/io.h>
#include <graspability/synthetic/synthetic.h>

#include <pcl/point_types.h>

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  try {
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
    std::string source;
    if (argc > 1) {
      source = argv[1];
      cloud = graspability::loadPcd(source);
    } else {
      source = "synthetic box scene";
      cloud = graspability::renderScene(graspability::makeNamedScene("box", 1), 1);
    }
    const std::string hand_file =
        argc > 2 ? std::string(argv[2]) : std::string(GRASPABILITY_CONSUMER_HANDS_DIR) + "/parallel.yaml";

    graspability::GraspabilityEstimation<pcl::PointXYZ> estimation;
    estimation.setInputCloud(cloud);
    estimation.setHand(graspability::HandModel::fromFile(hand_file));
    estimation.setResolution(0.002);
    std::vector<graspability::Grasp> grasps;
    if (!estimation.compute(grasps)) {
      std::fprintf(stderr, "graspability_consumer: compute() failed on %s\n", source.c_str());
      return 1;
    }
    if (grasps.empty()) {
      std::fprintf(stderr, "graspability_consumer: no grasp on %s\n", source.c_str());
      return 1;
    }
    const graspability::Grasp& g = grasps.front();
    std::printf("graspability_consumer: %zu grasps on %s (%zu points, hand %s); best score %.3f at "
                "(%.4f, %.4f, %.4f) m, opening %.1f mm\n",
                grasps.size(), source.c_str(), cloud->size(), hand_file.c_str(), g.score,
                g.position_m.x(), g.position_m.y(), g.position_m.z(), g.opening_width_m * 1000.0);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspability_consumer: error: %s\n", e.what());
    return 1;
  }
}
