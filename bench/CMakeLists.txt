file(GLOB PANICLE3D_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(src ${PANICLE3D_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE panicle3d benchmark::benchmark TBB::tbb CLI11::CLI11 opencv_imgproc
    panicle3d_headless_chromium)
endforeach()
