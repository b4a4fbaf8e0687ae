/// @file eigen/eigen_bank.cpp
/// @brief Eigen templates (paper §3.1, eqs. 4–6): training-grid rendering,
///        SVD, rank by contribution ratio, approximation error (eq. 12) and
///        the versioned binary bank file.

#include <graspability/eigen/eigen_bank.h>
#include <graspability/io/atomic_file.h>
#include <graspability/templates/template_bank.h>

#include "io/input_file.h"

#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace graspability {
namespace {

// ---------------------------------------------------------------------------
// Training grid and SVD.

/// Largest training matrix (pixels × states) build() accepts: 10^8 doubles = 800 MB.
constexpr double kMaxTrainingEntries = 1e8;

[[noreturn]] void throwOption(const std::string& what) {
  throw std::invalid_argument("graspability::EigenBank::build: " + what);
}

void validateOptions(const EigenBankOptions& o) {
  std::ostringstream s;
  if (!(std::isfinite(o.resolution_m) && o.resolution_m > 0)) {
    s << "resolution_m must be a positive finite number of metres, got " << o.resolution_m;
  } else if (!(std::isfinite(o.width_step_m) && o.width_step_m > 0)) {
    s << "width_step_m must be a positive finite number of metres, got " << o.width_step_m;
  } else if (!(std::isfinite(o.angle_step_rad) && o.angle_step_rad > 0)) {
    s << "angle_step_rad must be a positive finite number of radians, got " << o.angle_step_rad;
  } else if (!(std::isfinite(o.contribution_ratio) && o.contribution_ratio >= 0 &&
               o.contribution_ratio <= 1)) {
    s << "contribution_ratio must be in (0, 1] (or 0 for the default), got "
      << o.contribution_ratio;
  } else if (o.eigen_count < 0) {
    s << "eigen_count must be >= 0 (0: use the contribution ratio), got " << o.eigen_count;
  } else {
    return;
  }
  throwOption(s.str());
}

/// Uniform periodic grid covering [openingMin, openingMax] × [0, P): the steps
/// are shrunk to the nearest ones that divide the range and the period.
TrainingGrid makeTrainingGrid(const HandModel& hand, const EigenBankOptions& o) {
  TrainingGrid g;
  g.width_min_m = hand.openingMin_m();
  const double range = hand.openingMax_m() - hand.openingMin_m();
  if (range <= 1e-12) {
    g.n_widths = 1;
    g.width_step_m = o.width_step_m;
  } else {
    const double intervals = std::ceil(range / o.width_step_m - 1e-9);
    if (intervals > 1e5)
      throwOption("width_step_m " + std::to_string(o.width_step_m) + " m is too small");
    g.n_widths = static_cast<int>(intervals) + 1;
    g.width_step_m = range / (g.n_widths - 1);
  }
  g.period_rad = hand.symmetryPeriod_rad();
  const double n_angles = std::max(1.0, std::round(g.period_rad / o.angle_step_rad - 1e-9));
  if (n_angles > 1e5)
    throwOption("angle_step_rad " + std::to_string(o.angle_step_rad) + " is too small");
  // Shrink, never widen, the step: round up if rounding made it larger.
  g.n_angles = static_cast<int>(n_angles);
  if (g.period_rad / g.n_angles > o.angle_step_rad * (1 + 1e-9)) ++g.n_angles;
  g.angle_step_rad = g.period_rad / g.n_angles;
  return g;
}

EigenSet decompose(const Eigen::MatrixXd& m, double ratio, int count) {
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeThinU | Eigen::ComputeThinV);
  EigenSet out;
  out.singular_values = svd.singularValues().cast<float>();
  const int max_count = static_cast<int>(svd.singularValues().size());
  int n = count;
  if (n > max_count) {
    throwOption("eigen_count " + std::to_string(count) + " exceeds the number of singular values " +
                std::to_string(max_count) + " (min(pixels, states))");
  }
  if (n == 0) n = rankForContributionRatio(out.singular_values, ratio);
  Eigen::MatrixXd u = svd.matrixU().leftCols(n);
  Eigen::MatrixXd delta =
      svd.singularValues().head(n).asDiagonal() * svd.matrixV().leftCols(n).transpose();
  // SVD signs are arbitrary: make each eigen template sum to >= 0 (or, for
  // templates that sum to about 0, its largest-magnitude entry positive) so that
  // banks and their plots are deterministic.
  for (int i = 0; i < n; ++i) {
    const double sum = u.col(i).sum();
    Eigen::Index largest = 0;
    u.col(i).cwiseAbs().maxCoeff(&largest);
    const bool flip = std::abs(sum) > 1e-3 * u.col(i).lpNorm<1>() ? sum < 0 : u(largest, i) < 0;
    if (flip) {
      u.col(i) = -u.col(i);
      delta.row(i) = -delta.row(i);
    }
  }
  out.templates = u.cast<float>();
  out.delta = delta.cast<float>();
  return out;
}

void copyTemplate(const cv::Mat& image, Eigen::MatrixXd& m, int column) {
  const cv::Mat c = image.isContinuous() ? image : image.clone();
  m.col(column) = Eigen::Map<const Eigen::VectorXf>(c.ptr<float>(), c.rows * c.cols).cast<double>();
}

// ---------------------------------------------------------------------------
// Bank file, format version 1 (native little-endian):
//
//   0   char[8]  magic "GRSPBANK"
//   8   u32      format version (1)
//   12  u32      byte-order mark 0x01020304
//   16  u64      payload length L in bytes
//   24  L bytes  payload
//   24+L u64     FNV-1a 64 checksum of the payload
//
// Payload: u64 n + n bytes hand YAML (HandModel::toYamlString); f64
// resolution_m; i32 radius_px; grid: f64 width_min_m, f64 width_step_m, i32
// n_widths, f64 angle_step_rad, i32 n_angles, f64 period_rad; f64
// contribution_ratio; i32 requested eigen_count; then contact and collision
// sets, each: i32 pixels E, i32 count N, i32 states F, i32 singular values
// V, f32[E·N] templates (column-major), f32[N·F] delta (column-major), f32[V]
// singular values.

constexpr char kMagic[8] = {'G', 'R', 'S', 'P', 'B', 'A', 'N', 'K'};
constexpr std::uint32_t kFormatVersion = 1;
constexpr std::uint32_t kByteOrderMark = 0x01020304u;
constexpr std::size_t kHeaderBytes = 24;
constexpr std::size_t kChecksumBytes = 8;

std::uint64_t fnv1a64(const char* data, std::size_t n) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

class Writer {
 public:
  template <typename T>
  void put(T v) {
    static_assert(std::is_trivially_copyable<T>::value, "POD only");
    buffer_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void putString(const std::string& s) {
    put<std::uint64_t>(s.size());
    buffer_.append(s);
  }
  void putFloats(const float* p, std::size_t n) {
    buffer_.append(reinterpret_cast<const char*>(p), n * sizeof(float));
  }
  const std::string& bytes() const { return buffer_; }

 private:
  std::string buffer_;
};

/// Reads the payload; every length is checked against the remaining bytes
/// before anything is allocated.
class Reader {
 public:
  Reader(const std::string& path, const char* data, std::size_t size)
      : path_(path), data_(data), size_(size) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("graspability: bank file '" + path_ + "': " + what);
  }
  std::size_t remaining() const { return size_ - pos_; }

  template <typename T>
  T get(const char* field) {
    if (remaining() < sizeof(T)) fail(std::string("truncated payload while reading ") + field);
    T v;
    std::memcpy(&v, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string getString(const char* field) {
    const auto n = get<std::uint64_t>(field);
    if (n > remaining()) {
      fail(std::string(field) + " claims " + std::to_string(n) + " bytes but only " +
           std::to_string(remaining()) + " remain (truncated or corrupted)");
    }
    std::string s(data_ + pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  /// rows × cols floats, both counts already range-checked as non-negative ints.
  Eigen::MatrixXf getMatrix(int rows, int cols, const char* field) {
    const std::uint64_t n = static_cast<std::uint64_t>(rows) * static_cast<std::uint64_t>(cols);
    if (n > remaining() / sizeof(float)) {
      fail(std::string(field) + " needs " + std::to_string(n * sizeof(float)) + " bytes but only " +
           std::to_string(remaining()) + " remain (truncated or corrupted)");
    }
    Eigen::MatrixXf m(rows, cols);
    std::memcpy(m.data(), data_ + pos_, static_cast<std::size_t>(n) * sizeof(float));
    pos_ += static_cast<std::size_t>(n) * sizeof(float);
    if (!m.allFinite()) fail(std::string(field) + " holds non-finite values");
    return m;
  }

 private:
  std::string path_;
  const char* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

void writeSet(Writer& w, const EigenSet& s) {
  w.put<std::int32_t>(static_cast<std::int32_t>(s.templates.rows()));
  w.put<std::int32_t>(static_cast<std::int32_t>(s.templates.cols()));
  w.put<std::int32_t>(static_cast<std::int32_t>(s.delta.cols()));
  w.put<std::int32_t>(static_cast<std::int32_t>(s.singular_values.size()));
  w.putFloats(s.templates.data(), static_cast<std::size_t>(s.templates.size()));
  w.putFloats(s.delta.data(), static_cast<std::size_t>(s.delta.size()));
  w.putFloats(s.singular_values.data(), static_cast<std::size_t>(s.singular_values.size()));
}

EigenSet readSet(Reader& r, const char* name, int pixels, int states) {
  const std::string p(name);
  const int e = r.get<std::int32_t>((p + " pixels").c_str());
  const int n = r.get<std::int32_t>((p + " count").c_str());
  const int f = r.get<std::int32_t>((p + " states").c_str());
  const int v = r.get<std::int32_t>((p + " singular value count").c_str());
  const int max_count = std::min(pixels, states);
  if (e != pixels)
    r.fail(p + " templates have " + std::to_string(e) + " pixels, expected " +
           std::to_string(pixels));
  if (f != states)
    r.fail(p + " eigenfunctions have " + std::to_string(f) + " states, expected " +
           std::to_string(states));
  if (v != max_count)
    r.fail(p + " has " + std::to_string(v) + " singular values, expected " +
           std::to_string(max_count));
  if (n < 1 || n > max_count)
    r.fail(p + " count " + std::to_string(n) + " is outside [1, " + std::to_string(max_count) +
           "]");
  EigenSet s;
  s.templates = r.getMatrix(e, n, (p + " eigen templates").c_str());
  s.delta = r.getMatrix(n, f, (p + " eigenfunctions").c_str());
  s.singular_values = r.getMatrix(v, 1, (p + " singular values").c_str());
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------

// Default contribution ratio: 0.7 for every hand type. The paper keeps 40 %
// (parallel, 16/26 components) and 50 % (three-finger, 27/40); our anti-aliased
// templates have a faster-decaying spectrum, so the same ratios keep far fewer
// components (parallel at 2 mm: 8 contact / 17 collision at 40 %; three-finger:
// 8 / 20 at 50 %) and the approximate collision response C' then errs by up to
// ±10 cells where the exact C is 0. Measured with the default search (5 mm / 5°,
// collision tolerance 0.5 cell) at 2 mm cells, eigen-fit against the exact
// engine, eq. 13 on the best grasp (exact ties counted as equal):
//   parallel, synthetic "box" scene:  0.4 → 8 mm, 0.5 → 3.5 mm, 0.6 → 0, 0.7 → 0, 0.8 → 0
//   parallel, three box height maps:  0.7 → 0 / 3.7 / 0 mm (0.5, 0.6: up to 5 mm)
//   three-finger, three box maps:     0.5 → 0 / 0 / 4.5 mm but G inflated by ~50 %,
//                                     0.7 → 4.5 / 5.7 / 4.5 mm (one 5° step), G as exact
//   binary map B = [T >= bar] ∧ [C <= 0.5] against the exact one (IoU over all
//   states and levels of four scenes): parallel 0.4 → 0.53, 0.5 → 0.43,
//   0.6 → 0.66, 0.7 → 0.77, 0.8 → 0.86; three-finger 0.5 → 0.62, 0.7 → 0.84,
//   0.8 → 0.92.
// 0.7 is the smallest ratio that keeps the eigen-fit best grasp on the box scene
// equal to the exact one (and within one search step on the others); it keeps
// 41 / 71 components for the parallel hand and 28 / 47 for the three-finger
// hand at 2 mm cells. The paper's 0.4 / 0.5 remain available through
// EigenBankOptions::contribution_ratio (`--contribution-ratio`).
double defaultContributionRatio(HandType type) {
  switch (type) {
    case HandType::Parallel:
    case HandType::ThreeFinger:
    case HandType::Polygon:
      return 0.70;
  }
  return 0.70;
}

int rankForContributionRatio(const Eigen::VectorXf& singular_values, double ratio) {
  if (!(std::isfinite(ratio) && ratio > 0 && ratio <= 1)) {
    throw std::invalid_argument(
        "graspability::rankForContributionRatio: ratio must be in (0, 1], got " +
        std::to_string(ratio));
  }
  if (singular_values.size() == 0)
    throw std::invalid_argument("graspability::rankForContributionRatio: no singular values");
  if (!singular_values.allFinite() || (singular_values.array() < 0).any()) {
    throw std::invalid_argument(
        "graspability::rankForContributionRatio: singular values must be finite and >= 0");
  }
  const double total = singular_values.cast<double>().sum();
  if (!(total > 0))
    throw std::invalid_argument(
        "graspability::rankForContributionRatio: all singular values are zero");
  // Relative slack of 1e-9 so that ratios met exactly on paper are met in floating point.
  const double target = ratio * total * (1.0 - 1e-9);
  double cumulative = 0;
  for (int i = 0; i < singular_values.size(); ++i) {
    cumulative += singular_values[i];
    if (cumulative >= target) return i + 1;
  }
  return static_cast<int>(singular_values.size());
}

double contributionRatioOf(const Eigen::VectorXf& singular_values, int n) {
  if (n < 0 || n > singular_values.size()) {
    throw std::invalid_argument("graspability::contributionRatioOf: n = " + std::to_string(n) +
                                " is outside [0, " + std::to_string(singular_values.size()) + "]");
  }
  const double total = singular_values.cast<double>().sum();
  return total > 0 ? singular_values.head(n).cast<double>().sum() / total : 0.0;
}

Eigen::VectorXd rmsApproximationErrorCurve(const Eigen::VectorXf& singular_values, int states) {
  if (states < 1) {
    throw std::invalid_argument(
        "graspability::rmsApproximationErrorCurve: states must be >= 1, got " +
        std::to_string(states));
  }
  const int v = static_cast<int>(singular_values.size());
  Eigen::VectorXd curve(v + 1);
  double tail = 0;  // Σ_{i>n} s_i², accumulated from the smallest value up
  curve[v] = 0;
  for (int n = v - 1; n >= 0; --n) {
    tail += static_cast<double>(singular_values[n]) * singular_values[n];
    curve[n] = std::sqrt(tail / states);
  }
  return curve;
}

EigenBank EigenBank::build(const HandModel& hand, const EigenBankOptions& options,
                           const ProgressCallback& progress) {
  validateOptions(options);
  const TemplateBank templates(hand, options.resolution_m);
  EigenBank bank;
  bank.hand_ = hand;
  bank.resolution_m_ = options.resolution_m;
  bank.radius_px_ = templates.radius_px();
  bank.grid_ = makeTrainingGrid(hand, options);
  bank.requested_count_ = options.eigen_count;
  bank.contribution_ratio_ =
      options.eigen_count > 0
          ? 0.0
          : (options.contribution_ratio > 0 ? options.contribution_ratio
                                            : defaultContributionRatio(hand.type()));

  const int size = templates.size_px();
  const long long pixels = static_cast<long long>(size) * size;
  const int states = bank.grid_.states();
  if (static_cast<double>(pixels) * states > kMaxTrainingEntries) {
    throwOption("the training matrix would be " + std::to_string(pixels) + " pixels x " +
                std::to_string(states) +
                " states (above 1e8 entries); use a coarser resolution or "
                "larger training steps");
  }
  if (options.eigen_count > std::min<long long>(pixels, states)) {
    throwOption("eigen_count " + std::to_string(options.eigen_count) + " exceeds min(pixels " +
                std::to_string(pixels) + ", states " + std::to_string(states) + ")");
  }

  // Progress: one unit per rendered state, `states` units per SVD.
  const std::size_t f = static_cast<std::size_t>(states);
  const std::size_t total = 3 * f;
  if (progress) progress("bank", 0, total);
  Eigen::MatrixXd mt(pixels, states), mc(pixels, states);
  cv::Mat contact, collision;
  for (int a = 0; a < bank.grid_.n_widths; ++a) {
    for (int b = 0; b < bank.grid_.n_angles; ++b) {
      templates.render({bank.grid_.width_m(a), bank.grid_.angle_rad(b)}, contact, collision);
      const int s = a * bank.grid_.n_angles + b;
      copyTemplate(contact, mt, s);
      copyTemplate(collision, mc, s);
      if (progress) progress("bank", static_cast<std::size_t>(s) + 1, total);
    }
  }
  bank.contact_ = decompose(mt, bank.contribution_ratio_, options.eigen_count);
  if (progress) progress("bank", 2 * f, total);
  bank.collision_ = decompose(mc, bank.contribution_ratio_, options.eigen_count);
  if (progress) progress("bank", total, total);
  return bank;
}

Eigen::VectorXd EigenBank::approximationErrors(TemplateMatrix which, int n) const {
  const EigenSet& s = set(which);
  if (n < 0) n = s.count();
  if (n > s.count()) {
    throw std::invalid_argument(
        "graspability::EigenBank::approximationErrors: n = " + std::to_string(n) + " exceeds the " +
        std::to_string(s.count()) + " stored components");
  }
  const TemplateBank templates(hand_, resolution_m_);
  Eigen::VectorXd errors(grid_.states());
  cv::Mat contact, collision;
  Eigen::VectorXf m;
  for (int a = 0; a < grid_.n_widths; ++a) {
    for (int b = 0; b < grid_.n_angles; ++b) {
      templates.render({grid_.width_m(a), grid_.angle_rad(b)}, contact, collision);
      const cv::Mat h = (which == TemplateMatrix::Contact ? contact : collision).clone();
      const int state = a * grid_.n_angles + b;
      const Eigen::Map<const Eigen::VectorXf> hv(h.ptr<float>(), h.rows * h.cols);
      if (n > 0) {
        m.noalias() = s.templates.leftCols(n) * s.delta.col(state).head(n);
        errors[state] = (hv - m).cast<double>().norm();
      } else {
        errors[state] = hv.cast<double>().norm();
      }
    }
  }
  return errors;
}

void EigenBank::save(const std::string& path, NonRegularTarget non_regular) const {
  Writer w;
  w.putString(hand_.toYamlString());
  w.put<double>(resolution_m_);
  w.put<std::int32_t>(radius_px_);
  w.put<double>(grid_.width_min_m);
  w.put<double>(grid_.width_step_m);
  w.put<std::int32_t>(grid_.n_widths);
  w.put<double>(grid_.angle_step_rad);
  w.put<std::int32_t>(grid_.n_angles);
  w.put<double>(grid_.period_rad);
  w.put<double>(contribution_ratio_);
  w.put<std::int32_t>(requested_count_);
  writeSet(w, contact_);
  writeSet(w, collision_);
  const std::string& payload = w.bytes();

  const std::uint64_t length = payload.size();
  const std::uint64_t checksum = fnv1a64(payload.data(), payload.size());
  std::string file;
  file.reserve(sizeof(kMagic) + 24 + payload.size());
  file.append(kMagic, sizeof(kMagic));
  file.append(reinterpret_cast<const char*>(&kFormatVersion), sizeof(kFormatVersion));
  file.append(reinterpret_cast<const char*>(&kByteOrderMark), sizeof(kByteOrderMark));
  file.append(reinterpret_cast<const char*>(&length), sizeof(length));
  file.append(payload);
  file.append(reinterpret_cast<const char*>(&checksum), sizeof(checksum));
  writeFileAtomic(path, file, "bank file",
                  non_regular);  // all or nothing: a failed write keeps the old bank
}

EigenBank EigenBank::load(const std::string& path) {
  auto fail = [&path](const std::string& what) -> void {
    throw std::runtime_error("graspability: bank file '" + path + "': " + what);
  };
  // A regular file of at most 4 GiB (not a directory, device or pipe); names the problem.
  try {
    detail::checkRegularInput(path, "bank file", detail::kMaxBankFileBytes);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("graspability: " + std::string(e.what()));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open (missing or unreadable)");
  in.seekg(0, std::ios::end);
  const std::streamoff file_size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (file_size < 0) fail("cannot determine the file size");
  const auto size = static_cast<std::uint64_t>(file_size);

  char header[kHeaderBytes] = {};
  const std::size_t header_read =
      static_cast<std::size_t>(std::min<std::uint64_t>(size, kHeaderBytes));
  in.read(header, static_cast<std::streamsize>(header_read));
  if (static_cast<std::size_t>(in.gcount()) != header_read) fail("read error in the header");
  const std::size_t magic_read = std::min(header_read, sizeof(kMagic));
  if (std::memcmp(header, kMagic, magic_read) != 0)
    fail("not a graspability bank file (bad magic; expected \"GRSPBANK\")");
  if (header_read < kHeaderBytes)
    fail("truncated header (" + std::to_string(size) + " bytes, the header alone is " +
         std::to_string(kHeaderBytes) + ")");
  std::uint32_t version = 0, order = 0;
  std::uint64_t length = 0;
  std::memcpy(&version, header + 8, 4);
  std::memcpy(&order, header + 12, 4);
  std::memcpy(&length, header + 16, 8);
  if (order != kByteOrderMark) fail("written with a different byte order (unsupported)");
  if (version != kFormatVersion)
    fail("unsupported format version " + std::to_string(version) + " (this build reads version " +
         std::to_string(kFormatVersion) + ")");
  const std::uint64_t available = size - kHeaderBytes;
  if (length > available || available - length < kChecksumBytes) {
    fail("truncated: the header announces " + std::to_string(length) + " payload bytes plus an " +
         std::to_string(kChecksumBytes) + "-byte checksum, but only " + std::to_string(available) +
         " bytes follow");
  }
  if (available - length > kChecksumBytes)
    fail(std::to_string(available - length - kChecksumBytes) + " unexpected trailing bytes");

  std::string payload(static_cast<std::size_t>(length), '\0');
  std::uint64_t stored_checksum = 0;
  in.read(&payload[0], static_cast<std::streamsize>(length));
  in.read(reinterpret_cast<char*>(&stored_checksum), sizeof(stored_checksum));
  if (!in) fail("read error");
  if (fnv1a64(payload.data(), payload.size()) != stored_checksum)
    fail("checksum mismatch (the file is corrupted)");

  Reader r(path, payload.data(), payload.size());
  const std::string yaml = r.getString("hand");
  EigenBank bank;
  try {
    bank.hand_ = HandModel::fromYamlString(yaml, path + " (embedded hand)");
  } catch (const std::exception& e) {
    r.fail(std::string("bad embedded hand: ") + e.what());
  }
  bank.resolution_m_ = r.get<double>("resolution");
  bank.radius_px_ = r.get<std::int32_t>("template radius");
  TrainingGrid& g = bank.grid_;
  g.width_min_m = r.get<double>("grid width_min");
  g.width_step_m = r.get<double>("grid width_step");
  g.n_widths = r.get<std::int32_t>("grid n_widths");
  g.angle_step_rad = r.get<double>("grid angle_step");
  g.n_angles = r.get<std::int32_t>("grid n_angles");
  g.period_rad = r.get<double>("grid period");
  bank.contribution_ratio_ = r.get<double>("contribution ratio");
  bank.requested_count_ = r.get<std::int32_t>("eigen count");

  if (!(std::isfinite(bank.resolution_m_) && bank.resolution_m_ > 0))
    r.fail("bad resolution " + std::to_string(bank.resolution_m_));
  try {
    validateTrainingGrid(g);
  } catch (const std::exception& e) {
    r.fail(std::string("bad training grid: ") + e.what());
  }
  int expected_radius = 0;
  try {
    expected_radius = TemplateBank(bank.hand_, bank.resolution_m_).radius_px();
  } catch (const std::exception& e) {
    r.fail(std::string("bad resolution for the hand: ") + e.what());
  }
  if (bank.radius_px_ != expected_radius) {
    r.fail("template radius " + std::to_string(bank.radius_px_) +
           " px does not match the hand at " + std::to_string(bank.resolution_m_) + " m/cell (" +
           std::to_string(expected_radius) + " px)");
  }
  if (std::abs(g.period_rad - bank.hand_.symmetryPeriod_rad()) > 1e-9)
    r.fail("training period does not match the hand's symmetry period");
  if (!(std::isfinite(bank.contribution_ratio_) && bank.contribution_ratio_ >= 0 &&
        bank.contribution_ratio_ <= 1))
    r.fail("bad contribution ratio " + std::to_string(bank.contribution_ratio_));
  if (bank.requested_count_ < 0) r.fail("bad eigen count " + std::to_string(bank.requested_count_));
  const int side = 2 * bank.radius_px_ + 1;
  const int pixels = side * side;
  bank.contact_ = readSet(r, "contact", pixels, g.states());
  bank.collision_ = readSet(r, "collision", pixels, g.states());
  if (r.remaining() != 0)
    r.fail(std::to_string(r.remaining()) + " unexpected bytes at the end of the payload");
  return bank;
}

}  // namespace graspability
