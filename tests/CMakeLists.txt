find_package(GTest REQUIRED)
include(GoogleTest)

# One gtest binary per module: tests/<module>/*.cpp -> <module>_test.
function(teleop_module_test module)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${module}_test ${sources})
  target_link_libraries(${module}_test PRIVATE ${ARGN} GTest::gtest_main teleop_options)
  target_compile_definitions(${module}_test PRIVATE
    TELEOP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(module STREQUAL "server")
    target_compile_definitions(${module}_test PRIVATE TELEOP_BINARY="$<TARGET_FILE:bh4-teleop>")
    add_dependencies(${module}_test bh4-teleop)
  endif()
  gtest_discover_tests(${module}_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

teleop_module_test(urdf teleop_urdf)
teleop_module_test(vision teleop_vision)
teleop_module_test(mapping teleop_mapping teleop_urdf)
teleop_module_test(server teleop_server)
