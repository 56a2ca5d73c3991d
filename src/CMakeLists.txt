# One folder per pipeline stage; every .cc in a stage folder belongs to libpanicle3d.
file(GLOB_RECURSE PANICLE3D_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/panicle3d/*.cc)
# Files named *_torch.cc include <torch/torch.h> (slow and memory-hungry): only they get torch's
# include flags, via an object library folded into libpanicle3d.
find_package(Torch REQUIRED)
set(PANICLE3D_TORCH_SOURCES ${PANICLE3D_SOURCES})
list(FILTER PANICLE3D_TORCH_SOURCES INCLUDE REGEX "_torch\\.cc$")
list(FILTER PANICLE3D_SOURCES EXCLUDE REGEX "_torch\\.cc$")
add_library(panicle3d_torch OBJECT ${PANICLE3D_TORCH_SOURCES})
target_include_directories(panicle3d_torch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(panicle3d_torch PRIVATE torch Eigen3::Eigen opencv_core fmt::fmt nlohmann_json::nlohmann_json
  TBB::tbb spdlog::spdlog)
# Likewise files named *_pcl.cc are the only ones that see PCL's headers; only the PCL
# libraries used are linked (PCL_LIBRARIES would drag in VTK, Qt and OpenNI).
find_package(PCL 1.13 REQUIRED COMPONENTS common octree kdtree segmentation)
set(PANICLE3D_PCL_SOURCES ${PANICLE3D_SOURCES})
list(FILTER PANICLE3D_PCL_SOURCES INCLUDE REGEX "_pcl\\.cc$")
list(FILTER PANICLE3D_SOURCES EXCLUDE REGEX "_pcl\\.cc$")
add_library(panicle3d_pcl OBJECT ${PANICLE3D_PCL_SOURCES})
target_include_directories(panicle3d_pcl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(panicle3d_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(panicle3d_pcl PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(panicle3d_pcl PRIVATE Eigen3::Eigen opencv_core fmt::fmt nlohmann_json::nlohmann_json)
# batch/ checksums inputs with OpenSSL's SHA-256.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(panicle3d STATIC ${PANICLE3D_SOURCES} $<TARGET_OBJECTS:panicle3d_torch> $<TARGET_OBJECTS:panicle3d_pcl>)
target_include_directories(panicle3d PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(panicle3d PUBLIC PANICLE3D_VERSION="${PROJECT_VERSION}")
target_link_libraries(panicle3d
  PUBLIC Eigen3::Eigen opencv_core fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d TBB::tbb spdlog::spdlog ${TORCH_LIBRARIES}
  pcl_common pcl_octree pcl_kdtree pcl_search pcl_segmentation OpenSSL::Crypto)
set_target_properties(panicle3d PROPERTIES OUTPUT_NAME panicle3d)
