# activelight_media: clip I/O (MJPEG-in-AVI through FFmpeg's libraries,
# meta.json, labels.csv) per the shared clip-format contract.
# JPEG through libjpeg-turbo directly (not OpenCV's imgcodecs, see src/jpeg.cpp).
find_package(JPEG REQUIRED)
add_library(activelight_media STATIC
  src/clip_dir.cpp
  src/clip_reader.cpp
  src/clip_writer.cpp
  src/file_util.cpp
  src/jpeg.cpp
  src/labels.cpp
  src/meta.cpp)
activelight_target_defaults(activelight_media)
target_include_directories(activelight_media PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(activelight_media PUBLIC activelight_base opencv_core
  PRIVATE JPEG::JPEG PkgConfig::FFMPEG nlohmann_json::nlohmann_json)
