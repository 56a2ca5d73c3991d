# libFuzzer targets for the file readers (PANICLE3D_FUZZ=ON, clang only). Only the core
# sources those readers need are compiled, instrumented, so no torch or PCL is involved.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PANICLE3D_FUZZ needs clang's libFuzzer: configure with "
                      "-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz does)")
endif()

set(PANICLE3D_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(core ${PROJECT_SOURCE_DIR}/src/panicle3d/core)
find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
find_package(exiv2 REQUIRED CONFIG)
add_library(panicle3d_fuzz_core STATIC
  ${core}/atomic_file.cc ${core}/camera.cc ${core}/ply.cc ${core}/rig.cc ${core}/rig_io.cc ${core}/yaml_subset.cc
  ${core}/timestamps.cc ${core}/voxel_grid.cc ${core}/options.cc ${core}/interrupt.cc
  ${core}/image_io.cc ${core}/jpeg_decode.cc ${core}/png_decode.cc ${core}/exif.cc)
target_include_directories(panicle3d_fuzz_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_options(panicle3d_fuzz_core PUBLIC ${PANICLE3D_FUZZ_SANITIZERS} PRIVATE -fsanitize=fuzzer-no-link)
target_link_libraries(panicle3d_fuzz_core PUBLIC Eigen3::Eigen opencv_core fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE opencv_imgcodecs opencv_imgproc JPEG::JPEG PNG::PNG exiv2lib)

foreach(target ply camera_yml rig_yml timestamps jpeg)
  add_executable(fuzz_${target} fuzz_${target}.cc)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer ${PANICLE3D_FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${target} PRIVATE panicle3d_fuzz_core)
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()
