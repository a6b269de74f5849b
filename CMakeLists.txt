cmake_minimum_required(VERSION 3.22)
project(bh4_teleop LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TELEOP_WERROR "Treat warnings as errors" ON)
option(TELEOP_BUILD_TESTS "Build the tests" ON)
option(TELEOP_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
option(TELEOP_NET_O0
  "Compile the Beast-heavy network library and its tests at -O0 (the ASan build: 2.4x faster)" OFF)
option(TELEOP_TESTS_BUILD_BINARY
  "Suites that run bh4-teleop build it first (OFF, the TSan build: those tests skip without it)" ON)
set(TELEOP_SANITIZE "" CACHE STRING "Sanitizers: empty, address,undefined or thread")

# Project-wide warning and sanitizer flags, applied to our targets only.
add_library(teleop_options INTERFACE)
target_compile_options(teleop_options INTERFACE -Wall -Wextra)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false -Wrestrict positives inside std::string at -O3 (GCC bug 105329).
  target_compile_options(teleop_options INTERFACE -Wno-restrict)
endif()
if(TELEOP_WERROR)
  target_compile_options(teleop_options INTERFACE -Werror)
endif()
if(TELEOP_SANITIZE)
  target_compile_options(teleop_options INTERFACE -fsanitize=${TELEOP_SANITIZE} -fno-omit-frame-pointer)
  target_link_options(teleop_options INTERFACE -fsanitize=${TELEOP_SANITIZE})
  if(TELEOP_SANITIZE MATCHES "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # Asio's fenced blocks use std::atomic_thread_fence, which TSan does not model; GCC
    # warns about each use (-Wtsan). Asio's own locking is what TSan checks.
    target_compile_options(teleop_options INTERFACE -Wno-tsan)
  endif()
  if(TELEOP_SANITIZE MATCHES "undefined")
    # Undefined behaviour fails the test that triggers it instead of printing and going on.
    target_compile_options(teleop_options INTERFACE -fno-sanitize-recover=undefined)
  endif()
endif()

include(GNUInstallDirs)
# Every program in build/bin, its data in build/share/bh4-teleop: the install tree's layout,
# so the binary finds its page and hand relative to itself in both (common/data_paths.h).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR})
set(teleop_build_data ${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_DATADIR}/bh4-teleop)
file(MAKE_DIRECTORY ${teleop_build_data})
foreach(folder web urdf)
  if(NOT EXISTS ${teleop_build_data}/${folder})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${folder} ${teleop_build_data}/${folder} SYMBOLIC)
  endif()
endforeach()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio objdetect)
find_package(Boost 1.81 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(urdfdom REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL 3 REQUIRED)
find_package(Qhull REQUIRED)
find_package(fcl REQUIRED)

add_subdirectory(common)
add_subdirectory(urdf)
add_subdirectory(vision)
add_subdirectory(mapping)
add_subdirectory(grasp)
add_subdirectory(server)

# The dependency rules of docs/architecture.md, checked on every build.
add_custom_target(check_dependencies ALL
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_dependencies.cmake
  COMMENT "Checking the include rules between libraries")

# cmake --install build --prefix P: P/bin/bh4-teleop, its page and hand in P/share/bh4-teleop.
set(teleop_share ${CMAKE_INSTALL_DATADIR}/bh4-teleop)
install(DIRECTORY web/ DESTINATION ${teleop_share}/web
  PATTERN node_modules EXCLUDE PATTERN package.json EXCLUDE PATTERN package-lock.json EXCLUDE)
foreach(package three urdf-loader uplot)
  install(DIRECTORY web/node_modules/${package} DESTINATION ${teleop_share}/web/node_modules
    OPTIONAL)
endforeach()
install(DIRECTORY urdf/ DESTINATION ${teleop_share}/urdf FILES_MATCHING
  PATTERN "*.urdf" PATTERN "*.stl" PATTERN "*.STL" PATTERN "*.dae" PATTERN "*.obj"
  PATTERN "*.glb" PATTERN "*.gltf")

if(TELEOP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(TELEOP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
