#include "detect/detect_settings.h"
#include "detect/detect_options.h"

#include <graspability/scene/scene.h>

namespace graspability {

void configureEstimation(GraspabilityEstimation<pcl::PointXYZ>& est, const DetectSettings& s) {
  using detail::kPi;
  const double resolution_m = s.resolution_mm / 1000.0;
  est.setResolution(resolution_m);
  SearchParams search = est.getSearchParams();
  search.width_step_m = s.width_step_mm / 1000.0;
  search.angle_step_rad = s.angle_step_deg * kPi / 180.0;
  search.level_step_m = s.level_step_mm / 1000.0;
  search.max_levels = s.max_levels;
  search.threads = s.threads;
  search.unknown_is_obstacle = s.unknown != UnknownCells::Free;
  search.min_contact_area_m2 = s.min_contact_mm2 * 1e-6;
  search.min_contact_ratio = s.min_contact_ratio;
  est.setSearchParams(search);
  est.setUnknownCells(s.unknown);
  est.setContainerMode(s.container ? ContainerMode::Auto : ContainerMode::None);
  est.setSensorView(s.sensor_view);
  if (s.sensor_origin_m) {
    est.setSensorOrigin(*s.sensor_origin_m);
  } else {
    est.clearSensorOrigin();
  }
  RankingParams ranking = est.getRankingParams();
  ranking.top_k = s.top;
  ranking.nms_distance_m = s.nms_distance_mm / 1000.0;
  est.setRankingParams(ranking);
  est.setApproachMode(s.approach_mode);
  WorkspaceParams workspace = est.getWorkspaceParams();
  workspace.enabled = s.workspace;
  est.setWorkspaceParams(workspace);
  if (s.approach_mode == ApproachMode::Fixed) est.setApproachAxis(s.approach);
  est.setFillHoles(s.fill_holes);
  EigenEngineOptions eigen_options = s.eigen;
  eigen_options.bank_path = s.bank;
  eigen_options.bank.resolution_m = resolution_m;
  if (s.contribution_ratio > 0) eigen_options.bank.contribution_ratio = s.contribution_ratio;
  if (s.eigen_count > 0) eigen_options.bank.eigen_count = s.eigen_count;
  est.setMethod(s.method, eigen_options);
  RefineParams refine;
  refine.final_width_step_m = s.refine_width_mm / 1000.0;
  refine.final_angle_step_rad = s.refine_angle_deg * kPi / 180.0;
  est.setRefine(s.refine, refine);
  est.setMaxWork(s.max_work);
  est.setMaxMemory(s.max_memory_mb * 1024.0 * 1024.0);
}

namespace {

std::string unknownCellsName(UnknownCells u) {
  switch (u) {
    case UnknownCells::ShadowCeiling:
      return "shadow_ceiling";
    case UnknownCells::Obstacle:
      return "obstacle";
    case UnknownCells::Free:
      return "free";
  }
  return "?";
}

}  // namespace

DetectionRecord describeDetection(const GraspabilityEstimation<pcl::PointXYZ>& est,
                                  const std::string& version) {
  DetectionRecord r;
  r.version = version;
  r.method = toString(est.getMethod());
  r.resolution_m = est.getResolution();
  const SearchParams& s = est.getSearchParams();
  r.width_step_m = s.width_step_m;
  r.angle_step_rad = s.angle_step_rad;
  r.level_step_m = s.level_step_m;
  r.max_levels = s.max_levels;
  r.min_contact_area_m2 = s.min_contact_area_m2;
  r.min_contact_ratio = s.min_contact_ratio;
  r.min_score = s.min_score;
  r.levels_searched = est.getWorkEstimate().levels;
  r.threads = est.getWorkEstimate().threads;
  r.refine = est.getRefine();
  r.refine_width_step_m = est.getRefineParams().final_width_step_m;
  r.refine_angle_step_rad = est.getRefineParams().final_angle_step_rad;
  r.unknown_cells = unknownCellsName(est.getUnknownCells());
  r.sensor_view = est.getSensorView() == SensorView::Orthographic ? "orthographic" : "perspective";
  r.approach_mode = approachModeRecord(est.getApproachMode());
  r.approach_source = est.getApproachChoice().source;
  r.approach_reason = est.getApproachChoice().reason;
  r.approach_axis = est.getUsedApproachAxis();
  r.container_mode = est.getContainerMode() == ContainerMode::Auto ? "auto" : "none";
  r.workspace_mode = est.getWorkspaceParams().enabled ? "auto" : "none";
  r.top_k = est.getRankingParams().top_k;
  const double nms = est.getRankingParams().nms_distance_m;  // <= 0: half the smallest opening
  r.nms_distance_m = nms > 0.0 ? nms : 0.5 * est.getHand().openingMin_m();
  return r;
}

}  // namespace graspability
