/// @file eval/report.cpp
/// @brief Hit counting of `graspability eval` and its summaries, tables,
///        CSV, JSON and montage.

#include <graspability/eval/eval.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::eval {

bool onTruth(const ImageProjection& projection, const cv::Mat& truth, const Eigen::Vector3d& p_m,
             GraspHit* hit) {
  GraspHit local;
  GraspHit& h = hit ? *hit : local;
  h.projected = false;
  h.on_part = false;
  Eigen::Vector2d uv;
  if (truth.empty() || !projection.project(p_m, uv) || !uv.allFinite()) return false;
  const double col = std::round(uv.x()), row = std::round(uv.y());
  if (col < 0 || row < 0 || col >= truth.cols || row >= truth.rows) return false;
  h.projected = true;
  h.pixel = uv;
  h.on_part = truth.at<unsigned char>(static_cast<int>(row), static_cast<int>(col)) != 0;
  return h.on_part;
}

std::vector<GraspHit> countHits(const std::vector<Grasp>& grasps, const ImageProjection& projection,
                                const cv::Mat& truth) {
  std::vector<GraspHit> hits(grasps.size());
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    hits[i].rank = grasps[i].rank > 0 ? grasps[i].rank : static_cast<int>(i) + 1;
    onTruth(projection, truth, grasps[i].position_m, &hits[i]);
  }
  return hits;
}

int CaptureResult::hitsAt(int k) const {
  int n = 0;
  for (std::size_t i = 0; i < grasps.size() && static_cast<int>(i) < k; ++i) {
    if (grasps[i].on_part) ++n;
  }
  return n;
}

int CaptureResult::emptyGaps() const {
  return static_cast<int>(
      std::count_if(grasps.begin(), grasps.end(), [](const GraspHit& g) { return g.emptyGap(); }));
}

int CaptureResult::slotsAt(int k) const {
  return std::max(1, std::min(k, static_cast<int>(grasps.size())));
}

int CaptureResult::collisions() const {
  return static_cast<int>(
      std::count_if(grasps.begin(), grasps.end(), [](const GraspHit& g) { return g.collides(); }));
}

namespace {

void add(Summary& s, const CaptureResult& r) {
  ++s.captures;
  if (!r.error.empty()) ++s.failed;
  s.hits1 += r.hitsAt(1);
  s.hits5 += r.hitsAt(5);
  s.slots5 += r.slotsAt(5);
  s.grasps += static_cast<int>(r.grasps.size());
  s.colliding += r.collisions();
  s.empty_gap += r.emptyGaps();
  s.detect_s += r.detect_s;
  s.total_s += r.total_s;
}

std::string fixed(double v, int precision) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}

std::string percent(double fraction) { return fixed(100.0 * fraction, 0) + " %"; }

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

nlohmann::ordered_json summaryJson(const Summary& s) {
  nlohmann::ordered_json j;
  j["group"] = s.group;
  j["captures"] = s.captures;
  j["failed"] = s.failed;
  j["precision_at_1"] = s.precision1();
  j["precision_at_5"] = s.precision5();
  j["grasps"] = s.grasps;
  j["colliding_grasps"] = s.colliding;
  j["empty_gap_grasps"] = s.empty_gap;
  j["detect_s"] = s.detect_s;
  j["total_s"] = s.total_s;
  return j;
}

}  // namespace

std::vector<Summary> summarize(const std::vector<CaptureResult>& results) {
  std::vector<Summary> families;
  Summary all;
  all.group = "all";
  for (const CaptureResult& r : results) {
    auto it = std::find_if(families.begin(), families.end(),
                           [&](const Summary& s) { return s.group == r.family; });
    if (it == families.end()) {
      families.emplace_back();
      families.back().group = r.family;
      it = families.end() - 1;
    }
    add(*it, r);
    add(all, r);
  }
  families.push_back(all);
  return families;
}

std::string formatTable(const std::vector<CaptureResult>& results,
                        const std::vector<Summary>& summaries) {
  std::ostringstream out;
  char line[256];
  const char* row = "%-28s %-18s %5s %5s %6s %9s %9s %8s %8s\n";
  std::snprintf(line, sizeof line, row, "capture", "family", "p@1", "p@5", "grasps", "colliding",
                "empty_gap", "detect_s", "total_s");
  out << line;
  for (const CaptureResult& r : results) {
    std::snprintf(line, sizeof line, row, r.name.c_str(), r.family.c_str(),
                  fixed(r.precisionAt(1), 2).c_str(), fixed(r.precisionAt(5), 2).c_str(),
                  std::to_string(r.grasps.size()).c_str(), std::to_string(r.collisions()).c_str(),
                  std::to_string(r.emptyGaps()).c_str(), fixed(r.detect_s, 2).c_str(),
                  fixed(r.total_s, 2).c_str());
    out << line;
    if (!r.error.empty()) out << "  error: " << r.error << "\n";
  }
  out << "\n";
  const char* srow = "%-18s %8s %7s %7s %6s %9s %9s %13s\n";
  std::snprintf(line, sizeof line, srow, "family", "captures", "p@1", "p@5", "grasps", "colliding",
                "empty_gap", "detect_s/cap");
  out << line;
  for (const Summary& s : summaries) {
    const std::string captures =
        std::to_string(s.captures) + (s.failed ? " (" + std::to_string(s.failed) + " failed)" : "");
    std::snprintf(line, sizeof line, srow, s.group.c_str(), captures.c_str(),
                  percent(s.precision1()).c_str(), percent(s.precision5()).c_str(),
                  std::to_string(s.grasps).c_str(), std::to_string(s.colliding).c_str(),
                  std::to_string(s.empty_gap).c_str(),
                  fixed(s.captures ? s.detect_s / s.captures : 0.0, 2).c_str());
    out << line;
  }
  return out.str();
}

std::string formatCsv(const std::vector<CaptureResult>& results,
                      const std::vector<Summary>& summaries) {
  std::ostringstream out;
  out << "level,name,family,captures,precision_at_1,precision_at_5,grasps,colliding_grasps,"
         "detect_s,total_s,error\n";
  for (const CaptureResult& r : results) {
    out << "capture," << csvField(r.name) << "," << csvField(r.family) << ",1,"
        << fixed(r.precisionAt(1), 4) << "," << fixed(r.precisionAt(5), 4) << "," << r.grasps.size()
        << "," << r.collisions() << "," << fixed(r.detect_s, 4) << "," << fixed(r.total_s, 4) << ","
        << csvField(r.error) << "\n";
  }
  for (const Summary& s : summaries) {
    const bool all = &s == &summaries.back();
    out << (all ? "all," : "family,") << csvField(s.group) << "," << (all ? "" : csvField(s.group))
        << "," << s.captures << "," << fixed(s.precision1(), 4) << "," << fixed(s.precision5(), 4)
        << "," << s.grasps << "," << s.colliding << "," << fixed(s.detect_s, 4) << ","
        << fixed(s.total_s, 4) << "," << (s.failed ? std::to_string(s.failed) + " failed" : "")
        << "\n";
  }
  return out.str();
}

std::string formatJson(const std::string& manifest_path, const DetectFlags& detect,
                       const std::vector<CaptureResult>& results,
                       const std::vector<Summary>& summaries) {
  nlohmann::ordered_json doc;
  doc["manifest"] = manifest_path;
  nlohmann::ordered_json flags = nlohmann::ordered_json::object();
  for (const auto& [key, value] : detect) flags[key] = value;
  doc["detect"] = flags;
  nlohmann::ordered_json captures = nlohmann::ordered_json::array();
  for (const CaptureResult& r : results) {
    nlohmann::ordered_json c;
    c["name"] = r.name;
    c["family"] = r.family;
    c["input"] = r.input;
    c["error"] = r.error.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(r.error);
    c["truth_pixels"] = r.truth_pixels;
    c["precision_at_1"] = r.precisionAt(1);
    c["precision_at_5"] = r.precisionAt(5);
    c["colliding_grasps"] = r.collisions();
    c["empty_gap_grasps"] = r.emptyGaps();
    c["detect_s"] = r.detect_s;
    c["total_s"] = r.total_s;
    c["threads"] = r.threads;
    nlohmann::ordered_json grasps = nlohmann::ordered_json::array();
    for (const GraspHit& g : r.grasps) {
      nlohmann::ordered_json gj;
      gj["rank"] = g.rank;
      gj["pixel"] = g.projected ? nlohmann::ordered_json::array({g.pixel.x(), g.pixel.y()})
                                : nlohmann::ordered_json();
      gj["on_part"] = g.on_part;
      gj["finger_points"] = g.finger_points;
      gj["gap_points"] = g.gap_points;
      grasps.push_back(gj);
    }
    c["grasps"] = grasps;
    captures.push_back(c);
  }
  doc["captures"] = captures;
  nlohmann::ordered_json families = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i + 1 < summaries.size(); ++i)
    families.push_back(summaryJson(summaries[i]));
  doc["families"] = families;
  doc["all"] = summaries.empty() ? nlohmann::ordered_json() : summaryJson(summaries.back());
  return doc.dump(2) + "\n";
}

cv::Mat composeMontage(const std::vector<cv::Mat>& tiles, const std::vector<std::string>& captions,
                       int tile_width_px, int columns) {
  if (tiles.size() != captions.size()) {
    throw std::invalid_argument("composeMontage: " + std::to_string(tiles.size()) + " tiles but " +
                                std::to_string(captions.size()) + " captions");
  }
  if (tile_width_px < 32 || tile_width_px > 4096 || columns < 1) {
    throw std::invalid_argument(
        "composeMontage: tile width must be in [32, 4096] px and columns >= 1");
  }
  const int caption_px = 22;
  std::vector<cv::Mat> scaled;
  int tile_height = tile_width_px * 3 / 4;
  for (const cv::Mat& t : tiles) {
    if (t.empty()) continue;
    tile_height = std::max(tile_height, static_cast<int>(std::lround(static_cast<double>(t.rows) *
                                                                     tile_width_px / t.cols)));
  }
  const int n = static_cast<int>(tiles.size());
  const int cols = std::max(1, std::min(columns, n));
  const int rows = std::max(1, (n + cols - 1) / cols);
  cv::Mat out(rows * (tile_height + caption_px), cols * tile_width_px, CV_8UC3,
              cv::Scalar(40, 40, 40));
  for (int i = 0; i < n; ++i) {
    const int x = (i % cols) * tile_width_px;
    const int y = (i / cols) * (tile_height + caption_px);
    const cv::Mat& t = tiles[static_cast<std::size_t>(i)];
    if (t.empty() || t.type() != CV_8UC3) {
      cv::putText(out, "no image", cv::Point(x + 10, y + tile_height / 2), cv::FONT_HERSHEY_SIMPLEX,
                  0.6, cv::Scalar(200, 200, 200), 1, cv::LINE_AA);
    } else {
      const int h = std::min(tile_height, static_cast<int>(std::lround(static_cast<double>(t.rows) *
                                                                       tile_width_px / t.cols)));
      cv::Mat fit;
      cv::resize(t, fit, cv::Size(tile_width_px, std::max(1, h)), 0, 0, cv::INTER_AREA);
      fit.copyTo(out(cv::Rect(x, y, fit.cols, fit.rows)));
    }
    cv::putText(out, captions[static_cast<std::size_t>(i)],
                cv::Point(x + 4, y + tile_height + caption_px - 6), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace graspability::eval
