# The DevTools-protocol client the browser tests and bench_report drive Chromium with.
add_library(panicle3d_headless_chromium STATIC headless_chromium.cc)
target_include_directories(panicle3d_headless_chromium PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(panicle3d_headless_chromium PUBLIC nlohmann_json::nlohmann_json PRIVATE fmt::fmt OpenSSL::Crypto)
