# Checks that each stage includes only its own headers and those of the stages it declares
# (panicle3d_stage(... STAGES ...) in src/CMakeLists.txt, written to STAGE_TABLE at configure
# time). Every offending include is reported with its file and the stages allowed there.
#   cmake -DSTAGE_TABLE=<build>/panicle3d_stages.cmake -DSOURCE_DIR=<repo>/src -P check_layering.cmake
cmake_minimum_required(VERSION 3.25)
foreach(var STAGE_TABLE SOURCE_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_layering.cmake needs -D${var}=...")
  endif()
endforeach()
include(${STAGE_TABLE})

set(violations 0)
set(checked 0)
foreach(stage IN LISTS PANICLE3D_STAGES)
  set(allowed ${stage} ${PANICLE3D_STAGE_USES_${stage}})
  list(JOIN allowed ", " allowed_text)
  file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/panicle3d/${stage}/*.h ${SOURCE_DIR}/panicle3d/${stage}/*.cc)
  list(SORT files)
  foreach(file IN LISTS files)
    math(EXPR checked "${checked} + 1")
    file(STRINGS ${SOURCE_DIR}/${file} includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]panicle3d/")
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*[<\"]panicle3d/([^/\">]*).*$" "\\1" used "${line}")
      if(NOT used IN_LIST allowed)
        string(STRIP "${line}" line)
        message(NOTICE "src/${file}: ${line}: stage ${stage} may include only ${allowed_text} "
                       "(its STAGES in src/CMakeLists.txt)")
        math(EXPR violations "${violations} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()

if(violations GREATER 0)
  message(FATAL_ERROR "${violations} include(s) break the stage layering")
endif()
message(STATUS "stage layering: ${checked} files checked, each includes only its own and its declared stages")
