/// @file eval/manifest.cpp
/// @brief The manifest of `graspability eval` (YAML) and the ground-truth
///        object masks of its entries.

#include <graspability/eval/eval.h>

#include <yaml-cpp/yaml.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::eval {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kTopKeys = {"data_root", "detect", "captures"};
const std::vector<std::string> kEntryKeys = {"name",        "family", "input", "intrinsics",
                                             "depth_scale", "detect", "truth"};

std::string keyList(const std::vector<std::string>& keys) {
  std::string list;
  for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
  return list;
}

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing (null)";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a sequence";
  return "a map";
}

/// Error context: the manifest file and, inside an entry, its name or position.
class Context {
 public:
  explicit Context(std::string path) : path_(std::move(path)) {}
  Context entry(std::size_t index, const std::string& name) const {
    Context c(path_);
    c.where_ = name.empty() ? "entry " + std::to_string(index + 1)
                            : "entry " + std::to_string(index + 1) + " '" + name + "'";
    return c;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("manifest '" + path_ + "'" + (where_.empty() ? "" : ", " + where_) +
                             ": " + what);
  }
  void checkKeys(const YAML::Node& map, const std::vector<std::string>& valid,
                 const std::string& what) const {
    std::set<std::string> seen;
    for (const auto& kv : map) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
      if (key.empty()) fail(what + " keys must be plain names, got " + describe(kv.first));
      if (!seen.insert(key).second) fail("duplicate key '" + key + "' in " + what);
      if (std::find(valid.begin(), valid.end(), key) == valid.end()) {
        fail("unknown key '" + key + "' in " + what + " (valid keys: " + keyList(valid) + ")");
      }
    }
  }
  std::string text(const YAML::Node& map, const std::string& key, bool required) const {
    const YAML::Node node = map[key];
    if (!node.IsDefined() || node.IsNull()) {
      if (required) fail("missing key '" + key + "'");
      return {};
    }
    if (!node.IsScalar() || node.Scalar().empty()) {
      fail("key '" + key + "' must be a non-empty text, got " + describe(node));
    }
    return node.Scalar();
  }
  double number(const YAML::Node& node, const std::string& key) const {
    double v = 0;
    try {
      if (!node.IsScalar()) throw YAML::Exception(YAML::Mark(), "not a scalar");
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail("key '" + key + "' must be a number, got " + describe(node));
    }
    if (!std::isfinite(v)) fail("key '" + key + "' must be finite, got " + describe(node));
    return v;
  }
  /// `value` relative to `root`, which must exist; `key` names it in the message.
  std::string existingFile(const fs::path& root, const std::string& value,
                           const std::string& key) const {
    const fs::path p = fs::path(value).is_absolute() ? fs::path(value) : root / value;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) {
      fail(key + " file '" + p.string() + "' does not exist (" + key + ": '" + value +
           "', relative to the data root '" + root.string() + "')");
    }
    return p.lexically_normal().string();
  }

 private:
  std::string path_;
  std::string where_;
};

DetectFlags readDetect(const YAML::Node& node, const Context& ctx) {
  DetectFlags flags;
  if (!node.IsDefined() || node.IsNull()) return flags;
  if (!node.IsMap()) ctx.fail("'detect' must be a map of detect flags, got " + describe(node));
  for (const auto& kv : node) {
    if (!kv.first.IsScalar() || !kv.second.IsScalar()) {
      ctx.fail("'detect' entries must be FLAG: VALUE (plain texts), got " + describe(kv.first));
    }
    std::string key = kv.first.Scalar();
    while (!key.empty() && key.front() == '-') key.erase(key.begin());
    flags.emplace_back(key, kv.second.Scalar());
  }
  return flags;
}

TruthSpec readTruth(const YAML::Node& node, const fs::path& root, const Context& ctx) {
  if (!node.IsDefined() || node.IsNull()) {
    ctx.fail(
        "missing key 'truth' ({mask: PATH}, {label_field: NAME, min_label: N} or "
        "{empty_scene: PATH, min_difference_mm: D})");
  }
  if (!node.IsMap()) ctx.fail("'truth' must be a map, got " + describe(node));
  TruthSpec t;
  if (node["mask"]) {
    ctx.checkKeys(node, {"mask"}, "'truth' (mask)");
    t.kind = TruthKind::Mask;
    t.path = ctx.existingFile(root, ctx.text(node, "mask", true), "truth mask");
  } else if (node["label_field"]) {
    ctx.checkKeys(node, {"label_field", "min_label"}, "'truth' (label_field)");
    t.kind = TruthKind::LabelField;
    t.label_field = ctx.text(node, "label_field", true);
    if (node["min_label"]) t.min_label = ctx.number(node["min_label"], "min_label");
  } else if (node["empty_scene"]) {
    ctx.checkKeys(node, {"empty_scene", "min_difference_mm"}, "'truth' (empty_scene)");
    t.kind = TruthKind::EmptyScene;
    t.path = ctx.existingFile(root, ctx.text(node, "empty_scene", true), "truth empty_scene");
    if (node["min_difference_mm"]) {
      t.min_difference_mm = ctx.number(node["min_difference_mm"], "min_difference_mm");
      if (!(t.min_difference_mm > 0)) ctx.fail("min_difference_mm must be > 0");
    }
  } else {
    std::string keys;
    for (const auto& kv : node) keys += (keys.empty() ? "" : ", ") + describe(kv.first);
    ctx.fail("unknown truth kind (keys " + keys + "); expected mask, label_field or empty_scene");
  }
  return t;
}

ManifestEntry readEntry(const YAML::Node& node, std::size_t index, const fs::path& root,
                        const Context& top) {
  if (!node.IsMap()) top.entry(index, "").fail("must be a map, got " + describe(node));
  const YAML::Node name_node = node["name"];
  const Context ctx =
      top.entry(index, name_node.IsDefined() && name_node.IsScalar() ? name_node.Scalar() : "");
  ctx.checkKeys(node, kEntryKeys, "the entry");
  ManifestEntry e;
  e.name = ctx.text(node, "name", true);
  e.family = ctx.text(node, "family", true);
  e.input = ctx.existingFile(root, ctx.text(node, "input", true), "input");
  const YAML::Node intr = node["intrinsics"];
  if (intr.IsDefined() && intr.IsSequence()) {
    std::ostringstream joined;
    for (std::size_t i = 0; i < intr.size(); ++i) {
      joined << (i ? "," : "") << ctx.number(intr[i], "intrinsics");
    }
    e.intrinsics = joined.str();
  } else if (intr.IsDefined() && !intr.IsNull()) {
    const std::string value = ctx.text(node, "intrinsics", true);
    std::error_code ec;
    const bool inline_values = value.find(',') != std::string::npos &&
                               !fs::exists(root / value, ec) && !fs::exists(value, ec);
    e.intrinsics = inline_values ? value : ctx.existingFile(root, value, "intrinsics");
  }
  if (node["depth_scale"]) {
    e.depth_scale_m_per_unit = ctx.number(node["depth_scale"], "depth_scale");
    if (!(e.depth_scale_m_per_unit > 0 && e.depth_scale_m_per_unit <= 1)) {
      ctx.fail("depth_scale must be in (0, 1] metres per unit");
    }
  }
  e.detect = readDetect(node["detect"], ctx);
  e.truth = readTruth(node["truth"], root, ctx);
  if (e.truth.kind == TruthKind::LabelField) {
    const std::string ext = fs::path(e.input).extension().string();
    if (ext != ".pcd" && ext != ".PCD") {
      ctx.fail("truth label_field needs a .pcd input, got '" + e.input + "'");
    }
  }
  return e;
}

}  // namespace

Manifest loadManifest(const std::string& path, const std::string& data_root_override) {
  const Context ctx(path);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) ctx.fail("no such file");
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) ctx.fail("cannot be read");
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    ctx.fail("bad YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
             std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) ctx.fail("must be a map with 'captures' (a list), got " + describe(root));
  ctx.checkKeys(root, kTopKeys, "the manifest");
  const fs::path folder = fs::path(path).parent_path();
  fs::path data_root = folder.empty() ? fs::path(".") : folder;
  if (root["data_root"]) data_root = folder / ctx.text(root, "data_root", true);
  if (!data_root_override.empty()) data_root = data_root_override;
  Manifest m;
  m.path = path;
  m.detect = readDetect(root["detect"], ctx);
  const YAML::Node captures = root["captures"];
  if (!captures.IsDefined() || !captures.IsSequence() || captures.size() == 0) {
    ctx.fail("'captures' must be a non-empty list of entries, got " + describe(captures));
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < captures.size(); ++i) {
    m.entries.push_back(readEntry(captures[i], i, data_root, ctx));
    if (!names.insert(m.entries.back().name).second) {
      ctx.entry(i, m.entries.back().name).fail("the name is used by an earlier entry");
    }
  }
  return m;
}

InputOptions entryInputOptions(const ManifestEntry& entry) {
  InputOptions opts;
  if (!entry.intrinsics.empty()) {
    try {
      opts.intrinsics = parseIntrinsics(entry.intrinsics);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("capture '" + entry.name + "': " + e.what());
    }
  }
  opts.depth_scale_m_per_unit = entry.depth_scale_m_per_unit;
  return opts;
}

ImageProjection entryProjection(const ManifestEntry& entry,
                                const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  const InputOptions opts = entryInputOptions(entry);
  if (!opts.intrinsics || cloud.height <= 1) return fitImageProjection(cloud);
  ImageProjection p;
  p.model = ImageProjection::Model::Pinhole;
  p.fx = opts.intrinsics->fx;
  p.fy = opts.intrinsics->fy;
  p.cx = opts.intrinsics->cx;
  p.cy = opts.intrinsics->cy;
  p.width = static_cast<int>(cloud.width);
  p.height = static_cast<int>(cloud.height);
  return p;
}

namespace {

cv::Mat labelMask(const ManifestEntry& entry, const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  const std::vector<double> labels = loadPcdField(entry.input, entry.truth.label_field);
  cv::Mat mask(static_cast<int>(cloud.height), static_cast<int>(cloud.width), CV_8UC1,
               cv::Scalar(0));
  if (labels.size() != mask.total()) {
    throw std::runtime_error("capture '" + entry.name + "': the label field of '" + entry.input +
                             "' has " + std::to_string(labels.size()) + " values for " +
                             std::to_string(mask.total()) + " points");
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] >= entry.truth.min_label) mask.data[i] = 255;
  }
  return mask;
}

cv::Mat emptySceneMask(const ManifestEntry& entry, const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  const cv::Mat depth = loadDepthImage(entry.input, entry.depth_scale_m_per_unit);
  const cv::Mat empty = loadDepthImage(entry.truth.path, entry.depth_scale_m_per_unit);
  if (depth.size() != empty.size() || depth.cols != static_cast<int>(cloud.width) ||
      depth.rows != static_cast<int>(cloud.height)) {
    throw std::runtime_error(
        "capture '" + entry.name + "': the empty scene '" + entry.truth.path + "' is " +
        std::to_string(empty.cols) + " x " + std::to_string(empty.rows) + " pixels, the capture '" +
        entry.input + "' " + std::to_string(depth.cols) + " x " + std::to_string(depth.rows));
  }
  const float bar_m = static_cast<float>(entry.truth.min_difference_mm / 1000.0);
  cv::Mat mask(depth.size(), CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < depth.rows; ++r) {
    const float* d = depth.ptr<float>(r);
    const float* e = empty.ptr<float>(r);
    unsigned char* m = mask.ptr<unsigned char>(r);
    for (int c = 0; c < depth.cols; ++c) {
      // NaN (no data in either image) fails the comparison: not an object pixel.
      if (std::fabs(d[c] - e[c]) > bar_m) m[c] = 255;
    }
  }
  return mask;
}

}  // namespace

cv::Mat loadTruthMask(const ManifestEntry& entry, const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  if (cloud.height <= 1) {
    throw std::runtime_error("capture '" + entry.name + "': '" + entry.input +
                             "' is not organized; the ground truth needs its image");
  }
  switch (entry.truth.kind) {
    case TruthKind::Mask: {
      const pcl::IndicesPtr object = loadObjectMask(entry.truth.path, cloud, entry.input);
      cv::Mat mask(static_cast<int>(cloud.height), static_cast<int>(cloud.width), CV_8UC1,
                   cv::Scalar(0));
      for (const pcl::index_t i : *object) mask.data[i] = 255;
      return mask;
    }
    case TruthKind::LabelField:
      return labelMask(entry, cloud);
    case TruthKind::EmptyScene:
      return emptySceneMask(entry, cloud);
  }
  return {};
}

}  // namespace graspability::eval
