# core/: geometry, occupancy grids, map files, ray casting, inflation, A*, frontiers, metrics.
# No sockets, no DDS, no SQLite, no torch.
find_package(CGAL REQUIRED)
add_library(vorex_core
  astar.cc
  costmap.cc
  coverage.cc
  frontier.cc
  grid_geometry.cc
  log_odds_map.cc
  map_io.cc
  occupancy_grid.cc
  voronoi.cc
)
target_include_directories(vorex_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_core
  PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp opencv::imgproc opencv::core opencv::imgcodecs)
# CGAL (header-only; GMP/MPFR) only in voronoi.cc.
target_link_libraries(vorex_core PRIVATE CGAL::CGAL)

vorex_add_test(astar_test astar_test.cc vorex_core)
vorex_add_test(costmap_test costmap_test.cc vorex_core)
vorex_add_test(coverage_test coverage_test.cc vorex_core)
vorex_add_test(frontier_test frontier_test.cc vorex_core)
vorex_add_test(grid_geometry_test grid_geometry_test.cc vorex_core)
vorex_add_test(log_odds_map_test log_odds_map_test.cc vorex_core)
vorex_add_test(map_io_test map_io_test.cc vorex_core)
vorex_add_test(raycast_test raycast_test.cc vorex_core)
vorex_add_test(voronoi_test voronoi_test.cc vorex_core)
