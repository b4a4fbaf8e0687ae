#pragma once
/// @file io.h
/// @brief Inputs (PCD clouds, depth images with intrinsics, bin-picking height
///        map images) and outputs (JSON, overlay PNG). Lives in
///        graspability::io (links pcl_io and OpenCV imgcodecs).

#include <graspability/grasp.h>
#include <graspability/hand_model.h>
#include <graspability/height_map.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <opencv2/core/mat.hpp>

#include <optional>
#include <string>
#include <vector>

namespace graspability {

/// Pinhole intrinsics, pixels.
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// Parses "fx,fy,cx,cy" or reads a file: gqcnn `.intr` JSON (`_fx _fy _cx _cy`)
/// or a 3×3 text matrix. @throws std::runtime_error naming the text/file.
Intrinsics parseIntrinsics(const std::string& text_or_path);

/// Loads a PCD file as PointXYZ (keeps width/height).
/// @throws std::runtime_error naming the file for a missing, empty, truncated
///         or inconsistent file (WIDTH×HEIGHT ≠ POINTS, no x/y/z fields).
pcl::PointCloud<pcl::PointXYZ>::Ptr loadPcd(const std::string& path);

/// Reads a depth image as CV_32F metres, 0/NaN = no data: 16-bit PNG/TIFF
/// (value × `depth_scale_m_per_unit`, default 0.001 = mm), float TIFF (metres,
/// scale ignored unless given), NumPy `.npy` float32/float64 (H×W or H×W×1, metres).
/// `depth_scale_m_per_unit` <= 0 means the default of the format.
/// @throws std::runtime_error naming the file and the problem.
cv::Mat loadDepthImage(const std::string& path, double depth_scale_m_per_unit = 0.0);

/// Back-projects a depth image (metres) into an organized cloud; no-data → NaN.
/// @throws std::invalid_argument for bad intrinsics.
pcl::PointCloud<pcl::PointXYZ>::Ptr depthToCloud(const cv::Mat& depth_m, const Intrinsics& intrinsics);

/// Bin-picking height-map image: 8/16-bit, brighter = higher, height_mm = value ×
/// `height_step_mm`, `pixel_mm` mm per pixel. Returned as an organized cloud
/// seen from above (approach +z): x = col·P, y = row·P, z = (max − height); value 0 = no data
/// when `zero_is_unknown`.
/// @throws std::runtime_error naming the file; std::invalid_argument for bad P/H.
pcl::PointCloud<pcl::PointXYZ>::Ptr loadHeightMapImage(const std::string& path, double pixel_mm,
                                                       double height_step_mm,
                                                       bool zero_is_unknown = false);

/// Options of loadCloud().
struct InputOptions {
  std::optional<Intrinsics> intrinsics;  ///< required for depth images
  double depth_scale_m_per_unit = 0.0;   ///< 0: format default
  bool heightmap = false;                ///< treat the image as a height-map image
  double pixel_mm = 0.0;                 ///< for heightmap
  double height_step_mm = 0.0;           ///< for heightmap
};

/// Loads any supported input by extension: .pcd; .png/.tif/.tiff/.npy depth
/// images (need intrinsics) or height-map images (opts.heightmap).
/// @throws std::runtime_error with a message naming the file and the fix.
pcl::PointCloud<pcl::PointXYZ>::Ptr loadCloud(const std::string& path, const InputOptions& opts);

/// JSON document of a detection (see README "JSON output").
std::string graspsToJson(const std::vector<Grasp>& grasps, const HandModel& hand,
                         const std::string& input_name);

/// Overlay: the height map in grey (unknown black, background tinted blue) with
/// each grasp's fingers and rank drawn. BGR 8-bit, upscaled to be at least
/// `min_size_px` wide.
cv::Mat renderOverlay(const HeightMap& map, const std::vector<Grasp>& grasps, const HandModel& hand,
                      int min_size_px = 640);

/// Writes an image; @throws std::runtime_error naming the file if it cannot.
void writeImage(const std::string& path, const cv::Mat& image);

}  // namespace graspability
