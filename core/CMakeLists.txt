# core/: geometry, occupancy grids, map files, ray casting, inflation, A*, frontiers, metrics.
# No sockets, no DDS, no SQLite, no torch.
find_package(CGAL REQUIRED)
add_library(vorex_core
  astar.cc
  cell_grid.cc
  costmap.cc
  coverage.cc
  decision_record.cc
  frontier.cc
  grid_geometry.cc
  log_odds_map.cc
  map_registration.cc
  map_io.cc
  occupancy_grid.cc
)
target_include_directories(vorex_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_core
  PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp opencv::imgproc opencv::core opencv::imgcodecs)
# CGAL only in voronoi.cc: its target adds -frounding-math, which must not reach the hot loops
# of the other sources, so voronoi.cc is compiled on its own and its object joins vorex_core.
add_library(vorex_core_voronoi OBJECT voronoi.cc)
target_include_directories(vorex_core_voronoi PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_core_voronoi PRIVATE CGAL::CGAL Eigen3::Eigen)
target_sources(vorex_core PRIVATE $<TARGET_OBJECTS:vorex_core_voronoi>)
target_link_libraries(vorex_core PRIVATE gmp mpfr)

vorex_add_test(astar_test astar_test.cc vorex_core)
vorex_add_test(cell_grid_test cell_grid_test.cc vorex_core)
vorex_add_test(costmap_test costmap_test.cc vorex_core opencv::imgproc opencv::core)
vorex_add_test(coverage_test coverage_test.cc vorex_core)
vorex_add_test(decision_record_test decision_record_test.cc vorex_core)
vorex_add_test(frontier_test frontier_test.cc vorex_core)
vorex_add_test(grid_geometry_test grid_geometry_test.cc vorex_core)
vorex_add_test(grid_search_test grid_search_test.cc vorex_core)
vorex_add_test(log_odds_map_test log_odds_map_test.cc vorex_core)
vorex_add_test(map_io_test map_io_test.cc vorex_core)
vorex_add_test(map_registration_test map_registration_test.cc vorex_core)
vorex_add_test(plan_path_test plan_path_test.cc vorex_core)
vorex_add_test(raycast_test raycast_test.cc vorex_core)
vorex_add_test(robot_id_test robot_id_test.cc vorex_core)
vorex_add_test(thread_pool_test thread_pool_test.cc vorex_core)
vorex_add_test(voronoi_test voronoi_test.cc vorex_core)
