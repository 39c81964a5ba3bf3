# web_export/: pictures and static reports of episodes and stored runs.
add_library(vorex_web_export
  map_image.cc
)
target_include_directories(vorex_web_export PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_web_export
  PUBLIC vorex_sim
  PRIVATE opencv::imgproc opencv::imgcodecs opencv::core)
