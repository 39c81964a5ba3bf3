# proto/: the wire layer. vorex.proto is the TCP protocol; framing.* is protobuf's delimited
# framing for a byte stream; convert.* turns wire messages into core types and back, checking
# every field. Depends on core/ only.
find_package(Protobuf 3.21 REQUIRED)

# protoc runs with the project root as its import path, so the schema is known as
# "proto/vorex.proto" (its path in the repository, which is what a client importing it would
# write) and the generated header is included as "proto/vorex.pb.h". CMake 3.25's
# protobuf_generate() always puts the current source dir first on the import path, which
# would name the file "vorex.proto" instead, hence the explicit rule.
set(VOREX_WIRE_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
# episode_state.proto is not on the wire: it is vorexd's checkpoint of an open episode
# (storage/SCHEMA.md, episode_checkpoints), built from the wire's types.
set(VOREX_WIRE_GEN_SRCS
  ${VOREX_WIRE_GEN_DIR}/proto/vorex.pb.cc ${VOREX_WIRE_GEN_DIR}/proto/vorex.pb.h
  ${VOREX_WIRE_GEN_DIR}/proto/episode_state.pb.cc ${VOREX_WIRE_GEN_DIR}/proto/episode_state.pb.h)
add_custom_command(
  OUTPUT ${VOREX_WIRE_GEN_SRCS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${VOREX_WIRE_GEN_DIR}
  COMMAND protobuf::protoc --proto_path=${PROJECT_SOURCE_DIR} --cpp_out=${VOREX_WIRE_GEN_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/vorex.proto ${CMAKE_CURRENT_SOURCE_DIR}/episode_state.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vorex.proto ${CMAKE_CURRENT_SOURCE_DIR}/episode_state.proto
          protobuf::protoc
  COMMENT "protoc: proto/vorex.proto proto/episode_state.proto"
  VERBATIM)

add_library(vorex_wire
  ${VOREX_WIRE_GEN_SRCS}
  convert.cc
  framing.cc
)
target_include_directories(vorex_wire PUBLIC ${PROJECT_SOURCE_DIR})
# The generated header is SYSTEM so that code including it is not warned about protoc's
# output, which we do not own; our own sources keep every warning. The generated vorex.pb.cc
# itself compiles warning-free with -Wall -Wextra -Wpedantic -Werror (protoc 3.21, GCC 12 and
# Clang 14), so it keeps the project's flags; should a later protoc bring warnings, silence
# them with set_source_files_properties(... COMPILE_OPTIONS) on that one file only.
target_include_directories(vorex_wire SYSTEM PUBLIC ${VOREX_WIRE_GEN_DIR})
target_link_libraries(vorex_wire PUBLIC protobuf::libprotobuf vorex_core)

vorex_add_test(framing_test framing_test.cc vorex_wire)
vorex_add_test(convert_test convert_test.cc vorex_wire)

# DDS (proto/dds/): the ROS 2 types and the vorex types as IDL, compiled by Cyclone DDS's idlc
# into C (vorex_dds_types); vorex_dds adds the wire <-> DDS translation, QoS and the shared
# domain handling that server/dds_transport and client/dds_link use. The generated headers are
# included as "proto/dds/vorex_msgs.h" and "proto/dds/ros2_types.h".
find_package(CycloneDDS 0.10 REQUIRED)
# Debian's cyclonedds-tools ships idlc without the CycloneDDS::idlc CMake target.
find_program(VOREX_IDLC idlc REQUIRED)
enable_language(C)
set(VOREX_DDS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen/proto/dds)
set(VOREX_DDS_IDL ros2_types vorex_msgs)
set(VOREX_DDS_GEN_SRCS)
foreach(idl ${VOREX_DDS_IDL})
  set(outputs ${VOREX_DDS_GEN_DIR}/${idl}.c ${VOREX_DDS_GEN_DIR}/${idl}.h)
  set(depends ${CMAKE_CURRENT_SOURCE_DIR}/dds/${idl}.idl)
  if(NOT idl STREQUAL "ros2_types")
    list(APPEND depends ${CMAKE_CURRENT_SOURCE_DIR}/dds/ros2_types.idl)
  endif()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${VOREX_DDS_GEN_DIR}
    # -x final: plain CDR, the extensibility ROS 2's types have (idlc's default may change).
    COMMAND ${VOREX_IDLC} -x final -I ${CMAKE_CURRENT_SOURCE_DIR}/dds -o ${VOREX_DDS_GEN_DIR}
            ${CMAKE_CURRENT_SOURCE_DIR}/dds/${idl}.idl
    DEPENDS ${depends}
    COMMENT "idlc: proto/dds/${idl}.idl"
    VERBATIM)
  list(APPEND VOREX_DDS_GEN_SRCS ${outputs})
endforeach()
# deploy/cyclonedds-loopback.xml, built in: the configuration used when none is given and
# CYCLONEDDS_URI is not set (proto/dds/participant.h).
set(VOREX_LOOPBACK_XML_FILE ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${VOREX_LOOPBACK_XML_FILE})
file(READ ${VOREX_LOOPBACK_XML_FILE} VOREX_LOOPBACK_XML)
configure_file(dds/loopback_config.h.in ${VOREX_DDS_GEN_DIR}/loopback_config.h @ONLY)

add_library(vorex_dds_types ${VOREX_DDS_GEN_SRCS})
# idlc's C is not ours to fix; keep its warnings out of -Werror builds.
target_compile_options(vorex_dds_types PRIVATE -w)
target_include_directories(vorex_dds_types SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(vorex_dds_types PUBLIC CycloneDDS::ddsc)

add_library(vorex_dds
  dds/announced_locators.c
  dds/convert.cc
  dds/participant.cc
)
target_include_directories(vorex_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_dds PUBLIC vorex_wire vorex_dds_types CycloneDDS::ddsc)
# Cyclone's DDS Security plugins, loaded at run time (Debian keeps them out of the library path).
find_file(VOREX_DDS_SECURITY_AUTH libdds_security_auth.so
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}
  NO_DEFAULT_PATH)
if(VOREX_DDS_SECURITY_AUTH)
  get_filename_component(VOREX_DDS_SECURITY_DIR ${VOREX_DDS_SECURITY_AUTH} DIRECTORY)
else()
  set(VOREX_DDS_SECURITY_DIR /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian)
endif()
target_compile_definitions(vorex_dds PRIVATE VOREX_DDS_SECURITY_DIR="${VOREX_DDS_SECURITY_DIR}")

# Protocol version 1's robot types, frozen (dds/testdata/vorex_msgs_v1.idl), for
# dds_convert_test to compare the current ones with; generated beside the others
# ("proto/dds/vorex_msgs_v1.h"), whose ros2_types.h it includes.
add_custom_command(
  OUTPUT ${VOREX_DDS_GEN_DIR}/vorex_msgs_v1.c ${VOREX_DDS_GEN_DIR}/vorex_msgs_v1.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${VOREX_DDS_GEN_DIR}
  COMMAND ${VOREX_IDLC} -x final -I ${CMAKE_CURRENT_SOURCE_DIR}/dds -o ${VOREX_DDS_GEN_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/dds/testdata/vorex_msgs_v1.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dds/testdata/vorex_msgs_v1.idl
          ${CMAKE_CURRENT_SOURCE_DIR}/dds/ros2_types.idl
  COMMENT "idlc: proto/dds/testdata/vorex_msgs_v1.idl"
  VERBATIM)
add_library(vorex_dds_types_v1 ${VOREX_DDS_GEN_DIR}/vorex_msgs_v1.c)
target_compile_options(vorex_dds_types_v1 PRIVATE -w)
target_link_libraries(vorex_dds_types_v1 PUBLIC vorex_dds_types)
vorex_add_test(dds_convert_test dds/convert_test.cc vorex_dds vorex_dds_types_v1)
vorex_add_test(dds_participant_test dds/participant_test.cc vorex_dds)
# Also checks ros2_types.idl against ROS 2's .msg files, as ros2_messages.h has them.
vorex_add_test(dds_ros2_msgs_test dds/ros2_msgs_test.cc vorex_ros2_messages)

# The one topic table for everything that leaves the server as ROS 2 data (ros2_messages.h):
# topic names, frames, ROS 2 type names, ros2msg schema texts and CDR encoders, used by the live
# view (server/foxglove_ws) and the MCAP export (web_export/) alike. Depends on core/ only.
add_library(vorex_ros2_messages ros2_messages.cc)
target_include_directories(vorex_ros2_messages PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vorex_ros2_messages PUBLIC vorex_core)
# Checks the CDR against Cyclone DDS's own serializer for the types proto/dds already has.
vorex_add_test(ros2_messages_test ros2_messages_test.cc vorex_ros2_messages vorex_dds)
