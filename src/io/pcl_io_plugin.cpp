/// @file io/pcl_io_plugin.cpp
/// @brief The plugin libgraspability_pcl_io: PCL's PCD body decoders and its
///        PCD and PLY writers behind unmangled entry points, opened by
///        pcl_io_codecs.cpp on first use so that a run without PCD or PLY files
///        does not load pcl_io, VTK and their ~60 shared libraries.

#include "io/pcl_io_entry.h"

#include <graspability/version.h>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/pcl_config.h>

#include <istream>
#include <ostream>
#include <string>

/// What the plugin was built with: "graspability X.Y.Z, PCL A.B.C". The loader
/// uses the plugin only if it matches its own (PCL's types cross the boundary).
GRASPABILITY_PCL_IO_ENTRY const char* graspability_pcl_io_abi() {
  return "graspability " GRASPABILITY_VERSION ", PCL " PCL_VERSION_PRETTY;
}

GRASPABILITY_PCL_IO_ENTRY int graspability_pcl_io_read_ascii(std::istream& in,
                                                             pcl::PCLPointCloud2& blob) {
  pcl::PCDReader reader;
  return reader.readBodyASCII(in, blob, pcl::PCDReader::PCD_V7);
}

GRASPABILITY_PCL_IO_ENTRY int graspability_pcl_io_read_binary(const unsigned char* data,
                                                              pcl::PCLPointCloud2& blob,
                                                              bool compressed) {
  pcl::PCDReader reader;
  return reader.readBodyBinary(data, blob, pcl::PCDReader::PCD_V7, compressed, 0);
}

GRASPABILITY_PCL_IO_ENTRY int graspability_pcl_io_write_pcd_compressed(
    std::ostream& out, const pcl::PCLPointCloud2& blob, const Eigen::Vector4f& origin,
    const Eigen::Quaternionf& orientation) {
  pcl::PCDWriter writer;
  return writer.writeBinaryCompressed(out, blob, origin, orientation);
}

GRASPABILITY_PCL_IO_ENTRY int graspability_pcl_io_save_ply(const std::string& path,
                                                           const pcl::PolygonMesh& mesh) {
  return pcl::io::savePLYFileBinary(path, mesh);
}
