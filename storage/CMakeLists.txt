# storage/: the SQLite database of runs, episodes, robots, decisions, step metrics, map
# snapshots and checkpoints. Depends on core/ only; no sockets, no torch.
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)  # map snapshots are stored zlib-compressed

add_library(vorex_storage
  map_codec.cc
  observation_recorder.cc
  owner_lock.cc
  run_store.cc
  schema.cc
  sha256.cc
  sqlite.cc
)
target_include_directories(vorex_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_storage
  PUBLIC vorex_core
  PRIVATE SQLite::SQLite3 ZLIB::ZLIB nlohmann_json::nlohmann_json)

vorex_add_test(storage_test storage_test.cc vorex_storage)
vorex_add_test(map_codec_test map_codec_test.cc vorex_storage)
vorex_add_test(observation_recorder_test observation_recorder_test.cc vorex_storage)
