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
set(VOREX_WIRE_GEN_SRCS ${VOREX_WIRE_GEN_DIR}/proto/vorex.pb.cc ${VOREX_WIRE_GEN_DIR}/proto/vorex.pb.h)
add_custom_command(
  OUTPUT ${VOREX_WIRE_GEN_SRCS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${VOREX_WIRE_GEN_DIR}
  COMMAND protobuf::protoc --proto_path=${PROJECT_SOURCE_DIR} --cpp_out=${VOREX_WIRE_GEN_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/vorex.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vorex.proto protobuf::protoc
  COMMENT "protoc: proto/vorex.proto"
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
