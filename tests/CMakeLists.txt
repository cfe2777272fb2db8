# GoogleTest suites, one folder per component, plus integration tests that
# start the real binaries (tests/integration).
set(ACTIVELIGHT_TEST_COMPONENTS base net media sim vision lattice eval agent console integration fuzz)
foreach(component IN LISTS ACTIVELIGHT_TEST_COMPONENTS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
