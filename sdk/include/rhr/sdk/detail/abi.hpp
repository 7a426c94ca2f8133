#pragma once
// Builds the ABI tag that a plugin and the runtime must share. C++ types (std::string,
// Eigen matrices) cross the plugin boundary, so what must match is the standard library's
// ABI and Eigen's alignment -- not the compiler brand (clang with libstdc++ interoperates
// with g++). Components of the kinds whose interface passes images (cv::Mat: the kinds of
// image_kinds.def) add OpenCV's major version; the others neither carry it nor need
// OpenCV to build, and the runtime compares the OpenCV part only when both tags have it.

#include <Eigen/Core>

#define RHR_DETAIL_STR2(x) #x
#define RHR_DETAIL_STR(x) RHR_DETAIL_STR2(x)

#if defined(__GLIBCXX__)
#define RHR_DETAIL_STDLIB \
  "libstdc++" RHR_DETAIL_STR(_GLIBCXX_RELEASE) "-cxx11abi" RHR_DETAIL_STR(_GLIBCXX_USE_CXX11_ABI)
#elif defined(_LIBCPP_VERSION)
#define RHR_DETAIL_STDLIB "libc++" RHR_DETAIL_STR(_LIBCPP_ABI_VERSION)
#else
#define RHR_DETAIL_STDLIB "unknown-stdlib"
#endif

/// The tag every component carries: standard library, Eigen version and alignment.
#define RHR_ABI_TAG                                                                  \
  RHR_DETAIL_STDLIB "-eigen" RHR_DETAIL_STR(EIGEN_WORLD_VERSION) "." RHR_DETAIL_STR( \
      EIGEN_MAJOR_VERSION) "-align" RHR_DETAIL_STR(EIGEN_MAX_ALIGN_BYTES)

/// What a component of an image kind adds to RHR_ABI_TAG, and the runtime looks for.
#define RHR_DETAIL_IMAGE_ABI_MARKER "-opencv"

/// The tag of a component of an image kind: RHR_ABI_TAG and OpenCV's major version. It
/// expands where it is used, so only where OpenCV's headers are included (the image kinds'
/// interface headers include them).
#define RHR_IMAGE_ABI_TAG RHR_ABI_TAG RHR_DETAIL_IMAGE_ABI_MARKER RHR_DETAIL_STR(CV_VERSION_MAJOR)
