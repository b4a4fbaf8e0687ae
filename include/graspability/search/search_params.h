#pragma once
/// @file search/search_params.h
/// @brief The parameters of the grid search (SearchParams) and of the
///        coarse-to-fine refinement (RefineParams). Lengths in metres, angles
///        in radians. Their ranges are in limits.h.

namespace graspability {

/// Parameters of the search. Lengths in metres, angles in radians.
struct SearchParams {
  /// Step of the opening widths, from openingMin to openingMax inclusive. The
  /// default 10 mm (and 10° below) is the coarse pass of the default
  /// coarse-to-fine run (PipelineParams::refine), which refines the best peaks
  /// to 1 mm / 1°; the paper's exhaustive grid is 5 mm / 5° without refinement
  /// (about 2× the end-to-end time on the PhoXi bins, grasps on the same parts:
  /// docs/benchmarks.md).
  double width_step_m = 0.010;
  double angle_step_rad =
      0.174532925199;           ///< step of the angles over [0, symmetry period) (default 10°)
  double level_step_m = 0.005;  ///< Δh between levels, from the top of the pile down
  int max_levels =
      100;  ///< at most this many levels are searched (from the top of the pile to the support)
  /// Contact test (see contactBarCells()): the material above the level inside
  /// the gap between the fingers, T (its top-view area), must be at least this
  /// many square metres, and never less than half a cell. 0 is the paper's
  /// plain `T > 0` (any contact). The default, 50 mm² (a 2.5 mm wire seen over
  /// 20 mm of the finger breadth), is measured on real bins: wires, rods and
  /// rims pass; the stray cells a noisy background capture leaves on bin
  /// walls (with a part beside the wall: a grasp across the wall) do not, as
  /// they do at 20 mm². Corners are not rejected by the bar: the Gaussian of G
  /// puts a box's best grasp at the centre of its feasible region.
  double min_contact_area_m2 = 50e-6;
  /// Optional second bar: T >= min_contact_ratio × (area of the state's own gap),
  /// i.e. the object fills at least this fraction of the gap. 0 = off (default);
  /// 0.5 keeps bulky parts only (it rejects wires and rims).
  double min_contact_ratio = 0.0;
  /// Collision test: C <= collision_tolerance_cells (in cells of area; 0.5 = half a cell touched).
  double collision_tolerance_cells = 0.5;
  /// σ of the Gaussian g of eq. 3, metres. <= 0: automatic = half the finger breadth
  /// plus a quarter of the largest opening (docs/method.md). A wide σ makes the best
  /// grasp land at the centre of its feasible region rather than anywhere on a
  /// plateau of B; the kernel is truncated at 3σ and outside the map counts as 0.
  double smoothing_sigma_m = 0.0;
  /// Unknown cells (and outside the map) collide. Where the map carries a
  /// shadow ceiling (HeightMap::unknown_ceiling_m), unknown cells use it
  /// instead and this applies only outside the map.
  bool unknown_is_obstacle = true;
  /// The fingertips stop this far above the support surface (HeightMap::support_m,
  /// or the lowest known height), metres: near the floor they go less than w
  /// deep, down to HandModel::minGripDepth_m(). >= 0.
  double floor_clearance_m = 0.003;
  double min_score = 0.05;  ///< candidates need G >= min_score
  /// Strongest local maxima kept per (state, level), among cells that may hold
  /// a grasp centre (isGraspTarget(): peaks on a container's rim or outside the
  /// object mask do not count).
  int max_peaks_per_map = 8;
  /// Stop at the first level (from the top) that yields a candidate with G >= this; <= 0: search
  /// all levels.
  double stop_score = 0.0;
  int threads = 0;  ///< worker threads; 0 = all hardware threads
};

/// Parameters of refineCandidates(). Lengths in metres, angles in radians.
struct RefineParams {
  /// Candidates refined: the strongest this many after non-maximum suppression
  /// (centre distance < half the smallest opening = same grasp). 0 (the
  /// default) = auto: max(6, 2 × RankingParams::top_k) in runPipeline()
  /// (refineParamsFor()), 6 when refineCandidates() is called directly.
  int max_candidates = 0;
  /// First local-search steps in d and θ (usually half the coarse grid's steps), > 0.
  double initial_width_step_m = 0.005;
  double initial_angle_step_rad = 0.0872664626;  ///< 5°
  /// Final precision in d and θ: the steps are halved down to these (> 0), and at
  /// this step the result is a local maximum over the 8 (d, θ) neighbours.
  double final_width_step_m = 0.001;
  double final_angle_step_rad = 0.0174532925;  ///< 1°
  /// For each (d, θ) the best centre is searched over the cell centres within
  /// this many cells of the current centre (>= 0)...
  int position_radius_cells = 2;
  /// ...and then at sub-cell offsets, halving from half a cell down to this (in cells, (0, 0.5]).
  double subcell_step_cells = 0.125;
  /// Safety bound on hill-climbing moves per step size (>= 1).
  int max_moves_per_step = 64;
  int threads = 0;  ///< worker threads over candidates; 0 = all hardware threads
  /// Exact polish: after the search on the engine's model, each refined
  /// candidate is searched again on exact responses (the exact engine's
  /// templates of any state): its centre (same radius and sub-cell steps), then
  /// (d, θ) hill climbing at the final steps, at most 8 moves. So the final
  /// score is the exact engine's G, the result a local maximum of exact G at
  /// the final steps (unless the 8 moves run out), and the ranking plain
  /// FGE's, not the eigen approximation's (which at a moderate rank reorders
  /// near-equal grasps of different objects). Candidates whose exact G is 0 or
  /// below SearchParams::min_score are dropped. Costs 1 + 9 × (moves + 1)
  /// exact windowed responses per candidate. Ignored when the engine is
  /// already exact.
  bool rescore_exact = true;
};

}  // namespace graspability
