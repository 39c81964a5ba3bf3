# Integration tests: they cross layers or start processes.
vorex_add_integration_test(episode_test episode_test.cc vorex_sim vorex_server)
vorex_add_integration_test(cli_test cli_test.cc nlohmann_json::nlohmann_json)
add_dependencies(cli_test vorex vorexd)
target_compile_definitions(cli_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
target_include_directories(cli_test PRIVATE ${PROJECT_SOURCE_DIR})
vorex_add_integration_test(episode_png_test episode_png_test.cc vorex_web_export vorex_server
  opencv::imgcodecs opencv::core)
vorex_add_integration_test(vorexd_test vorexd_test.cc vorex_connect vorex_storage
  nlohmann_json::nlohmann_json)
add_dependencies(vorexd_test vorex vorexd)
target_compile_definitions(vorexd_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(tls_test tls_test.cc vorex_connect nlohmann_json::nlohmann_json)
add_dependencies(tls_test vorex vorexd)
target_compile_definitions(tls_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(dds_security_test dds_security_test.cc vorex_dds
  nlohmann_json::nlohmann_json)
add_dependencies(dds_security_test vorex vorexd)
target_compile_definitions(dds_security_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(operator_test operator_test.cc vorex_connect vorex_storage
  nlohmann_json::nlohmann_json)
add_dependencies(operator_test vorex vorexd)
target_compile_definitions(operator_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(storage_process_test storage_process_test.cc vorex_storage
  nlohmann_json::nlohmann_json)
add_dependencies(storage_process_test vorex vorexd)
target_compile_definitions(storage_process_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(soak_test soak_test.cc vorex_connect vorex_sim)
add_dependencies(soak_test vorexd)
target_compile_definitions(soak_test PRIVATE VOREXD="$<TARGET_FILE:vorexd>")
# vorex_dds_types_v1: protocol version 1's frozen types, for a robot built against them.
vorex_add_integration_test(dds_transport_test dds_transport_test.cc vorex_dds_transport vorex_dds_link
  vorex_dds_types_v1)
target_compile_definitions(dds_transport_test PRIVATE
  VOREX_CYCLONE_LOOPBACK="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")
vorex_add_integration_test(dds_loopback_test dds_loopback_test.cc vorex_dds_transport vorex_daemon
  vorex_dds_link)
target_compile_definitions(dds_loopback_test PRIVATE
  VOREX_CYCLONE_LOOPBACK="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")
vorex_add_integration_test(vorexd_dds_ros2_test vorexd_dds_ros2_test.cc vorex_dds vorex_wire)
add_dependencies(vorexd_dds_ros2_test vorexd)
target_compile_definitions(vorexd_dds_ros2_test PRIVATE VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(rep117_map_test rep117_map_test.cc vorex_dds_transport vorex_daemon)
target_compile_definitions(rep117_map_test PRIVATE
  VOREX_CYCLONE_LOOPBACK="${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")

# Trains vrmatd3 from scratch on a small world (about a minute in Release). Links torch, so it is
# labelled "torch" and stays out of the sanitizer build.
add_executable(learning_test learning_test.cc)
target_link_libraries(learning_test PRIVATE vorex_training GTest::gtest_main)
gtest_discover_tests(learning_test DISCOVERY_TIMEOUT 120
  PROPERTIES LABELS "torch;integration" TIMEOUT 600)

# Interoperability tests against independent readers (npm), label "interop".
add_subdirectory(interop)
add_subdirectory(browser)
add_subdirectory(interop_ws)
vorex_add_integration_test(vorexd_dds_operator_test vorexd_dds_operator_test.cc vorex_connect
  vorex_dds vorex_wire)
add_dependencies(vorexd_dds_operator_test vorexd)
target_compile_definitions(vorexd_dds_operator_test PRIVATE VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(fleet_membership_test fleet_membership_test.cc vorex_connect
  vorex_storage nlohmann_json::nlohmann_json)
add_dependencies(fleet_membership_test vorex vorexd)
target_compile_definitions(fleet_membership_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(registration_test registration_test.cc vorex_server vorex_sim vorex_storage vorex_core)
vorex_add_integration_test(resume_test resume_test.cc vorex_storage nlohmann_json::nlohmann_json)
add_dependencies(resume_test vorex vorexd)
target_compile_definitions(resume_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(large_fleet_test large_fleet_test.cc vorex_storage
  nlohmann_json::nlohmann_json)
add_dependencies(large_fleet_test vorex vorexd)
target_compile_definitions(large_fleet_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
vorex_add_integration_test(unknown_start_test unknown_start_test.cc vorex_connect
  nlohmann_json::nlohmann_json)
add_dependencies(unknown_start_test vorex vorexd)
target_compile_definitions(unknown_start_test PRIVATE VOREX_CLI="$<TARGET_FILE:vorex>"
  VOREXD="$<TARGET_FILE:vorexd>")
