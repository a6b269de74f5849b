# libFuzzer targets (issue 7): tests/fuzz/<name>_fuzz.cpp -> <name>_fuzz, seeds in corpus/<name>/.
# Configure a separate build with clang: CC=clang-14 CXX=clang++-14 cmake -DTELEOP_FUZZ=ON ...
# (scripts/fuzz does it). Our libraries get coverage and ASan + UBSan; OpenCV, urdfdom,
# tinyxml and Boost's compiled parts are not instrumented.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TELEOP_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14")
endif()

set(teleop_fuzz_sanitizers address,undefined)
set(teleop_fuzz_flags -fsanitize=fuzzer-no-link,${teleop_fuzz_sanitizers} -fno-sanitize-recover=all
    -fno-omit-frame-pointer -gline-tables-only)
foreach(lib teleop_common teleop_api teleop_urdf teleop_vision teleop_mapping teleop_net teleop_app)
  target_compile_options(${lib} PRIVATE ${teleop_fuzz_flags})
endforeach()

add_library(teleop_fuzz_support STATIC fuzz_support.cpp)
target_compile_options(teleop_fuzz_support PRIVATE ${teleop_fuzz_flags})
target_link_libraries(teleop_fuzz_support PUBLIC teleop_net teleop_app PRIVATE teleop_options)
target_compile_definitions(teleop_fuzz_support PUBLIC TELEOP_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

file(GLOB teleop_fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
set(teleop_fuzz_targets "")
foreach(source ${teleop_fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${teleop_fuzz_flags})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,${teleop_fuzz_sanitizers})
  target_link_libraries(${name} PRIVATE teleop_fuzz_support teleop_options)
  list(APPEND teleop_fuzz_targets ${name})
endforeach()
add_custom_target(fuzz_targets DEPENDS ${teleop_fuzz_targets})
