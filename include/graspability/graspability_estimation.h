#pragma once
/// @file graspability_estimation.h
/// @brief The PCL-facing class: organized (or unorganized) cloud in, ranked
///        collision-checked 3D grasps out.

#include <graspability/detail/precompile.h>
#if !GRASPABILITY_DETAIL_HEADER_ONLY
#include <graspability/detail/point_types.h>  // the static_assert's list and the extern templates
#endif
#include <graspability/estimation_core.h>

#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <vector>

namespace graspability {

/// @brief Grasp detection on point clouds (FGE with eigen templates).
/// @code
/// graspability::GraspabilityEstimation<pcl::PointXYZ> est;
/// est.setInputCloud(cloud);            // organized, NaN allowed
/// est.setHand(graspability::HandModel::fromFile("hands/parallel.yaml"));
/// std::vector<graspability::Grasp> grasps;
/// est.compute(grasps);                 // empty + PCL_ERROR on bad data
/// @endcode
/// setIndices() restricts the search to a region of interest: only those
/// points are projected (the others are unknown, i.e. obstacles by default),
/// but every input point is used for the final 3D collision check. The
/// settings and results (setResolution(), setSearchParams(), getDiagnosis(),
/// ...) are EstimationCore's; this class adds the cloud inputs and compute().
template <typename PointT>
class GraspabilityEstimation : public pcl::PCLBase<PointT>, public EstimationCore {
#if !GRASPABILITY_DETAIL_HEADER_ONLY
  static_assert(detail::kPrecompiledPoint<PointT>,
                "graspability::GraspabilityEstimation<PointT>: the library is precompiled "
                "for " GRASPABILITY_PRECOMPILED_POINT_TYPE_NAMES
                " only. For another point type, define "
                "PCL_NO_PRECOMPILE or GRASPABILITY_NO_PRECOMPILE before including graspability "
                "headers (CMake: target_compile_definitions(<target> PRIVATE PCL_NO_PRECOMPILE)); "
                "the templates are then compiled in your code.");
#endif

 public:
  using Ptr = pcl::shared_ptr<GraspabilityEstimation<PointT>>;
  using ConstPtr = pcl::shared_ptr<const GraspabilityEstimation<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using PointCloudConstPtr = typename PointCloud::ConstPtr;
  using pcl::PCLBase<PointT>::input_;
  using pcl::PCLBase<PointT>::indices_;
  using pcl::PCLBase<PointT>::use_indices_;

  GraspabilityEstimation() = default;
  ~GraspabilityEstimation() override = default;

  /// Empty-bin capture from the same camera: cells at or below it (plus
  /// `tolerance_m`, metres, in [0, 0.1]) are obstacles, never contact.
  /// nullptr clears it. @throws std::invalid_argument for a bad tolerance.
  void setBackgroundCloud(PointCloudConstPtr background, double tolerance_m = 0.005);

  /// Object mask: indices of the input points that lie on graspable objects
  /// (e.g. the non-zero pixels of a segmentation mask of an organized cloud).
  /// Grasp centres must lie on it; every other point is still an obstacle.
  /// nullptr clears it.
  void setGraspMask(pcl::IndicesConstPtr object_indices) {
    grasp_mask_ = std::move(object_indices);
  }

  /// Runs the scene stage and the pipeline. Returns false, prints PCL_ERROR
  /// and leaves `grasps` empty on bad input; returns true with possibly no
  /// grasp (PCL_WARN) otherwise. Grasps are in the input cloud's frame (the
  /// base frame with setSensorPose()), metres and radians, ranked best first.
  bool compute(std::vector<Grasp>& grasps);

 private:
  /// compute()'s input checks (cloud, indices); PCL_ERROR and false on bad input.
  bool checkInput(const pcl::Indices*& roi);
  /// compute() after the input checks; throws what the stages throw.
  bool computeChecked(const pcl::Indices* roi, std::vector<Grasp>& grasps);

  PointCloudConstPtr background_;
  pcl::IndicesConstPtr grasp_mask_;
};

}  // namespace graspability

#if GRASPABILITY_DETAIL_HEADER_ONLY  // PCL_NO_PRECOMPILE or GRASPABILITY_NO_PRECOMPILE
#include <graspability/impl/graspability_estimation.hpp>
#else
// Precompiled in the library (src/graspability_estimation.cpp) for the point
// types of detail/point_types.h; the static_assert above names the fix for others.
namespace graspability {
#define GRASPABILITY_DECLARE_GraspabilityEstimation(T) \
  extern template class GraspabilityEstimation<T>;
GRASPABILITY_PRECOMPILED_POINT_TYPES(GRASPABILITY_DECLARE_GraspabilityEstimation)
#undef GRASPABILITY_DECLARE_GraspabilityEstimation
}  // namespace graspability
#endif
