# Header-only vocabulary types (Status, Expected) used by every library.
add_library(activelight_base INTERFACE)
target_include_directories(activelight_base INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(activelight_base INTERFACE cxx_std_20)
