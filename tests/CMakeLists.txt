include(GoogleTest)
file(GLOB PANICLE3D_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(panicle3d_tests ${PANICLE3D_TEST_SOURCES})
target_link_libraries(panicle3d_tests PRIVATE panicle3d GTest::gtest_main GTest::gmock
  opencv_imgproc opencv_imgcodecs opencv_calib3d TBB::tbb)
target_compile_definitions(panicle3d_tests PRIVATE
  PANICLE3D_CLI_PATH="$<TARGET_FILE:panicle3d_cli>")
add_dependencies(panicle3d_tests panicle3d_cli)
gtest_discover_tests(panicle3d_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
