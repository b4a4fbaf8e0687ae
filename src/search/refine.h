#pragma once
/// @file search/refine.h
/// @brief Coarse-to-fine search (docs/method.md, "Coarse-to-fine"): the
///        candidates of a coarse state grid (evaluateGraspability() with the
///        exact engine by default, or an eigen engine) are refined
///        in the continuous parameters (x, y, d, θ) by local search on the
///        engine's model — for eigen-fit, the continuous eigenfunctions γ_i —
///        so that a fine-precision answer costs a fraction of a fine grid pass.
///
/// The score maximised is exactly the evaluator's G (eq. 3): B = [T >= bar] ∧
/// [C <= tolerance] on the cells around the hand centre, weighted by the same
/// truncated, normalised Gaussian as evaluateGraspability(). At a cell centre
/// the refined G equals the evaluator's G of that state; between cell centres
/// the Gaussian is evaluated at the sub-cell offset (the B cells stay whole).

#include "search/evaluator.h"
#include <graspability/search/search_params.h>
#include <graspability/hand/hand_model.h>
#include <graspability/scene/height_map.h>

#include <vector>

namespace graspability {

/// @brief Refines coarse candidates in (x, y, d, θ).
///
/// `coarse` are candidates sorted by score (evaluateGraspability()'s output,
/// from the same map, hand, engine type and `params`). The strongest
/// `refine.max_candidates` distinct ones (greedy suppression of candidates
/// closer than half the smallest opening) are refined; every refined candidate
/// has state_index −1 and its level unchanged. Without `rescore_exact` (or with
/// an exact engine) its score is >= its coarse score and it is a local maximum
/// of G over the final (d, θ) steps; with it, the score is the exact engine's
/// G after the exact polish, a local maximum of it unless the polish's move
/// cap is reached. The returned list
/// holds the refined candidates (sorted by score, descending, deterministic
/// ties) followed by all the coarse ones (sorted likewise), so a later 3D check
/// can fall back to coarse candidates. The result does not depend on the
/// thread count.
///
/// The engine's current level batch is replaced: setLevels() is called for the
/// levels of the refined candidates, in batches of the engine's
/// levelBatchSizeFor() the map's padded cells (the candidates of one batch
/// are refined in parallel), and
/// the engine holds no levels afterwards.
/// @throws std::invalid_argument for bad refine parameters (the message names
///         the field), bad search parameters, or a map whose resolution does not
///         match the engine's.
std::vector<Candidate> refineCandidates(const HeightMap& map, const HandModel& hand,
                                        const std::vector<Candidate>& coarse,
                                        ResponseEngine& engine, const SearchParams& params,
                                        const RefineParams& refine);

/// G of one state at one centre, on level `level_in_batch` of the engine's
/// current batch (cell coordinates, cell centre = integer + 0.5). The same
/// score refineCandidates() maximises, in double; at a cell centre it is the
/// sum evaluateGraspability() rounds to float for a grid candidate (the same
/// additions in the same order, for the same B). Thread-safe (const engine).
/// @throws std::invalid_argument for a non-finite centre or state.
double graspabilityAt(const HeightMap& map, const HandModel& hand, const ResponseEngine& engine,
                      const SearchParams& params, int level_in_batch, const HandState& state,
                      double col, double row);

}  // namespace graspability
