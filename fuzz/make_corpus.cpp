// Writes the seed corpus of the fuzz targets (fuzz/corpus/<target>/) with the
// project's own code, so that every seed is small, valid and reproducible:
//   fuzz_make_corpus <source dir> <output dir>
// The shipped hands/*.yaml, a tiny bank of a tiny hand at a coarse resolution
// (as a file and as its bare payload, see fuzz_bank_load.cpp), a tiny
// rendered scene as ascii / binary / binary_compressed PCD, tiny .npy arrays
// of every supported dtype and header version, a tiny 16-bit PNG and the same
// image as 16-bit and float TIFFs.
#include <graspability/eigen/eigen_bank.h>
#include <graspability/hand/hand_model.h>
#include <graspability/synthetic/synthetic.h>

#include <pcl/io/pcd_io.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace gr = graspability;

namespace {

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeAll(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

/// A .npy file: magic, version, little-endian header length, padded dict, data.
std::string npy(int major, const std::string& descr, int rows, int cols, const std::string& data,
                bool trailing_one = false) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" +
                     std::to_string(rows) + ", " + std::to_string(cols) +
                     (trailing_one ? ", 1" : "") + "), }";
  const std::size_t preamble = major == 1 ? 10 : 12;
  while ((preamble + dict.size() + 1) % 64 != 0) dict += ' ';
  dict += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  const std::uint32_t len = static_cast<std::uint32_t>(dict.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>((len >> 8) & 0xff);
  if (major != 1) {
    out += static_cast<char>((len >> 16) & 0xff);
    out += static_cast<char>((len >> 24) & 0xff);
  }
  return out + dict + data;
}

template <typename T>
std::string bytesOf(const std::vector<T>& values, bool big_endian = false) {
  std::string out(values.size() * sizeof(T), '\0');
  std::memcpy(out.data(), values.data(), out.size());
  if (big_endian) {
    for (std::size_t i = 0; i < values.size(); ++i)
      std::reverse(out.begin() + static_cast<std::ptrdiff_t>(i * sizeof(T)),
                   out.begin() + static_cast<std::ptrdiff_t>((i + 1) * sizeof(T)));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s <source dir> <output dir>\n", argv[0]);
    return 2;
  }
  try {
    const fs::path src = argv[1], out = argv[2];
    for (const char* t :
         {"fuzz_hand_yaml", "fuzz_bank_load", "fuzz_pcd", "fuzz_depth_npy", "fuzz_depth_png"})
      fs::create_directories(out / t);

    // Hand files: the shipped ones, as they are.
    for (const auto& entry : fs::directory_iterator(src / "hands")) {
      if (entry.path().extension() == ".yaml")
        writeAll(out / "fuzz_hand_yaml" / entry.path().filename(), readAll(entry.path()));
    }

    // Bank: a 4 mm-finger parallel hand at 4 mm per cell, 30° / 4 mm grid.
    const gr::HandModel tiny = gr::HandModel::parallel(0.004, 0.006, 0.004, 0.012, 0.010);
    gr::EigenBankOptions options;
    options.resolution_m = 0.004;
    options.width_step_m = 0.004;
    options.angle_step_rad = 30.0 * 3.14159265358979323846 / 180.0;
    options.eigen_count = 3;
    const fs::path bank_file = out / "fuzz_bank_load" / "tiny_parallel.bank";
    gr::EigenBank::build(tiny, options).save(bank_file.string());
    const std::string bank = readAll(bank_file);
    writeAll(out / "fuzz_bank_load" / "tiny_parallel.payload", bank.substr(24, bank.size() - 32));
    const gr::HandModel tiny3 = gr::HandModel::threeFinger(0.004, 0.004, 0.006, 0.010, 0.010);
    options.eigen_count = 0;
    options.contribution_ratio = 0.5;
    const fs::path bank3 = out / "fuzz_bank_load" / "tiny_three_finger.bank";
    gr::EigenBank::build(tiny3, options).save(bank3.string());
    const std::string b3 = readAll(bank3);
    fs::remove(bank3);
    writeAll(out / "fuzz_bank_load" / "tiny_three_finger.payload", b3.substr(24, b3.size() - 32));

    // PCD: the box scene through an 8 × 6 camera (NaN where the ray misses nothing).
    gr::SyntheticScene scene = gr::makeNamedScene("box", 1);
    scene.camera.width = 8;
    scene.camera.height = 6;
    scene.camera.fx = scene.camera.fy = 8.0;
    scene.camera.cx = 3.5;
    scene.camera.cy = 2.5;
    auto cloud = gr::renderScene(scene, 1);
    (*cloud)[0].x = (*cloud)[0].y = (*cloud)[0].z = std::numeric_limits<float>::quiet_NaN();
    pcl::PCDWriter writer;
    const fs::path pcd = out / "fuzz_pcd";
    if (writer.writeASCII((pcd / "box_8x6_ascii.pcd").string(), *cloud) != 0 ||
        writer.writeBinary((pcd / "box_8x6_binary.pcd").string(), *cloud) != 0 ||
        writer.writeBinaryCompressed((pcd / "box_8x6_compressed.pcd").string(), *cloud) != 0)
      throw std::runtime_error("cannot write the PCD seeds");

    // .npy: every dtype, both byte orders, header versions 1 and 2, (H, W, 1).
    const fs::path n = out / "fuzz_depth_npy";
    writeAll(n / "f4_2x3.npy",
             npy(1, "<f4", 2, 3, bytesOf<float>({0.8f, 0.81f, 0.f, 0.79f, -1.f, 0.8f})));
    writeAll(n / "f8_be_2x2.npy", npy(1, ">f8", 2, 2, bytesOf<double>({0.5, 0.6, 0.7, 0.0}, true)));
    writeAll(n / "u2_3x2_v2.npy",
             npy(2, "<u2", 3, 2, bytesOf<std::uint16_t>({800, 0, 801, 802, 65535, 1})));
    writeAll(n / "f4_2x2x1.npy", npy(1, "<f4", 2, 2, bytesOf<float>({1.f, 2.f, 3.f, 4.f}), true));

    // PNG: 16-bit depth in millimetres with a hole.
    cv::Mat png(3, 4, CV_16UC1);
    for (int r = 0; r < png.rows; ++r)
      for (int c = 0; c < png.cols; ++c)
        png.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(800 + 7 * r + c);
    png.at<std::uint16_t>(1, 2) = 0;
    if (!cv::imwrite((out / "fuzz_depth_png" / "depth_mm_4x3.png").string(), png))
      throw std::runtime_error("cannot write the PNG seed");
    // TIFF (the depth loader detects the format from the content, so the PNG
    // target reaches the TIFF header check too): the same 16-bit image (LZW,
    // OpenCV's default) and a float image in metres.
    cv::Mat metres;
    png.convertTo(metres, CV_32F, 0.001);
    if (!cv::imwrite((out / "fuzz_depth_png" / "depth_mm_4x3.tiff").string(), png) ||
        !cv::imwrite((out / "fuzz_depth_png" / "depth_m_4x3_float.tiff").string(), metres))
      throw std::runtime_error("cannot write the TIFF seeds");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_corpus: error: %s\n", e.what());
    return 1;
  }
}
