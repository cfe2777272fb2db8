# activelight_net: length-prefixed Envelope framing and HMAC-SHA256 operator
# authentication (OpenSSL libcrypto).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)

add_library(activelight_net STATIC
  src/framing.cpp
  src/auth.cpp)
activelight_target_defaults(activelight_net)
target_include_directories(activelight_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(activelight_net PUBLIC activelight_base activelight_proto
  PRIVATE OpenSSL::Crypto)
