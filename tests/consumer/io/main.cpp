// Consumer of the installed graspability package with its io component:
//  1. GraspabilityEstimation<pcl::PointXYZ> (precompiled in the library) on a
//     cloud: at least one grasp;
//  2. a PCL pipeline: pcl::PassThrough on x keeps a slab around the best grasp
//     of 1., its indices go to setIndices(); at least one grasp, and every
//     grasp centre inside the slab (within one height-map cell).
// Exits 0 only if both hold.
//   graspability_consumer [cloud.pcd] [hand.yaml]
// Without a cloud it renders the synthetic "box" scene; without a hand it uses
// the installed hands/parallel.yaml.
#include <graspability/graspability.h>
#include <graspability/io/io.h>
#include <graspability/synthetic/synthetic.h>

#include <pcl/filters/passthrough.h>
#include <pcl/point_types.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

namespace {

constexpr double kResolution_m = 0.002;
constexpr double kSlabHalfWidth_m = 0.04;  ///< PassThrough keeps x within ±this of the best grasp

bool detect(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, const pcl::IndicesPtr& indices,
            const std::string& hand_file, std::vector<graspability::Grasp>& grasps) {
  graspability::GraspabilityEstimation<pcl::PointXYZ> estimation;
  estimation.setInputCloud(cloud);
  if (indices) estimation.setIndices(indices);
  estimation.setHand(graspability::HandModel::fromFile(hand_file));
  estimation.setResolution(kResolution_m);
  return estimation.compute(grasps);
}

}  // namespace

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
        argc > 2 ? std::string(argv[2])
                 : std::string(GRASPABILITY_CONSUMER_HANDS_DIR) + "/parallel.yaml";

    // 1. The whole cloud.
    std::vector<graspability::Grasp> grasps;
    if (!detect(cloud, nullptr, hand_file, grasps)) {
      std::fprintf(stderr, "graspability_consumer: compute() failed on %s\n", source.c_str());
      return 1;
    }
    if (grasps.empty()) {
      std::fprintf(stderr, "graspability_consumer: no grasp on %s\n", source.c_str());
      return 1;
    }
    const graspability::Grasp& g = grasps.front();
    std::printf(
        "graspability_consumer: %zu grasps on %s (%zu points, hand %s); best score %.3f at "
        "(%.4f, %.4f, %.4f) m, opening %.1f mm\n",
        grasps.size(), source.c_str(), cloud->size(), hand_file.c_str(), g.score, g.position_m.x(),
        g.position_m.y(), g.position_m.z(), g.opening_width_m * 1000.0);

    // 2. PassThrough -> setIndices: only the slab is searched.
    const double x_min = g.position_m.x() - kSlabHalfWidth_m,
                 x_max = g.position_m.x() + kSlabHalfWidth_m;
    pcl::PassThrough<pcl::PointXYZ> pass;
    pass.setInputCloud(cloud);
    pass.setFilterFieldName("x");
    pass.setFilterLimits(static_cast<float>(x_min), static_cast<float>(x_max));
    pcl::IndicesPtr slab(new pcl::Indices);
    pass.filter(*slab);
    std::vector<graspability::Grasp> in_slab;
    if (slab->empty() || !detect(cloud, slab, hand_file, in_slab) || in_slab.empty()) {
      std::fprintf(stderr,
                   "graspability_consumer: no grasp in the PassThrough slab x in [%.4f, %.4f] m "
                   "(%zu points) of %s\n",
                   x_min, x_max, slab->size(), source.c_str());
      return 1;
    }
    for (const graspability::Grasp& s : in_slab) {
      const double x = s.position_m.x();
      if (x < x_min - kResolution_m || x > x_max + kResolution_m) {
        std::fprintf(stderr,
                     "graspability_consumer: a grasp at x = %.4f m lies outside the "
                     "PassThrough slab [%.4f, %.4f] m passed to setIndices()\n",
                     x, x_min, x_max);
        return 1;
      }
    }
    std::printf(
        "graspability_consumer: PassThrough x in [%.4f, %.4f] m (%zu of %zu points) -> "
        "setIndices: %zu grasps, all inside the slab\n",
        x_min, x_max, slab->size(), cloud->size(), in_slab.size());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "graspability_consumer: error: %s\n", e.what());
    return 1;
  }
}
