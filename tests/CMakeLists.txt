find_package(GTest REQUIRED)
include(GoogleTest)

# One gtest binary per library: tests/<folder>/*.cpp (or the files given) -> <name>_test.
#   teleop_test(NAME FOLDER LABEL [RUNS_BINARY] [SOURCES a.cpp...] LIBS lib...)
# LABEL: unit (fast, no server), system (the real server on loopback, the CLI) or load
# (many clients); `ctest -L unit` picks the fast ones. RUNS_BINARY: the suite runs bh4-teleop
# (TELEOP_BINARY), so building it builds the executable too; the others build without it.
function(teleop_test name folder label)
  cmake_parse_arguments(T "RUNS_BINARY" "" "SOURCES;LIBS" ${ARGN})
  if(T_SOURCES)
    list(TRANSFORM T_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/)
  else()
    file(GLOB T_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  endif()
  add_executable(${name}_test ${T_SOURCES})
  target_link_libraries(${name}_test PRIVATE ${T_LIBS} GTest::gtest_main teleop_options)
  # The suites' own code at -O1 (the libraries they test keep the build type's flags): GCC's
  # -O3 spends most of a cold build on gtest's and Beast's templates in test files
  # (tests/net/control_test.cpp: 34 s of CPU at -O3, 23.5 s at -O1).
  if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT TELEOP_SANITIZE)
    target_compile_options(${name}_test PRIVATE -O1)
  endif()
  target_compile_definitions(${name}_test PRIVATE
    TELEOP_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(T_RUNS_BINARY)
    target_compile_definitions(${name}_test PRIVATE TELEOP_BINARY="$<TARGET_FILE:bh4-teleop>")
    if(TELEOP_TESTS_BUILD_BINARY)
      add_dependencies(${name}_test bh4-teleop)
    endif()
  endif()
  gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${label})
endfunction()

# OpenCV's threads follow OPENCV_FOR_THREADS_NUM in the suites that run the pipeline.
set(opencv_env ${CMAKE_CURRENT_SOURCE_DIR}/support/opencv_threads_environment.cpp)

teleop_test(common common unit LIBS teleop_common)
teleop_test(urdf urdf unit LIBS teleop_urdf)
teleop_test(vision vision unit LIBS teleop_vision teleop_common)
teleop_test(mapping mapping unit LIBS teleop_mapping teleop_urdf)
teleop_test(grasp grasp unit LIBS teleop_grasp teleop_urdf nlohmann_json::nlohmann_json)
teleop_test(net net unit
  SOURCES access_test.cpp auth_test.cpp control_test.cpp http_api_test.cpp http_static_test.cpp
          hub_test.cpp metrics_test.cpp net_fault_test.cpp readme_services_test.cpp
          rosbridge_protocol_test.cpp foxglove_protocol_test.cpp services_test.cpp tls_test.cpp
          ws_client_test.cpp ws_framing_test.cpp ws_session_test.cpp
  LIBS teleop_net)
teleop_test(net_load net load SOURCES ws_load_test.cpp LIBS teleop_net)
teleop_test(app app unit LIBS teleop_app)
teleop_test(system system system RUNS_BINARY LIBS teleop_app teleop_net)
teleop_test(cli cli system RUNS_BINARY LIBS teleop_cli)
teleop_test(bench bench system LIBS teleop_bench)
if(TELEOP_NET_O0)
  target_compile_options(net_test PRIVATE -O0)  # see server/net/CMakeLists.txt
endif()
foreach(target app_test system_test cli_test bench_test)
  target_sources(${target} PRIVATE ${opencv_env})
endforeach()

# cmake --install into a temporary prefix, then serve the page and the hand from there (not in
# a build that does not build the executable, the TSan one).
if(TELEOP_TESTS_BUILD_BINARY)
  add_test(NAME Install.ServesThePageAndHandFromThePrefix
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(Install.ServesThePageAndHandFromThePrefix PROPERTIES LABELS system TIMEOUT 120)
endif()
