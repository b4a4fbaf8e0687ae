#pragma once
/// @file eval/eval.h
/// @brief Measuring grasps against ground truth (`graspability eval`): the
///        manifest of labelled captures, their ground-truth object masks, the
///        hit counting (is a grasp's fingertip midpoint on an object?) and the
///        summaries and reports per capture, per family and overall. Lives in
///        graspability::io. The ground truth is never an input of detection.

#include <graspability/io/io.h>
#include <graspability/ranking/grasp.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/core/mat.hpp>

#include <Eigen/Core>

#include <string>
#include <utility>
#include <vector>

namespace graspability::eval {

/// Extra `detect` settings: flag names without the dashes ("method",
/// "resolution-mm", ...) and their values as text, in the order given.
using DetectFlags = std::vector<std::pair<std::string, std::string>>;

/// Where a capture's ground truth comes from.
enum class TruthKind {
  Mask,        ///< an 8-bit image aligned with the capture, non-zero = object (gqcnn segmask)
  LabelField,  ///< a per-point label field of the input PCD, labels >= min_label are objects
  EmptyScene,  ///< an empty capture of the same camera: object = depth differs by more than a bar
};

/// The `truth:` block of a manifest entry.
struct TruthSpec {
  TruthKind kind = TruthKind::Mask;
  std::string path;                   ///< Mask / EmptyScene: the file (resolved)
  std::string label_field = "label";  ///< LabelField: the PCD field
  double min_label = 20;              ///< LabelField: the smallest object label
  double min_difference_mm = 8.0;     ///< EmptyScene: the depth difference of an object pixel
};

/// One labelled capture of a manifest.
struct ManifestEntry {
  std::string name;    ///< unique within the manifest
  std::string family;  ///< group of the summaries (sensor and scene kind)
  std::string input;   ///< the capture (resolved against the manifest's folder)
  /// Depth-image intrinsics: a resolved file path or inline "fx,fy,cx,cy"; empty: none.
  std::string intrinsics;
  double depth_scale_m_per_unit = 0.0;  ///< metres per unit of integer depth; 0: format default
  DetectFlags detect;                   ///< extra detect settings of this capture
  TruthSpec truth;
};

/// A manifest: YAML `{data_root: DIR, detect: {FLAG: VALUE, ...}, captures:
/// [ENTRY, ...]}` (docs/eval.md). The entries' paths are relative to
/// data_root, itself relative to the manifest's folder (default: that folder).
struct Manifest {
  std::string path;    ///< the manifest file as given
  DetectFlags detect;  ///< detect settings of every capture (before the entry's own)
  std::vector<ManifestEntry> entries;
};

/// Reads and checks a manifest: YAML syntax, the keys of each entry (name,
/// family, input, truth required; unknown keys refused), unique names, the
/// truth kind, and that every file it names exists. A non-empty `data_root`
/// replaces the manifest's data_root (relative to the working directory).
/// @throws std::runtime_error naming the manifest file, the entry (its name or
///         its position) and the problem.
Manifest loadManifest(const std::string& path, const std::string& data_root = "");

/// The loader options of an entry (intrinsics, depth scale) for loadCloud().
/// @throws std::runtime_error naming the entry for bad intrinsics.
InputOptions entryInputOptions(const ManifestEntry& entry);

/// The entry's pixel mapping: its intrinsics (a pinhole of the capture's size)
/// when given, else the one fitted from the organized `cloud`
/// (fitImageProjection()); model None when neither exists.
ImageProjection entryProjection(const ManifestEntry& entry,
                                const pcl::PointCloud<pcl::PointXYZ>& cloud);

/// The ground-truth object mask of an entry: CV_8UC1 of the organized
/// `cloud`'s width × height, 255 = object, 0 = anything else.
///  - Mask: the image (loadObjectMask(): same size as the cloud);
///  - LabelField: the input PCD's field (loadPcdField()), label >= min_label;
///  - EmptyScene: both depth images valid (loadDepthImage(), the entry's depth
///    scale) and |depth − empty depth| > min_difference_mm.
/// @throws std::runtime_error naming the entry and the file.
cv::Mat loadTruthMask(const ManifestEntry& entry, const pcl::PointCloud<pcl::PointXYZ>& cloud);

/// Where one grasp lands.
struct GraspHit {
  int rank = 0;
  bool projected = false;       ///< in front of the camera and inside the image
  Eigen::Vector2d pixel{0, 0};  ///< (u, v) of the fingertip midpoint, pixels (when projected)
  bool on_part = false;         ///< the nearest pixel is an object pixel of the truth mask
  int finger_points = 0;        ///< input points in the finger volumes (GraspVerifier)
  int gap_points = 0;           ///< input points between the fingers (GraspVerifier)
  bool collides() const { return finger_points > 0; }
  bool emptyGap() const { return gap_points == 0; }  ///< closes on no input point
};

/// Whether the point `p_m` (the projection's frame, metres) projects onto an
/// object pixel of `truth` (CV_8UC1, non-zero = object, the projection's
/// image size): rounds (u, v) to the nearest pixel centre. A point behind the
/// camera, outside the image or without a projection model is a miss
/// (`hit->projected` false). `hit` (optional) receives pixel, projected, on_part.
bool onTruth(const ImageProjection& projection, const cv::Mat& truth, const Eigen::Vector3d& p_m,
             GraspHit* hit = nullptr);

/// The hits of `grasps` (camera frame, in rank order) on `truth`, with their
/// finger points left 0 (the caller fills them from a GraspVerifier).
std::vector<GraspHit> countHits(const std::vector<Grasp>& grasps, const ImageProjection& projection,
                                const cv::Mat& truth);

/// What one capture gave.
struct CaptureResult {
  std::string name, family, input;
  std::vector<GraspHit> grasps;  ///< in rank order
  long long truth_pixels = 0;    ///< object pixels of the truth mask
  double detect_s = 0;           ///< GraspabilityEstimation::compute()
  double total_s = 0;            ///< loading, truth, detection, checks
  int threads = 0;               ///< worker threads the search ran
  std::string error;             ///< non-empty: the capture failed (message)
  /// Grasps among the first `k` that are on a part.
  int hitsAt(int k) const;
  /// The grasps precision@k is taken over: the first k returned, and at least
  /// one (a capture without a grasp counts as one miss).
  int slotsAt(int k) const;
  /// hitsAt(k) / slotsAt(k): the fraction of the first k grasps that are on a
  /// part (no grasp: 0).
  double precisionAt(int k) const {
    return k > 0 ? static_cast<double>(hitsAt(k)) / slotsAt(k) : 0.0;
  }
  int collisions() const;  ///< returned grasps with a point in a finger volume
  int emptyGaps() const;   ///< returned grasps with no input point between the fingers
};

/// Totals of a group of captures (a family or all).
struct Summary {
  std::string group;  ///< family name, or "all"
  int captures = 0;
  int failed = 0;  ///< captures with an error (they count as no grasp)
  int hits1 = 0;   ///< sum of hitsAt(1)
  int hits5 = 0;   ///< sum of hitsAt(5)
  int slots5 = 0;  ///< sum of slotsAt(5)
  int grasps = 0;  ///< returned grasps, all checked
  int colliding = 0;
  int empty_gap = 0;    ///< grasps with no input point between the fingers
  double detect_s = 0;  ///< sum of the detection times
  double total_s = 0;   ///< sum of the capture times
  double precision1() const { return captures > 0 ? static_cast<double>(hits1) / captures : 0.0; }
  double precision5() const { return slots5 > 0 ? static_cast<double>(hits5) / slots5 : 0.0; }
};

/// One summary per family (in order of first appearance), then "all".
std::vector<Summary> summarize(const std::vector<CaptureResult>& results);

/// The stdout table: a row per capture, then a row per family and "all".
std::string formatTable(const std::vector<CaptureResult>& results,
                        const std::vector<Summary>& summaries);

/// CSV: header, a row per capture (level "capture"), per family ("family") and
/// overall ("all"); times in seconds, precisions as fractions.
std::string formatCsv(const std::vector<CaptureResult>& results,
                      const std::vector<Summary>& summaries);

/// JSON: {"manifest", "detect", "captures": [{name, family, input, precision_at_1,
/// precision_at_5, grasps: [{rank, pixel, on_part, finger_points}], ...}],
/// "families": [...], "all": {...}}.
std::string formatJson(const std::string& manifest_path, const DetectFlags& detect,
                       const std::vector<CaptureResult>& results,
                       const std::vector<Summary>& summaries);

/// A grid of `tiles` (BGR 8-bit, any sizes; an empty one becomes a grey
/// "no image" tile), each scaled to `tile_width_px` wide and captioned with
/// its text below; `columns` tiles a row.
/// @throws std::invalid_argument when `captions` and `tiles` differ in length,
///         or for a width outside [32, 4096] or columns < 1.
cv::Mat composeMontage(const std::vector<cv::Mat>& tiles, const std::vector<std::string>& captions,
                       int tile_width_px = 320, int columns = 4);

}  // namespace graspability::eval
