include(GoogleTest)
file(GLOB PANICLE3D_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(panicle3d_tests ${PANICLE3D_TEST_SOURCES})
# core_exif_test.cc writes tags the way other cameras do, with libexiv2 itself.
find_package(exiv2 REQUIRED CONFIG)
target_link_libraries(panicle3d_tests PRIVATE panicle3d GTest::gtest_main GTest::gmock
  opencv_imgproc opencv_imgcodecs opencv_calib3d TBB::tbb exiv2lib panicle3d_headless_chromium)
target_compile_definitions(panicle3d_tests PRIVATE
  PANICLE3D_CLI_PATH="$<TARGET_FILE:panicle3d_cli>"
  PANICLE3D_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus")
# fuzz_corpus_test.cc replays the corpus through the fuzz targets' own reader drivers.
target_include_directories(panicle3d_tests PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
add_dependencies(panicle3d_tests panicle3d_cli)
gtest_discover_tests(panicle3d_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
# reconstruct_simulated_test.cc reads SRM.ply/SSRM.ply back with PCL (a reader other than ours).
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
target_include_directories(panicle3d_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(panicle3d_tests PRIVATE pcl_io pcl_common)
# batch --slurm on a real single-node Slurm cluster the script starts (skipped, exit 77,
# where munged/slurmctld/slurmd cannot run, e.g. without root).
add_test(NAME Batch.LocalSlurmCluster
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/local_cluster_test.sh $<TARGET_FILE:panicle3d_cli>)
set_tests_properties(Batch.LocalSlurmCluster PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
# Functions in src/ and apps/ stay within 80 lines, and the scanner that says so reads its
# own test cases right.
add_test(NAME Style.FunctionSize
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-function-size.sh)
add_test(NAME Style.FunctionSizeScanner
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-function-size.sh
    --expect ${CMAKE_CURRENT_SOURCE_DIR}/function_size/cases.cc)
# Each stage includes only the stages its panicle3d_stage() call in src/CMakeLists.txt names.
add_test(NAME Layering.StageIncludes
  COMMAND ${CMAKE_COMMAND} -DSTAGE_TABLE=${PROJECT_BINARY_DIR}/panicle3d_stages.cmake
          -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/src -P ${PROJECT_SOURCE_DIR}/cmake/check_layering.cmake)
# The installed package as another project uses it: this build tree installed into a
# scratch prefix, its CLI run, tests/consumer configured and built against it with Ninja,
# then run.
find_program(PANICLE3D_NINJA NAMES ninja ninja-build)
if(NOT PANICLE3D_NINJA)
  message(FATAL_ERROR "Install.Consumer builds tests/consumer with Ninja: apt-get install ninja-build")
endif()
add_test(NAME Install.Consumer
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DVERSION=${PROJECT_VERSION}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
          -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DC_COMPILER=${CMAKE_C_COMPILER} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
          -DCXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER} -DNINJA=${PANICLE3D_NINJA}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(Install.Consumer PROPERTIES TIMEOUT 600)
if(PANICLE3D_CHECK_FORMAT)
  add_test(NAME Format.ClangFormat COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
endif()
