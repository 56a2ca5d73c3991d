file(GLOB PANICLE3D_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(panicle3d_cli ${PANICLE3D_APP_SOURCES})
set_target_properties(panicle3d_cli PROPERTIES OUTPUT_NAME panicle3d RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(panicle3d_cli PRIVATE panicle3d CLI11::CLI11 spdlog::spdlog TBB::tbb)
