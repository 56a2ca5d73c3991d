# One folder per pipeline stage; every .cc in a stage folder belongs to libpanicle3d.
file(GLOB_RECURSE PANICLE3D_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/panicle3d/*.cc)
add_library(panicle3d STATIC ${PANICLE3D_SOURCES})
target_include_directories(panicle3d PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(panicle3d PUBLIC PANICLE3D_VERSION="${PROJECT_VERSION}")
target_link_libraries(panicle3d
  PUBLIC Eigen3::Eigen opencv_core fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d TBB::tbb spdlog::spdlog)
set_target_properties(panicle3d PROPERTIES OUTPUT_NAME panicle3d)
