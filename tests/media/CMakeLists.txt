# Tests for activelight_media: meta.json, labels.csv, JPEG helpers, clip
# round trips, clips written by the ffmpeg command-line tool, damaged clips.
add_executable(activelight_media_tests
  clip_meta_test.cpp
  labels_test.cpp
  jpeg_test.cpp
  clip_writer_test.cpp
  clip_reader_test.cpp
  find_clips_test.cpp)
activelight_target_defaults(activelight_media_tests)
target_include_directories(activelight_media_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(activelight_media_tests PRIVATE activelight_media opencv_imgcodecs opencv_imgproc
  GTest::gtest_main)
gtest_discover_tests(activelight_media_tests DISCOVERY_TIMEOUT 60)
