# One static library per pipeline stage folder (panicle3d_<stage>, panicle3d::<stage>);
# every .cc in a stage folder belongs to its library. The panicle3d_stage() calls below are
# the one statement of the layering: a stage links only the stages it names after STAGES,
# which must be declared before it (so the graph has no cycles), and the test
# Layering.StageIncludes (cmake/check_layering.cmake) fails on any
# `#include "panicle3d/<stage>/..."` of a stage not named there.

# Files named *_torch.cc include <torch/torch.h> (slow and memory-hungry to compile): only they get torch's
# include flags, via an object library folded into their stage's library.
find_package(Torch REQUIRED)
# Likewise files named *_pcl.cc are the only ones that see PCL's headers; only the PCL
# libraries used are linked (PCL_LIBRARIES would drag in VTK, Qt and OpenNI). The
# components are kept in a variable because the package config finds the same ones.
set(PANICLE3D_PCL_COMPONENTS common octree kdtree segmentation surface)
set(PANICLE3D_PCL_LIBRARIES pcl_common pcl_octree pcl_kdtree pcl_search pcl_segmentation pcl_surface)
find_package(PCL 1.13 REQUIRED COMPONENTS ${PANICLE3D_PCL_COMPONENTS})
# core/ checksums inputs with OpenSSL's SHA-256, and decodes JPEGs and PNGs with libjpeg
# and libpng themselves, to see their corrupt-data warnings and errors (core/jpeg_decode.h,
# core/png_decode.h).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
# core/ reads and writes EXIF capture times with libexiv2 (core/exif.h).
find_package(exiv2 REQUIRED CONFIG)

set(torch_link_only ${TORCH_LIBRARIES})
list(TRANSFORM torch_link_only REPLACE "^(.+)$" "$<LINK_ONLY:\\1>")
set(pcl_link_only ${PANICLE3D_PCL_LIBRARIES})
list(TRANSFORM pcl_link_only REPLACE "^(.+)$" "$<LINK_ONLY:\\1>")

set(PANICLE3D_STAGES "")

# panicle3d_stage(<stage> [STAGES <stage>...] [PUBLIC <lib>...] [PRIVATE <lib>...])
# Builds src/panicle3d/<stage>/ into panicle3d_<stage>, linked publicly to the STAGES it
# uses and to the PUBLIC libraries its headers need, privately to the rest.
function(panicle3d_stage stage)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "STAGES;PUBLIC;PRIVATE")
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "panicle3d_stage(${stage}): unexpected ${arg_UNPARSED_ARGUMENTS}")
  endif()
  foreach(used IN LISTS arg_STAGES)
    if(NOT TARGET panicle3d_${used})
      message(FATAL_ERROR "panicle3d_stage(${stage}): stage ${used} must be declared before the stages using it")
    endif()
  endforeach()
  set(dir ${CMAKE_CURRENT_SOURCE_DIR}/panicle3d/${stage})
  if(NOT IS_DIRECTORY ${dir})
    message(FATAL_ERROR "panicle3d_stage(${stage}): no folder ${dir}")
  endif()
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*.cc)
  file(GLOB_RECURSE headers CONFIGURE_DEPENDS ${dir}/*.h)
  set(torch_sources ${sources})
  list(FILTER torch_sources INCLUDE REGEX "_torch\\.cc$")
  set(pcl_sources ${sources})
  list(FILTER pcl_sources INCLUDE REGEX "_pcl\\.cc$")
  list(FILTER sources EXCLUDE REGEX "_(torch|pcl)\\.cc$")
  list(TRANSFORM arg_STAGES PREPEND panicle3d_ OUTPUT_VARIABLE stage_targets)

  set(target panicle3d_${stage})
  add_library(${target} STATIC ${sources})
  add_library(panicle3d::${stage} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${stage})
  # The header set puts src/ on the include path here and <prefix>/include once installed.
  target_sources(${target} PUBLIC FILE_SET HEADERS BASE_DIRS ${CMAKE_CURRENT_SOURCE_DIR} FILES ${headers})
  target_link_libraries(${target} PUBLIC ${stage_targets} ${arg_PUBLIC} PRIVATE ${arg_PRIVATE})

  # The object libraries take the stage's own usage requirements (include paths,
  # definitions) and add torch's or PCL's; their objects join the stage's library, which
  # links torch or PCL with $<LINK_ONLY:...> so that its other files get none of their
  # include paths and definitions.
  if(torch_sources)
    add_library(${target}_torch OBJECT ${torch_sources})
    target_link_libraries(${target}_torch PRIVATE torch ${stage_targets} ${arg_PUBLIC} ${arg_PRIVATE})
    target_include_directories(${target}_torch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_sources(${target} PRIVATE $<TARGET_OBJECTS:${target}_torch>)
    target_link_libraries(${target} PRIVATE ${torch_link_only})
  endif()
  if(pcl_sources)
    add_library(${target}_pcl OBJECT ${pcl_sources})
    target_link_libraries(${target}_pcl PRIVATE ${stage_targets} ${arg_PUBLIC} ${arg_PRIVATE})
    target_include_directories(${target}_pcl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_include_directories(${target}_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_compile_definitions(${target}_pcl PRIVATE ${PCL_DEFINITIONS})
    target_sources(${target} PRIVATE $<TARGET_OBJECTS:${target}_pcl>)
    target_link_libraries(${target} PRIVATE ${pcl_link_only})
  endif()

  set(PANICLE3D_STAGES ${PANICLE3D_STAGES} ${stage} PARENT_SCOPE)
  set(PANICLE3D_STAGE_USES_${stage} ${arg_STAGES} PARENT_SCOPE)
endfunction()

panicle3d_stage(core
  PUBLIC Eigen3::Eigen opencv_core fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc opencv_imgcodecs TBB::tbb OpenSSL::Crypto JPEG::JPEG PNG::PNG exiv2lib)
panicle3d_stage(simulation STAGES core PRIVATE TBB::tbb)
panicle3d_stage(calibration STAGES core PRIVATE opencv_imgproc opencv_calib3d TBB::tbb)
panicle3d_stage(silhouette STAGES core PRIVATE opencv_imgproc TBB::tbb)
panicle3d_stage(segmentation2d STAGES core silhouette PRIVATE opencv_imgproc TBB::tbb)
panicle3d_stage(carving STAGES core PRIVATE opencv_imgproc TBB::tbb)
panicle3d_stage(surface STAGES core carving PRIVATE TBB::tbb)
panicle3d_stage(segmentation3d STAGES core carving surface PRIVATE TBB::tbb)
panicle3d_stage(traits STAGES core carving segmentation3d PRIVATE TBB::tbb)
panicle3d_stage(evaluation STAGES core traits PRIVATE TBB::tbb)
panicle3d_stage(report STAGES core traits PRIVATE opencv_imgproc TBB::tbb OpenSSL::Crypto)
panicle3d_stage(pipeline STAGES core silhouette segmentation2d carving surface segmentation3d traits report
  PRIVATE opencv_imgproc TBB::tbb)
panicle3d_stage(batch STAGES core pipeline traits report)

# The reports inline three.js (Debian's libjs-three, installed by scripts/install-deps.sh)
# and their own glue, so that report.html opens from disk with no network.
set(PANICLE3D_THREE_JS_DIR /usr/share/javascript/three CACHE PATH "three.js as Debian's libjs-three installs it")
set(report_assets
  three.min.js=${PANICLE3D_THREE_JS_DIR}/three.min.js
  OrbitControls.js=${PANICLE3D_THREE_JS_DIR}/examples/js/controls/OrbitControls.js
  plant_report.js=${CMAKE_CURRENT_SOURCE_DIR}/panicle3d/report/assets/plant_report.js
  batch_report.js=${CMAKE_CURRENT_SOURCE_DIR}/panicle3d/report/assets/batch_report.js
  report.css=${CMAKE_CURRENT_SOURCE_DIR}/panicle3d/report/assets/report.css)
foreach(pair IN LISTS report_assets)
  string(REGEX REPLACE "^[^=]*=" "" path "${pair}")
  if(NOT EXISTS "${path}")
    message(FATAL_ERROR "${path} is missing: run scripts/install-deps.sh (it installs libjs-three), or set PANICLE3D_THREE_JS_DIR")
  endif()
  list(APPEND report_asset_files "${path}")
endforeach()
set(report_assets_cc ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cc)
add_custom_command(OUTPUT ${report_assets_cc}
  COMMAND ${CMAKE_COMMAND} "-DOUTPUT=${report_assets_cc}" "-DASSETS=${report_assets}"
    -P ${PROJECT_SOURCE_DIR}/cmake/embed_report_assets.cmake
  DEPENDS ${report_asset_files} ${PROJECT_SOURCE_DIR}/cmake/embed_report_assets.cmake
  COMMENT "Embedding the report's three.js and glue" VERBATIM)
target_sources(panicle3d_report PRIVATE ${report_assets_cc})

# The header sets already give consumers with CMake 3.23 or newer the installed include
# path; this gives it to older ones too.
target_include_directories(panicle3d_core INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Reports (run, reconstruct, simulate, batch manifests) and the CLI print the version.
target_compile_definitions(panicle3d_core PUBLIC PANICLE3D_VERSION="${PROJECT_VERSION}")

# A folder under src/panicle3d/ that is not a stage would be silently left out.
file(GLOB stage_folders LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/panicle3d
  CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/panicle3d/*)
foreach(entry IN LISTS stage_folders)
  if(NOT entry IN_LIST PANICLE3D_STAGES)
    message(FATAL_ERROR "src/panicle3d/${entry} is not a stage: declare it with panicle3d_stage() in src/CMakeLists.txt")
  endif()
endforeach()

# A library built with the sanitizers needs their runtimes wherever it is linked,
# including projects that use the installed package.
if(PANICLE3D_SANITIZE)
  target_link_options(panicle3d_core INTERFACE -fsanitize=address,undefined)
endif()

# The stage table as the layering check reads it.
set(table "set(PANICLE3D_STAGES \"${PANICLE3D_STAGES}\")\n")
foreach(stage IN LISTS PANICLE3D_STAGES)
  string(APPEND table "set(PANICLE3D_STAGE_USES_${stage} \"${PANICLE3D_STAGE_USES_${stage}}\")\n")
endforeach()
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/panicle3d_stages.cmake CONTENT "${table}")

# The umbrella apps/, tests/, bench/ and installed consumers link: every stage.
list(TRANSFORM PANICLE3D_STAGES PREPEND panicle3d_ OUTPUT_VARIABLE PANICLE3D_STAGE_TARGETS)
add_library(panicle3d INTERFACE)
add_library(panicle3d::panicle3d ALIAS panicle3d)
target_link_libraries(panicle3d INTERFACE ${PANICLE3D_STAGE_TARGETS})

# The package: static libraries, headers under include/panicle3d/<stage>/, and
# lib/cmake/panicle3d/ for find_package(panicle3d).
install(TARGETS panicle3d ${PANICLE3D_STAGE_TARGETS} EXPORT panicle3dTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  FILE_SET HEADERS DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(PANICLE3D_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/panicle3d)
install(EXPORT panicle3dTargets NAMESPACE panicle3d:: DESTINATION ${PANICLE3D_CMAKE_DIR})
include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/panicle3dConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/panicle3dConfig.cmake INSTALL_DESTINATION ${PANICLE3D_CMAKE_DIR})
# Before 1.0 a minor version may change the interface.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/panicle3dConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/panicle3dConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/panicle3dConfigVersion.cmake
  DESTINATION ${PANICLE3D_CMAKE_DIR})
