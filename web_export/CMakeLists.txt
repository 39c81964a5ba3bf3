# web_export/: pictures and static reports of episodes and stored runs.
add_library(vorex_web_export
  map_image.cc
)
target_include_directories(vorex_web_export PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_web_export
  PUBLIC vorex_sim
  PRIVATE opencv::imgproc opencv::imgcodecs opencv::core)

# The MCAP writer (from the MCAP specification); the ROS 2 messages it holds (topics, ros2msg
# texts, CDR encoders) are proto/'s topic table (vorex_ros2_messages). Debian's libzstd-dev and liblz4-dev ship pkg-config files (lz4 no CMake config).
find_package(PkgConfig REQUIRED)
pkg_check_modules(VOREX_ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(VOREX_LZ4 REQUIRED IMPORTED_TARGET liblz4)
add_library(vorex_mcap
  mcap_writer.cc
)
target_include_directories(vorex_mcap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_mcap
  PUBLIC vorex_core vorex_ros2_messages
  PRIVATE PkgConfig::VOREX_ZSTD PkgConfig::VOREX_LZ4)

vorex_add_test(mcap_writer_test mcap_writer_test.cc vorex_mcap PkgConfig::VOREX_ZSTD
  PkgConfig::VOREX_LZ4)

# The self-contained HTML report of a stored run (html_report.h): reads storage/, draws with
# SVG and an inline script, embeds the map snapshots as PNG data: URIs.
add_library(vorex_report
  html_report.cc
)
target_include_directories(vorex_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_report
  PUBLIC vorex_storage
  PRIVATE vorex_web_export nlohmann_json::nlohmann_json opencv::imgcodecs opencv::core)

vorex_add_test(html_report_test html_report_test.cc vorex_report vorex_web_export)

# One stored episode as an MCAP file (`vorex export --mcap`): the storage layer read, the MCAP
# writer and ROS 2 messages written.
add_library(vorex_mcap_export mcap_export.cc)
target_include_directories(vorex_mcap_export PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_mcap_export PUBLIC vorex_storage vorex_mcap)
vorex_add_test(mcap_export_test mcap_export_test.cc vorex_mcap_export PkgConfig::VOREX_ZSTD)
