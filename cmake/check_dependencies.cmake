# Fails when a library includes what docs/architecture.md says it must not:
#   server/net  : never OpenCV, Eigen, vision/, mapping/, urdf/ or the other server libraries
#   server/api  : nlohmann only (the interfaces both sides share)
#   server/app  : never the network (server/net/), the CLI or the benchmarks
#   mapping/    : never OpenCV;  vision/, mapping/, urdf/, common/ : never server/
#   grasp/      : never OpenCV, vision/, mapping/ or server/ (urdf, Eigen, FCL, Qhull)
# Run as: cmake -DROOT=<source dir> -P check_dependencies.cmake
set(violations "")

function(check_folder folder)
  file(GLOB_RECURSE files ${ROOT}/${folder}/*.h ${ROOT}/${folder}/*.cpp)
  foreach(file ${files})
    file(STRINGS ${file} includes REGEX "^[ \t]*#[ \t]*include")
    foreach(line ${includes})
      foreach(pattern ${ARGN})
        if(line MATCHES "${pattern}")
          file(RELATIVE_PATH relative ${ROOT} ${file})
          list(APPEND violations "${relative}: ${line}")
        endif()
      endforeach()
    endforeach()
  endforeach()
  set(violations ${violations} PARENT_SCOPE)
endfunction()

set(server_others "\"server/(app|cli|bench)/")
check_folder(server/net "opencv" "[<\"]Eigen" "\"(vision|mapping|urdf)/" ${server_others})
check_folder(server/api "opencv" "[<\"]Eigen" "boost" "\"(vision|mapping|urdf|common)/"
             "\"server/(net|app|cli|bench)/")
check_folder(server/app "\"server/(net|cli|bench)/")
check_folder(mapping "opencv" "\"(vision|server)/")
check_folder(vision "\"(server|mapping)/")
check_folder(grasp "opencv" "\"(server|vision|mapping)/")
check_folder(urdf "opencv" "\"(server|vision|mapping|grasp)/")
check_folder(common "opencv" "[<\"]Eigen" "\"(server|vision|mapping|urdf|grasp)/")

if(violations)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "include rules broken (docs/architecture.md):\n  ${text}")
endif()
