// Must NOT compile (tests/consumer/core/CMakeLists.txt checks it with
// try_compile): pcl::PointXYZI is not among the library's instantiations and
// neither PCL_NO_PRECOMPILE nor GRASPABILITY_NO_PRECOMPILE is defined, so
// graspability's static_assert stops the build with the fix (instead of a link
// error).
#include <graspability/graspability_estimation.h>

#include <pcl/point_types.h>

int main() {
  graspability::GraspabilityEstimation<pcl::PointXYZI> estimation;
  return estimation.getResolution() > 0 ? 0 : 1;
}
