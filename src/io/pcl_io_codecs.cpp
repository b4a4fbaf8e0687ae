/// @file io/pcl_io_codecs.cpp
/// @brief PCL's io through the plugin libgraspability_pcl_io, opened on first
///        use (see pcl_io_codecs.h).

#include "io/pcl_io_codecs.h"

#include "io/plugin.h"

#include <graspability/version.h>

#include <pcl/pcl_config.h>

#if defined(GRASPABILITY_PCL_IO_DIRECT)
// A static graspability_io links pcl_io and pcl_io_plugin.cpp itself (there
// is no library folder to find a plugin in): the same entry points, called directly.
#include "io/pcl_io_entry.h"
#elif !defined(GRASPABILITY_PCL_IO_PLUGIN)
#error "GRASPABILITY_PCL_IO_PLUGIN (the plugin's file name) must be defined by the build"
#endif

namespace graspability::io_detail {
namespace {

using ReadAsciiFn = int (*)(std::istream&, pcl::PCLPointCloud2&);
using ReadBinaryFn = int (*)(const unsigned char*, pcl::PCLPointCloud2&, bool);
using WritePcdFn = int (*)(std::ostream&, const pcl::PCLPointCloud2&, const Eigen::Vector4f&,
                           const Eigen::Quaternionf&);
using SavePlyFn = int (*)(const std::string&, const pcl::PolygonMesh&);

struct Codecs {
  ReadAsciiFn read_ascii = nullptr;
  ReadBinaryFn read_binary = nullptr;
  WritePcdFn write_pcd = nullptr;
  SavePlyFn save_ply = nullptr;
};

Codecs load() {
#if defined(GRASPABILITY_PCL_IO_DIRECT)
  return Codecs{&graspability_pcl_io_read_ascii, &graspability_pcl_io_read_binary,
                &graspability_pcl_io_write_pcd_compressed, &graspability_pcl_io_save_ply};
#else
  // PCL's types cross the boundary: the plugin must be this build's (the
  // same graspability and PCL versions).
  const Plugin plugin(PluginSpec{GRASPABILITY_PCL_IO_PLUGIN, "graspability_pcl_io_abi",
                                 "graspability " GRASPABILITY_VERSION ", PCL " PCL_VERSION_PRETTY,
                                 "graspability's PCL io", "to read and write PCD and PLY files"});
  Codecs c;
  c.read_ascii = plugin.function<ReadAsciiFn>("graspability_pcl_io_read_ascii");
  c.read_binary = plugin.function<ReadBinaryFn>("graspability_pcl_io_read_binary");
  c.write_pcd = plugin.function<WritePcdFn>("graspability_pcl_io_write_pcd_compressed");
  c.save_ply = plugin.function<SavePlyFn>("graspability_pcl_io_save_ply");
  return c;
#endif
}

const Codecs& codecs() {
  static const Codecs c = load();  // thread-safe; a failed load is retried on the next call
  return c;
}

}  // namespace

int readPcdBodyAscii(std::istream& in, pcl::PCLPointCloud2& blob) {
  return codecs().read_ascii(in, blob);
}

int readPcdBodyBinary(const unsigned char* data, pcl::PCLPointCloud2& blob, bool compressed) {
  return codecs().read_binary(data, blob, compressed);
}

int writePcdBinaryCompressed(std::ostream& out, const pcl::PCLPointCloud2& blob,
                             const Eigen::Vector4f& origin, const Eigen::Quaternionf& orientation) {
  return codecs().write_pcd(out, blob, origin, orientation);
}

int savePlyBinary(const std::string& path, const pcl::PolygonMesh& mesh) {
  return codecs().save_ply(path, mesh);
}

void requirePclIo() { codecs(); }

}  // namespace graspability::io_detail
