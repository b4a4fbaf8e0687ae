#pragma once
/// @file detail/precompile.h
/// @brief Internal: whether the templates on PointT (the projection and the
///        PCL class) are compiled in the user's code or taken precompiled from
///        the library. No PCL header here.
///
/// PCL's own switch counts as ours, as in PCL: defining PCL_NO_PRECOMPILE or
/// GRASPABILITY_NO_PRECOMPILE before the first graspability include makes the
/// headers include their impl/*.hpp, so any point type with x, y, z works.
/// Otherwise the library's instantiations for the point types of
/// detail/point_types.h are used (extern templates) and another point type is
/// a compile-time error that names the fix.

#if defined(GRASPABILITY_NO_PRECOMPILE) || defined(PCL_NO_PRECOMPILE)
#define GRASPABILITY_DETAIL_HEADER_ONLY 1
#else
#define GRASPABILITY_DETAIL_HEADER_ONLY 0
#endif
