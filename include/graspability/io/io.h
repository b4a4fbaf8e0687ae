#pragma once
/// @file io/io.h
/// @brief Inputs (PCD clouds, depth images with intrinsics, bin-picking height
///        map images) and outputs (JSON, overlay PNG, PLY, PCD). Lives in
///        graspability::io. PCL's io (with VTK) and OpenCV's imgcodecs are
///        opened on first use, through the plugins libgraspability_pcl_io (the
///        first PCD read or written, or PLY written) and
///        libgraspability_imgcodecs (the first image read or written),
///        installed next to libgraspability_io; a missing plugin is a
///        std::runtime_error naming it.

#include <graspability/ranking/grasp.h>
#include <graspability/hand/hand_model.h>
#include <graspability/scene/container.h>
#include <graspability/scene/height_map.h>

#include <pcl/point_cloud.h>
#include <pcl/pcl_base.h>  // pcl::IndicesPtr
#include <pcl/point_types.h>

#include <opencv2/core/mat.hpp>

#include <optional>
#include <string>
#include <vector>

namespace graspability {

/// Pinhole intrinsics, pixels. Pixel (u, v) = (column, row) with integer
/// coordinates at pixel centres: u = fx·x/z + cx, v = fy·y/z + cy.
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< focal lengths and principal point, pixels
  int width = 0;   ///< image width the intrinsics belong to, pixels; 0 = unknown
  int height = 0;  ///< image height the intrinsics belong to, pixels; 0 = unknown
};

/// Parses "fx,fy,cx,cy" (4 numbers, commas or blanks) or reads a file: a gqcnn
/// `.intr` JSON (`_fx _fy _cx _cy`, optional `_width _height`, `_skew` must be
/// 0), a 3×3 text matrix K (row-major, zero skew, last row 0 0 1) or a text
/// file with the 4 numbers. fx, fy must be finite and > 0, cx, cy finite.
/// @throws std::runtime_error naming the text or file and the expected forms.
Intrinsics parseIntrinsics(const std::string& text_or_path);

/// Checks that a depth image of `cols` × `rows` pixels matches the image size
/// stored with `intrinsics` (when known). `source` names the image in the message.
/// @throws std::runtime_error naming `source`, both sizes and the fix.
void checkIntrinsicsSize(const Intrinsics& intrinsics, int cols, int rows,
                         const std::string& source);

/// Loads a PCD file (ascii, binary or binary_compressed) as PointXYZ, keeping
/// width/height and the VIEWPOINT (sensor_origin_ in metres,
/// sensor_orientation_); x/y/z may be float32 or float64, other fields are
/// ignored. The header (up to the first DATA line) is parsed and validated
/// here, and PCL only decodes the body (pcl::PCDReader::readBodyASCII() /
/// readBodyBinary()), so header keywords after DATA are data, and a forged
/// POINTS count or compressed size never allocates memory the file cannot
/// fill (at most 4 GiB of point data, PCL's limit). An ascii line with the
/// wrong number of values or a value that is not a number is refused (PCL
/// alone would store 0).
/// @throws std::runtime_error naming the file and the problem for a missing,
///         empty, truncated or inconsistent file (WIDTH×HEIGHT ≠ POINTS, no
///         x/y/z fields, bad VIEWPOINT, corrupted body with the point and line).
pcl::PointCloud<pcl::PointXYZ>::Ptr loadPcd(const std::string& path);

/// Reads the scalar field `field` (COUNT 1, any TYPE and SIZE) of every point
/// of a PCD file, in point order (row-major for an organized cloud), with the
/// checks of loadPcd() (the file needs x/y/z fields too): e.g. the per-point
/// object labels of a segmentation data set.
/// @throws std::runtime_error naming the file for the problems of loadPcd(), a
///         missing field (the message lists the fields) or a COUNT above 1.
std::vector<double> loadPcdField(const std::string& path, const std::string& field);

/// Writes `cloud` as a binary_compressed PCD (x, y, z as float32; its width,
/// height and VIEWPOINT from sensor_origin_ and sensor_orientation_), encoded
/// in memory and then written with writeFileAtomic(): a failed write leaves
/// the target as it was. loadPcd() reads it back point for point.
/// @throws std::runtime_error naming the file if it cannot be encoded or written.
void savePcd(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud);

/// Reads a depth image as CV_32F metres; every pixel without data (0, negative
/// or non-finite in the file) is NaN in the result. Formats: 16-bit PNG/TIFF
/// (value × `depth_scale_m_per_unit`, default 0.001 = mm), float TIFF (metres,
/// scale ignored unless given), NumPy `.npy` (format 1–3) float32/float64
/// (`<f4`, `<f8`: metres, scale ignored unless given) or uint16 (`<u2`: × scale,
/// default 0.001), big-endian variants byte-swapped, C order, shape H×W or H×W×1;
/// the header is parsed with bounds and the data size checked against the
/// file. 8-bit and colour images are refused (they are not depth images; see
/// loadHeightMapImage()). The format is detected from the content: the
/// extension .npy selects NumPy, any other file must start with the PNG or
/// TIFF signature (other formats OpenCV could decode are refused). Before
/// OpenCV decodes a PNG/TIFF its header (PNG IHDR, first TIFF directory) is
/// read and the image refused if its samples cannot fit in the file (deflate
/// expands at most 1032:1, LZW 4096:1, PackBits 64:1, uncompressed 1:1) or it
/// exceeds the loader's limits: 2^26 pixels (e.g. 8192 × 8192) and 512 MiB of
/// decoded samples.
/// `depth_scale_m_per_unit` <= 0 means the default of the format.
/// @throws std::runtime_error naming the file and the problem (for a refused
///         header: the declared size and the reason).
cv::Mat loadDepthImage(const std::string& path, double depth_scale_m_per_unit = 0.0);

/// Back-projects a depth image (CV_32F, metres) into an organized cloud of
/// width = cols, height = rows: pixel (u, v) with depth z gives
/// ((u − cx)·z/fx, (v − cy)·z/fy, z); no data (NaN, 0, negative) → NaN point.
/// @throws std::invalid_argument for bad intrinsics (fx, fy not > 0, non-finite
///         values, or a known image size that differs) or a non-CV_32FC1 image.
pcl::PointCloud<pcl::PointXYZ>::Ptr depthToCloud(const cv::Mat& depth_m,
                                                 const Intrinsics& intrinsics);

/// Stand-off of the virtual top-down camera of loadHeightMapImage(): a pixel at
/// the full-scale value (255 or 65535) lies this far from it, metres.
constexpr double kHeightMapStandoff_m = 0.5;

/// Bin-picking height-map image: PNG or TIFF (header checked against the file
/// size and the limits as in loadDepthImage()), 8/16-bit, one channel or three
/// identical channels, brighter = higher, height_mm = value × `height_step_mm`,
/// `pixel_mm` mm per pixel. Returned as an organized cloud (width = cols,
/// height = rows) seen by a virtual orthographic camera from above (approach
/// +z): x = col·P/1000, y = row·P/1000, z = (max_value·H − height_mm)/1000 +
/// kHeightMapStandoff_m, where max_value is the full scale of the type (255 or
/// 65535). Value 0 = no data (NaN point) when `zero_is_unknown`.
/// @throws std::runtime_error naming the file; std::invalid_argument for bad P/H
///         (must be finite, > 0 and at most 1000 mm).
pcl::PointCloud<pcl::PointXYZ>::Ptr loadHeightMapImage(const std::string& path, double pixel_mm,
                                                       double height_step_mm,
                                                       bool zero_is_unknown = false);

/// Options of loadCloud().
struct InputOptions {
  std::optional<Intrinsics> intrinsics;  ///< required for depth images (pixels)
  double depth_scale_m_per_unit = 0.0;   ///< metres per unit of integer depth; 0: format default
  bool heightmap = false;                ///< treat the image as a height-map image
  double pixel_mm = 0.0;                 ///< for heightmap: millimetres per pixel
  double height_step_mm = 0.0;           ///< for heightmap: millimetres per grey level
  bool zero_is_unknown = false;          ///< for heightmap: value 0 = no data
};

/// Loads any supported input by extension: .pcd; .png/.tif/.tiff/.npy depth
/// images (need intrinsics) or height-map images (opts.heightmap).
/// @throws std::runtime_error with a message naming the file and the fix.
pcl::PointCloud<pcl::PointXYZ>::Ptr loadCloud(const std::string& path, const InputOptions& opts);

/// Reads an object mask aligned with the organized `cloud` (a PNG/TIFF image of
/// the cloud's width × height, non-zero = object, as gqcnn's segmask_*.png) and
/// returns the indices (row-major) of the object pixels, for
/// GraspabilityEstimation::setGraspMask(). `cloud_name` names the cloud in messages.
/// @throws std::runtime_error naming the file for a missing or unreadable file,
///         a size that differs from the cloud's, an unorganized cloud, or a mask
///         without any object pixel.
pcl::IndicesPtr loadObjectMask(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                               const std::string& cloud_name);

/// Reads a camera pose: the camera-to-robot-base transform (hand-eye
/// calibration; the `camera-N.pose.txt` of capture sets) as a 4×4 text matrix
/// (row-major, commas or blanks) or its top 3 rows (12 numbers), metres. For
/// GraspabilityEstimation::setSensorPose() and `detect --camera-pose`.
/// @throws std::runtime_error naming the file for a missing or unreadable
///         file, a count other than 12 or 16, or a matrix that is not a rigid
///         transform in metres (rigidTransformProblem()).
Eigen::Isometry3d loadPose(const std::string& path);

/// How an organized cloud's points map to its image pixels (u, v) = (column,
/// row): a pinhole (u = fx·x/z + cx, v = fy·y/z + cy: depth images, camera
/// PCDs) or an orthographic top view (u = fx·x + cx, v = fy·y + cy: height-map
/// images), fitted from the cloud itself by fitImageProjection().
struct ImageProjection {
  enum class Model { None, Pinhole, Orthographic };
  Model model = Model::None;              ///< None: the cloud has no image (unorganized, or no fit)
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixels (per metre for Orthographic)
  int width = 0, height = 0;              ///< the image's size, pixels
  double rms_px = 0;                      ///< fit residual, pixels
  bool valid() const { return model != Model::None; }
  /// The pixel of a point in the cloud's frame (metres); false when behind the
  /// camera or without a model.
  bool project(const Eigen::Vector3d& p_m, Eigen::Vector2d& uv) const;
};

/// Fits the pixel mapping of an organized cloud (width × height > 1 row) by
/// least squares over its finite points, u and v separately: the pinhole
/// model if its RMS residual is at most `max_rms_px`, else the orthographic
/// one if it is, else none (also for an unorganized cloud or fewer than 10
/// usable points). Exact for clouds made from depth images with intrinsics
/// and for height-map images.
ImageProjection fitImageProjection(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                                   double max_rms_px = 0.5);

/// The frame and offsets graspsToJson() writes the grasps in.
struct JsonFrame {
  /// The "frame" value: what the positions and rotations are relative to.
  std::string description = "camera (x right, y down, z forward); lengths in metres";
  double tcp_offset_m = 0.0;         ///< Grasp::tcpPosition_m() offset, metres (>= 0)
  double pregrasp_distance_m = 0.1;  ///< Grasp::pregraspPosition_m() distance, metres (>= 0)
  /// The input's pixel mapping (fitImageProjection()): each grasp gets
  /// "image_pixel" [u, v] of its position (null without a model).
  ImageProjection image;
  /// From the grasps' frame back to the cloud's (the inverse of a camera
  /// pose; identity for camera-frame grasps), before projecting to the image.
  Eigen::Isometry3d to_cloud = Eigen::Isometry3d::Identity();
};

/// How a detection was made, for the JSON's "parameters" block. Filled by
/// the caller from the estimator it ran (the CLI and the Python module:
/// describeDetection() of src/detect/detect_settings.h, internal). Lengths
/// in metres, angles in radians.
struct DetectionRecord {
  std::string version;        ///< library version, e.g. "0.1.0"
  std::string method;         ///< toString(Method)
  double resolution_m = 0;    ///< height-map cell size
  double width_step_m = 0;    ///< grid width step
  double angle_step_rad = 0;  ///< grid angle step
  double level_step_m = 0;
  int max_levels = 0;
  int levels_searched = 0;  ///< levels the search ran (WorkEstimate::levels)
  bool refine = false;
  double refine_width_step_m = 0, refine_angle_step_rad = 0;
  double min_contact_area_m2 = 0, min_contact_ratio = 0, min_score = 0;
  std::string unknown_cells;  ///< "shadow_ceiling", "obstacle" or "free"
  std::string sensor_view;    ///< "perspective" or "orthographic"
  std::string approach_mode;  ///< "by_view", "fixed", "support_plane" or "gravity"
  Eigen::Vector3d approach_axis = Eigen::Vector3d::UnitZ();  ///< the axis used (cloud frame)
  /// The axis taken (ApproachChoice::source): "fixed", "camera",
  /// "support_normal" or "gravity", and why (ApproachChoice::reason).
  std::string approach_source, approach_reason;
  std::string container_mode;  ///< "auto" or "none"
  std::string workspace_mode;  ///< "auto" or "none"
  int top_k = 0;
  double nms_distance_m = 0;
  int threads = 0;  ///< worker threads used
};

/// Version of the JSON document graspsToJson() writes ("schema_version";
/// docs/grasps.schema.json describes it).
constexpr int kJsonSchemaVersion = 2;

/// JSON document of a detection (see docs/cli.md, "JSON output"), pretty-printed:
/// {"input", "hand": {type, finger_width_m, finger_breadth_m, opening_min_m,
/// opening_max_m, insertion_depth_m, symmetry_period_rad, fingers: [{direction_rad,
/// contact_breadth_m, polygon_m}]}, "grasp_count", "grasps": [{rank, score, position_m,
/// approach, closing, breadth, rotation (row-major 3×3), quaternion_xyzw,
/// opening_width_m, insertion_depth_m, level_m, angle_rad, angle_deg, pixel [col,
/// row], fingertips_m}]}. Non-finite numbers are written as null.
/// With `container` (GraspabilityEstimation::getContainer()), a "support" block
/// (found, plane_camera [nx, ny, nz, d] with n·p + d = 0, tilt_deg, ripple_m) and a
/// "container" block (found, wall_cells, wall_height_m, floor_outline_cells).
/// With `frame`, its description and each grasp's "tcp_position_m" and
/// "pregrasp_position_m" (defaults of JsonFrame without it).
/// With `record`, a "parameters" block (DetectionRecord; keys with units).
/// The document starts with "schema_version" (kJsonSchemaVersion).
std::string graspsToJson(const std::vector<Grasp>& grasps, const HandModel& hand,
                         const std::string& input_name, const ContainerInfo* container = nullptr,
                         const JsonFrame* frame = nullptr, const DetectionRecord* record = nullptr);

/// Overlay on the input's own image view (an organized cloud with an image
/// projection): its depth in grey (near = bright, no data black), each grasp's
/// fingers as projected 3D boxes from the fingertips up `finger_height_m`
/// (filled and outlined; grasps given in the cloud's frame), a line between
/// the fingertips and the rank with its score; rank 1 green, the others orange.
/// Scaled up by the smallest integer so that the image is at least
/// `min_size_px` wide. BGR 8-bit.
/// @throws std::invalid_argument without a projection model or for a cloud
///         that is not organized.
cv::Mat renderCameraOverlay(const pcl::PointCloud<pcl::PointXYZ>& cloud,
                            const ImageProjection& projection, const std::vector<Grasp>& grasps,
                            const HandModel& hand, double finger_height_m = 0.04,
                            int min_size_px = 640);

/// Writes a binary PLY for 3D viewers (MeshLab, CloudCompare): the cloud's
/// finite points in grey, then each grasp's fingers as closed prisms (the
/// finger cross-sections from the fingertips up `finger_height_m`, triangle
/// faces) coloured by rank (rank 1 green, then through orange to red).
/// Written with writeFileAtomic().
/// @throws std::runtime_error naming the file if it cannot be written.
void writeGraspPly(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                   const std::vector<Grasp>& grasps, const HandModel& hand,
                   double finger_height_m = 0.04);

/// Checks before a long computation that writeGraspPly() can write `path`:
/// checkOutputPath(), and PCL's PLY writer (the plugin libgraspability_pcl_io)
/// loaded.
/// @throws std::runtime_error naming the file, or the plugin and every path tried.
void checkPlyOutputPath(const std::string& path);

/// Overlay: the height map in grey (higher = brighter, unknown black,
/// background tinted blue) with each grasp's fingers (filled and outlined), a
/// line between its fingertips and its rank and score drawn; rank 1 in green, the others
/// in orange. BGR 8-bit; each cell becomes an s × s block with the smallest
/// integer s >= 1 that makes the image at least `min_size_px` wide.
/// @throws std::invalid_argument for an empty map or min_size_px outside [1, 16384].
cv::Mat renderOverlay(const HeightMap& map, const std::vector<Grasp>& grasps, const HandModel& hand,
                      int min_size_px = 640);

/// Writes an image (format from the extension, as cv::imwrite), encoded in
/// memory then written with writeFileAtomic() (a failed write keeps the old file).
/// @throws std::runtime_error naming the file if it cannot (empty image,
///         missing folder, unknown extension, write error).
void writeImage(const std::string& path, const cv::Mat& image);

/// Checks before a long computation that writeImage() can write `path`: an
/// extension OpenCV can encode (.png, ...) and checkOutputPath().
/// @throws std::runtime_error naming the file and the fix.
void checkImageOutputPath(const std::string& path);

}  // namespace graspability
