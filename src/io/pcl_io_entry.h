#pragma once
/// @file io/pcl_io_entry.h
/// @brief Private: the unmangled entry points of the plugin
///        libgraspability_pcl_io (pcl_io_plugin.cpp), declared once for the
///        plugin's definitions and for a static graspability_io, which calls
///        them directly (pcl_io_codecs.cpp; GRASPABILITY_PCL_IO_DIRECT). A
///        shared graspability_io looks them up by these names with dlsym().

#include <pcl/PCLPointCloud2.h>
#include <pcl/PolygonMesh.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <istream>
#include <ostream>
#include <string>

#if defined(GRASPABILITY_PCL_IO_DIRECT)
// Compiled into the static library: no export attribute (the symbols follow
// the visibility of whatever links the archive).
#define GRASPABILITY_PCL_IO_ENTRY extern "C"
#else
#define GRASPABILITY_PCL_IO_ENTRY extern "C" __attribute__((visibility("default")))
#endif

/// "graspability X.Y.Z, PCL A.B.C": what the plugin was built with.
GRASPABILITY_PCL_IO_ENTRY const char* graspability_pcl_io_abi();
GRASPABILITY_PCL_IO_ENTRY int graspability_pcl_io_read_ascii(std::istream& in,
                                                             pcl::PCLPointCloud2& blob);
GRASPABILITY_PCL_IO_ENTRY int graspability_pcl_io_read_binary(const unsigned char* data,
                                                              pcl::PCLPointCloud2& blob,
                                                              bool compressed);
GRASPABILITY_PCL_IO_ENTRY int graspability_pcl_io_write_pcd_compressed(
    std::ostream& out, const pcl::PCLPointCloud2& blob, const Eigen::Vector4f& origin,
    const Eigen::Quaternionf& orientation);
GRASPABILITY_PCL_IO_ENTRY int graspability_pcl_io_save_ply(const std::string& path,
                                                           const pcl::PolygonMesh& mesh);
