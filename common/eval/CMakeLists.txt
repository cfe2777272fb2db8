# activelight_evaluation: scoring per the clip-format spec, the Chapter 5
# tables (text and JSON) and the per-frame CSV. Independent of the detectors.
add_library(activelight_evaluation STATIC
  src/frames_csv.cpp
  src/report.cpp
  src/report_groups.cpp
  src/scoring.cpp)
activelight_target_defaults(activelight_evaluation)
target_include_directories(activelight_evaluation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(activelight_evaluation PUBLIC activelight_base activelight_media
  PRIVATE nlohmann_json::nlohmann_json)
