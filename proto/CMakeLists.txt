# Generated C++ for the wire schema (activelight.proto).
add_library(activelight_proto STATIC activelight.proto)
protobuf_generate(TARGET activelight_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(activelight_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(activelight_proto PUBLIC protobuf::libprotobuf)
target_compile_features(activelight_proto PUBLIC cxx_std_20)
set_target_properties(activelight_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
