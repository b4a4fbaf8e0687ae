// `graspability bank build|info|plot`: eigen-template banks (paper §3.1–3.2).
//
//   graspability bank build --hand H.yaml [--resolution-mm R] [--width-step-mm S]
//                           [--angle-step-deg A] [--contribution-ratio R | --eigen-count N]
//                           --out FILE
//   graspability bank info FILE
//   graspability bank plot FILE --out DIR   (eigen-template montages, Figs. 4/5;
//                                            spectrum and eq. 12 error, Figs. 8/9)

#include "commands.h"
#include "progress.h"

#include <graspability/eigen/eigen_bank.h>
#include <graspability/eigen/eigenfunction.h>
#include <graspability/hand/hand_model.h>
#include <graspability/io/atomic_file.h>
#include <graspability/io/io.h>
#include <graspability/templates/template_bank.h>

#include "detail/angles.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace graspability::cli {
namespace {

const char* matrixName(TemplateMatrix which) {
  return which == TemplateMatrix::Contact ? "contact" : "collision";
}

std::string fmt(const char* format, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, v);
  return buffer;
}

// ---------------------------------------------------------------------------
// build

struct BuildArgs {
  std::string hand_path, out;
  double resolution_mm = 2.0;
  double width_step_mm = 5.0;
  double angle_step_deg = 5.0;
  double contribution_ratio = 0.0;
  int eigen_count = 0;
};

void runBuild(const BuildArgs& a, const GlobalOptions& global) {
  checkOutputPath(a.out, "bank file");  // before the build, not after it
  const HandModel hand = loadHandArgument(a.hand_path);
  EigenBankOptions o;
  o.resolution_m = a.resolution_mm * 1e-3;
  o.width_step_m = a.width_step_mm * 1e-3;
  o.angle_step_rad = a.angle_step_deg * detail::kPi / 180.0;
  o.contribution_ratio = a.contribution_ratio;
  o.eigen_count = a.eigen_count;
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  ProgressLine progress(std::cerr, ProgressLine::stderrWanted(global.quiet));
  const ProgressCallback line = progress.callback();
  // Stage times from the progress milestones: the build reports done = F
  // when the F training templates are rendered, 2F after the contact SVD and
  // 3F after the collision SVD (eigen_bank.h).
  double stage_end_s[3] = {0, 0, 0};
  const ProgressCallback report = [&](const char* stage, std::size_t done, std::size_t total) {
    if (total > 0 && done > 0 && done % (total / 3) == 0 && done / (total / 3) <= 3) {
      stage_end_s[done / (total / 3) - 1] =
          std::chrono::duration<double>(Clock::now() - t0).count();
    }
    if (line) line(stage, done, total);
  };
  const EigenBank bank = EigenBank::build(hand, o, report);
  progress.clear();
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  bank.save(a.out);
  if (!global.quiet) {
    std::cerr << "graspability: bank " << a.out << ": " << hand.typeName() << " hand, "
              << bank.grid().states() << " states, " << bank.contact().count() << " contact / "
              << bank.collision().count() << " collision eigen templates";
    if (global.verbose) std::cerr << " (built in " << fmt("%.2f", seconds) << " s)";
    std::cerr << "\n";
  }
  if (global.verbose) {
    std::cerr << "graspability: stage times (s)\n"
              << "  render_templates: " << fmt("%.4f", stage_end_s[0]) << "\n"
              << "  svd_contact: " << fmt("%.4f", stage_end_s[1] - stage_end_s[0]) << "\n"
              << "  svd_collision: " << fmt("%.4f", stage_end_s[2] - stage_end_s[1]) << "\n"
              << "  save: "
              << fmt("%.4f", std::chrono::duration<double>(Clock::now() - t0).count() - seconds)
              << "\n";
  }
}

// ---------------------------------------------------------------------------
// info

/// RMS over the cell midpoints of the training grid of |δ_model − Uᵀ H| (the
/// eigenfunction error, truncation excluded), H rendered directly.
double midpointError(const EigenBank& bank, TemplateMatrix which, const EigenfunctionModel& model) {
  const TemplateBank templates(bank.hand(), bank.resolution_m());
  const TrainingGrid& g = bank.grid();
  const EigenSet& s = bank.set(which);
  double sum = 0;
  int n = 0;
  Eigen::VectorXf delta;
  cv::Mat contact, collision;
  const int widths = std::max(1, g.n_widths - 1);
  for (int a = 0; a < widths; ++a) {
    for (int b = 0; b < g.n_angles; ++b) {
      const double d = g.n_widths > 1 ? g.width_m(a) + 0.5 * g.width_step_m : g.width_min_m;
      const double t = g.angle_rad(b) + 0.5 * g.angle_step_rad;
      templates.render({d, t}, contact, collision);
      const cv::Mat h = (which == TemplateMatrix::Contact ? contact : collision).clone();
      const Eigen::Map<const Eigen::VectorXf> hv(h.ptr<float>(), h.rows * h.cols);
      model.evaluate(d, t, delta);
      sum += (delta - s.templates.transpose() * hv).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum / n);
}

void runInfo(const std::string& path) {
  const EigenBank bank = EigenBank::load(path);
  const TrainingGrid& g = bank.grid();
  std::ostringstream out;
  out << "bank: " << path << "\n";
  out << "hand: " << bank.hand().typeName() << "\n";
  std::istringstream yaml(bank.hand().toYamlString());
  for (std::string line; std::getline(yaml, line);) out << "  " << line << "\n";
  out << "resolution: " << bank.resolution_m() * 1e3 << " mm/cell, templates " << bank.size_px()
      << " x " << bank.size_px() << " px (radius " << bank.radius_px() << ")\n";
  out << "training grid: " << g.n_widths << " widths " << g.width_min_m * 1e3 << "-"
      << g.widthMax_m() * 1e3 << " mm by " << fmt("%.3g", g.width_step_m * 1e3) << " mm x "
      << g.n_angles << " angles 0-" << fmt("%.4g", g.period_rad * 180 / detail::kPi) << " deg by "
      << fmt("%.3g", g.angle_step_rad * 180 / detail::kPi) << " deg = " << g.states()
      << " states\n";
  if (bank.requestedEigenCount() > 0) {
    out << "ranks: explicit eigen count " << bank.requestedEigenCount() << "\n";
  } else {
    out << "ranks: cumulative contribution ratio " << bank.contributionRatio() << "\n";
  }
  int j = kAutoFitOrder, k = kAutoFitOrder;
  resolveFitOrders(g, j, k);
  for (TemplateMatrix which : {TemplateMatrix::Contact, TemplateMatrix::Collision}) {
    const EigenSet& s = bank.set(which);
    out << matrixName(which) << ": " << s.count() << " eigen templates of "
        << s.singular_values.size() << " (contribution "
        << fmt("%.1f", 100 * contributionRatioOf(s.singular_values, s.count())) << " %)\n";
    out << "  singular values:";
    for (int i = 0; i < std::min<int>(12, static_cast<int>(s.singular_values.size())); ++i)
      out << " " << fmt("%.4g", s.singular_values[i]);
    out << (s.singular_values.size() > 12 ? " ...\n" : "\n");
    const Eigen::VectorXd e = bank.approximationErrors(which);
    out << "  approximation error (eq. 12, cells of area) over the training templates: mean "
        << fmt("%.3f", e.mean()) << ", max " << fmt("%.3f", e.maxCoeff()) << ", RMS "
        << fmt("%.3f", std::sqrt(e.squaredNorm() / e.size())) << "\n";
    double rms = 0;
    const auto grid_model = makeEigenfunctionModel(EigenfunctionKind::Grid, s.delta, g);
    const auto bilinear = makeEigenfunctionModel(EigenfunctionKind::Bilinear, s.delta, g);
    const auto fit = makeEigenfunctionModel(EigenfunctionKind::Continuous, s.delta, g, j, k, &rms);
    out << "  eigenfunction models: residual on the training grid: grid 0, bilinear 0, continuous "
           "(J = "
        << j << ", K = " << k << ") RMS " << fmt("%.4f", rms) << "\n";
    out << "  eigenfunction error at the grid's cell midpoints (RMS |delta - U^T H|, cells): grid "
        << fmt("%.3f", midpointError(bank, which, *grid_model)) << ", bilinear "
        << fmt("%.3f", midpointError(bank, which, *bilinear)) << ", continuous "
        << fmt("%.3f", midpointError(bank, which, *fit)) << "\n";
  }
  std::cout << out.str();
}

// ---------------------------------------------------------------------------
// plot

/// Blue (negative) – white (0) – red (positive) colour table for applyColorMap.
cv::Mat divergingLut() {
  cv::Mat lut(256, 1, CV_8UC3);
  for (int i = 0; i < 256; ++i) {
    const double x = (i - 127.5) / 127.5;  // −1 .. 1
    const double a = std::abs(x);
    const auto fade = static_cast<uchar>(std::lround(255 * (1 - a)));
    // BGR
    lut.at<cv::Vec3b>(i) = x < 0 ? cv::Vec3b(255, fade, fade) : cv::Vec3b(fade, fade, 255);
  }
  return lut;
}

/// Montage of the first `count` eigen templates, each scaled to ±max|u_i|.
cv::Mat montage(const EigenBank& bank, TemplateMatrix which, int count) {
  const EigenSet& s = bank.set(which);
  const int n = std::min(count, s.count());
  const int side = bank.size_px();
  const int scale = std::max(1, 128 / side);
  const int tile = side * scale, label = 18, gap = 6;
  const int columns = std::min(n, 4);
  const int rows = (n + columns - 1) / columns;
  cv::Mat canvas(rows * (tile + label + gap) + gap, columns * (tile + gap) + gap, CV_8UC3,
                 cv::Scalar(255, 255, 255));
  const cv::Mat lut = divergingLut();
  for (int i = 0; i < n; ++i) {
    const cv::Mat u(side, side, CV_32FC1, const_cast<float*>(s.templates.col(i).data()));
    const double peak = std::max(1e-12, cv::norm(u, cv::NORM_INF));
    cv::Mat grey, colour, big;
    u.convertTo(grey, CV_8U, 127.5 / peak, 127.5);
    cv::applyColorMap(grey, colour, lut);
    cv::resize(colour, big, cv::Size(tile, tile), 0, 0, cv::INTER_NEAREST);
    const int x = gap + (i % columns) * (tile + gap);
    const int y = gap + (i / columns) * (tile + label + gap);
    big.copyTo(canvas(cv::Rect(x, y + label, tile, tile)));
    cv::rectangle(canvas, cv::Rect(x, y + label, tile, tile), cv::Scalar(160, 160, 160), 1);
    cv::putText(
        canvas,
        std::string(which == TemplateMatrix::Contact ? "u_t" : "u_c") + std::to_string(i + 1),
        cv::Point(x + 2, y + label - 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
        cv::LINE_AA);
  }
  return canvas;
}

/// Singular values (left axis, blue) and the RMS eq. 12 error (right axis, red)
/// against the number of components, with the kept rank marked (Figs. 8/9).
cv::Mat spectrumPlot(const EigenBank& bank, TemplateMatrix which) {
  const EigenSet& s = bank.set(which);
  const int v = static_cast<int>(s.singular_values.size());
  const Eigen::VectorXd error = rmsApproximationErrorCurve(s.singular_values, bank.grid().states());
  const int width = 900, height = 520, left = 80, right = 80, top = 50, bottom = 60;
  const int pw = width - left - right, ph = height - top - bottom;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const double s_max = std::max(1e-12, static_cast<double>(s.singular_values[0]));
  const double e_max = std::max(1e-12, error[0]);
  auto px = [&](double n) {
    return left + static_cast<int>(std::lround(pw * (n - 1) / std::max(1, v - 1)));
  };
  auto py = [&](double value, double max) {
    return top + ph - static_cast<int>(std::lround(ph * value / max));
  };
  const cv::Scalar black(0, 0, 0), grey(200, 200, 200), blue(200, 60, 0), red(0, 0, 210);
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  for (int t = 0; t <= 5; ++t) {  // horizontal grid and both y axes' labels
    const int y = top + ph - ph * t / 5;
    cv::line(img, {left, y}, {left + pw, y}, grey, 1);
    cv::putText(img, fmt("%.3g", s_max * t / 5), {8, y + 4}, font, 0.4, blue, 1, cv::LINE_AA);
    cv::putText(img, fmt("%.3g", e_max * t / 5), {left + pw + 8, y + 4}, font, 0.4, red, 1,
                cv::LINE_AA);
  }
  for (int t = 0; t <= 6; ++t) {  // x axis labels
    const int n = 1 + (v - 1) * t / 6;
    cv::line(img, {px(n), top + ph}, {px(n), top + ph + 5}, black, 1);
    cv::putText(img, std::to_string(n), {px(n) - 10, top + ph + 20}, font, 0.4, black, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, cv::Rect(left, top, pw, ph), black, 1);
  for (int i = 1; i < v; ++i) {
    cv::line(img, {px(i), py(s.singular_values[i - 1], s_max)},
             {px(i + 1), py(s.singular_values[i], s_max)}, blue, 2, cv::LINE_AA);
    cv::line(img, {px(i), py(error[i], e_max)}, {px(i + 1), py(error[i + 1], e_max)}, red, 2,
             cv::LINE_AA);
  }
  const int n = s.count();
  for (int y = top; y < top + ph; y += 10) cv::line(img, {px(n), y}, {px(n), y + 5}, black, 1);
  cv::putText(img,
              "N = " + std::to_string(n) + " (" +
                  fmt("%.0f", 100 * contributionRatioOf(s.singular_values, n)) + " %)",
              {px(n) + 6, top + 18}, font, 0.5, black, 1, cv::LINE_AA);
  cv::putText(img,
              std::string(which == TemplateMatrix::Contact ? "contact" : "collision") +
                  " templates: " + bank.hand().typeName() + " hand, " +
                  fmt("%.3g", bank.resolution_m() * 1e3) + " mm cells, " +
                  std::to_string(bank.grid().states()) + " states",
              {left, 30}, font, 0.55, black, 1, cv::LINE_AA);
  cv::putText(img, "number of components", {left + pw / 2 - 80, height - 15}, font, 0.5, black, 1,
              cv::LINE_AA);
  cv::putText(img, "singular value", {left + pw - 330, top + 40}, font, 0.45, blue, 1, cv::LINE_AA);
  cv::putText(img, "RMS approximation error (eq. 12), cells", {left + pw - 330, top + 60}, font,
              0.45, red, 1, cv::LINE_AA);
  return img;
}

void runPlot(const std::string& path, const std::string& dir, int count,
             const GlobalOptions& global) {
  const EigenBank bank = EigenBank::load(path);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error("cannot create the output directory '" + dir + "': " + ec.message());
  for (TemplateMatrix which : {TemplateMatrix::Contact, TemplateMatrix::Collision}) {
    const std::string name = matrixName(which);
    const std::string templates_png =
        (std::filesystem::path(dir) / ("eigen_templates_" + name + ".png")).string();
    const std::string spectrum_png =
        (std::filesystem::path(dir) / ("spectrum_" + name + ".png")).string();
    writeImage(templates_png, montage(bank, which, count));
    writeImage(spectrum_png, spectrumPlot(bank, which));
    if (!global.quiet)
      std::cerr << "graspability: wrote " << templates_png << " and " << spectrum_png << "\n";
  }
}

}  // namespace

void addBankCommand(CLI::App& app, const GlobalOptions& global) {
  const GlobalOptions* g = &global;
  CLI::App* bank = app.add_subcommand("bank", "Build, inspect and plot eigen-template banks");
  bank->require_subcommand(1);

  auto b = std::make_shared<BuildArgs>();
  CLI::App* build = bank->add_subcommand("build",
                                         "Render a hand's training templates, decompose them by "
                                         "SVD and write a bank file");
  build->add_option("--hand", b->hand_path, "Hand file (YAML) or a shipped hand's name")
      ->required()
      ->type_name("FILE.yaml");
  build
      ->add_option("--resolution-mm", b->resolution_mm,
                   "Template cell size, mm (must match detect's)")
      ->check(CLI::Range(0.05, 50.0))
      ->capture_default_str();
  build->add_option("--width-step-mm", b->width_step_mm, "Training grid step in opening width, mm")
      ->check(CLI::Range(0.1, 100.0))
      ->capture_default_str();
  build->add_option("--angle-step-deg", b->angle_step_deg, "Training grid step in angle, degrees")
      ->check(CLI::Range(0.1, 180.0))
      ->capture_default_str();
  CLI::Option* ratio = build
                           ->add_option("--contribution-ratio", b->contribution_ratio,
                                        "Keep the smallest N with sum(s_i, i<=N) / sum(s_i) >= R "
                                        "(default: the hand type's default)")
                           ->check(CLI::Range(1e-6, 1.0));
  CLI::Option* count =
      build
          ->add_option("--eigen-count", b->eigen_count, "Keep exactly N eigen templates per matrix")
          ->check(CLI::Range(1, 1000000));
  ratio->excludes(count);
  build->add_option("--out", b->out, "Bank file to write")->required()->type_name("FILE");
  build->callback([b, g] { runBuild(*b, *g); });

  auto info_path = std::make_shared<std::string>();
  CLI::App* info =
      bank->add_subcommand("info", "Print a bank's hand, grid, ranks, spectrum and errors");
  info->add_option("file", *info_path, "Bank file")->required()->type_name("FILE");
  info->callback([info_path] { runInfo(*info_path); });

  struct PlotArgs {
    std::string file, out;
    int count = 16;
  };
  auto p = std::make_shared<PlotArgs>();
  CLI::App* plot = bank->add_subcommand("plot",
                                        "Write PNGs of the eigen templates and of the spectrum "
                                        "with the approximation error");
  plot->add_option("file", p->file, "Bank file")->required()->type_name("FILE");
  plot->add_option("--out", p->out, "Output directory")->required()->type_name("DIR");
  plot->add_option("--count", p->count, "Eigen templates per montage")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  plot->callback([p, g] { runPlot(p->file, p->out, p->count, *g); });
}

}  // namespace graspability::cli
