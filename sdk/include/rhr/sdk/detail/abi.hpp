#pragma once
// Builds the ABI tag that a plugin and the runtime must share. C++ types (std::string,
// Eigen matrices, cv::Mat) cross the plugin boundary, so what must match is the standard
// library's ABI, Eigen's alignment and OpenCV's major version -- not the compiler brand
// (clang with libstdc++ interoperates with g++).

#include <Eigen/Core>
#include <opencv2/core/version.hpp>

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

#define RHR_ABI_TAG                                                                  \
  RHR_DETAIL_STDLIB "-eigen" RHR_DETAIL_STR(EIGEN_WORLD_VERSION) "." RHR_DETAIL_STR( \
      EIGEN_MAJOR_VERSION) "-align" RHR_DETAIL_STR(EIGEN_MAX_ALIGN_BYTES) "-openc"   \
                                                                          "v" RHR_DETAIL_STR(CV_VERSION_MAJOR)
