#pragma once
/// @file io/pcl_io_codecs.h
/// @brief Private: PCL's io (the PCD body decoders, the PCD and PLY writers),
///        loaded on first use.
///
/// libpcl_io pulls in VTK, OpenNI and some 60 other shared libraries:
/// loading and relocating them takes about 35 ms of a 55 ms process start
/// of `graspability` when it links them (2-core AMD EPYC). So graspability_io does
/// not link it; the calls go through a small plugin, libgraspability_pcl_io
/// (pcl_io_plugin.cpp), opened by io/plugin.h the first time a PCD file is
/// read or written or a PLY file written: a run on a depth image (.npy, PNG,
/// TIFF) never loads it. The plugin is used only if it reports the graspability
/// and PCL versions of this build (pcl::PCLPointCloud2 and pcl::PolygonMesh
/// cross the boundary); otherwise, or when it cannot be found, the functions
/// throw std::runtime_error naming it. A static graspability_io
/// (GRASPABILITY_PCL_IO_DIRECT) links pcl_io and calls it directly.

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <istream>
#include <ostream>
#include <string>

namespace graspability::io_detail {

/// pcl::PCDReader().readBodyASCII(in, blob, PCD_V7): the points of an ascii
/// body into `blob`, laid out beforehand (fields, width, height, point_step).
int readPcdBodyAscii(std::istream& in, pcl::PCLPointCloud2& blob);

/// pcl::PCDReader().readBodyBinary(data, blob, PCD_V7, compressed, 0).
int readPcdBodyBinary(const unsigned char* data, pcl::PCLPointCloud2& blob, bool compressed);

/// pcl::PCDWriter().writeBinaryCompressed(out, blob, origin, orientation).
int writePcdBinaryCompressed(std::ostream& out, const pcl::PCLPointCloud2& blob,
                             const Eigen::Vector4f& origin, const Eigen::Quaternionf& orientation);

/// pcl::io::savePLYFileBinary(path, mesh).
int savePlyBinary(const std::string& path, const pcl::PolygonMesh& mesh);

/// Loads the plugin now (a no-op once loaded), so that a missing one is
/// reported before a long computation rather than at its end.
/// @throws std::runtime_error naming the plugin and every path tried.
void requirePclIo();

}  // namespace graspability::io_detail
