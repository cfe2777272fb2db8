# Google Benchmark programs (speed is measured here, never asserted in tests).
file(GLOB ACTIVELIGHT_BENCH_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS ACTIVELIGHT_BENCH_DIRS)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
