#pragma once
/// @file impl/graspability_estimation.hpp
/// @brief Template definitions of GraspabilityEstimation<PointT>: the input
///        checks and the extraction of the usable points; everything after
///        them is EstimationCore's (compiled in the library).

#include <graspability/detail/points.h>
#include <graspability/graspability_estimation.h>
#include <graspability/scene/scene.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>

#include <exception>
#include <string>
#include <type_traits>

namespace graspability {

template <typename PointT>
void GraspabilityEstimation<PointT>::setBackgroundCloud(PointCloudConstPtr background,
                                                        double tolerance_m) {
  setBackgroundTolerance(tolerance_m);
  background_ = std::move(background);
}

template <typename PointT>
bool GraspabilityEstimation<PointT>::checkInput(const pcl::Indices*& roi) {
  if (!input_) {
    fail("No input cloud given (call setInputCloud first).");
    return false;
  }
  if (input_->empty()) {
    fail("The input cloud is empty.");
    return false;
  }
  if (!pcl::PCLBase<PointT>::initCompute()) {
    fail("Bad input: invalid indices.");
    return false;
  }
  roi = use_indices_ ? indices_.get() : nullptr;
  if (roi) {
    const std::ptrdiff_t bad = detail::firstIndexOutOfRange(*roi, input_->size());
    if (bad >= 0) {
      fail("Index " + std::to_string((*roi)[bad]) + " is outside the cloud of " +
           std::to_string(input_->size()) + " points.");
      pcl::PCLBase<PointT>::deinitCompute();
      return false;
    }
  }
  return true;
}

template <typename PointT>
bool GraspabilityEstimation<PointT>::computeChecked(const pcl::Indices* roi,
                                                    std::vector<Grasp>& grasps) {
  SceneInput scene;
  scene.points = detail::usablePoints(*input_, roi, "GraspabilityEstimation::compute");
  const PointsCheck check = checkPoints(scene.points, roi != nullptr);
  if (check != PointsCheck::Ok) return check == PointsCheck::Empty;
  if (background_)
    scene.background = detail::usablePoints(*background_, nullptr, "projectIntoFrame");
  if (grasp_mask_)
    scene.object_points = detail::usablePoints(*input_, grasp_mask_.get(), "projectIntoFrame");
  scene.sensor_origin_m = sensorOriginFor(input_->sensor_origin_);
  scene.view_edge_points = detail::viewEdgePoints(*input_, getWorkspaceParams().view_edge_fraction);
  // Every input point is an obstacle for the 3D check, also outside the region of interest.
  pcl::PointCloud<pcl::PointXYZ>::ConstPtr all_points;
  if (getVerifyCollisions()) {
    if constexpr (std::is_same_v<PointT, pcl::PointXYZ>) {
      all_points = input_;  // no copy needed
    } else {
      auto xyz = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
      pcl::copyPointCloud(*input_, *xyz);
      all_points = xyz;
    }
  }
  return detect(scene, all_points, grasps);
}

template <typename PointT>
bool GraspabilityEstimation<PointT>::compute(std::vector<Grasp>& grasps) {
  grasps.clear();
  resetResults();
  const pcl::Indices* roi = nullptr;
  if (!checkInput(roi)) return false;
  bool ok = true;
  try {
    ok = computeChecked(roi, grasps);
  } catch (const std::exception& e) {
    fail(e.what());
    ok = false;
  }
  if (!ok) grasps.clear();
  pcl::PCLBase<PointT>::deinitCompute();
  return ok;
}

}  // namespace graspability

#define GRASPABILITY_INSTANTIATE_GraspabilityEstimation(T) \
  template class graspability::GraspabilityEstimation<T>;
