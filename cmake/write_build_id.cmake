# Run at build time (cmake -P, from common/CMakeLists.txt): writes OUT with
# the project version and the checkout's commit (git describe; "-dirty" when
# the working tree differs from it; "unknown" without git), and only when it
# changed, so a build after a commit recompiles one file.
execute_process(COMMAND git -C "${SOURCE_DIR}" describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE id ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR id STREQUAL "")
  set(id "unknown")
endif()
set(content "// Generated at build time by cmake/write_build_id.cmake.\n#define I2A_BUILD_ID \"${VERSION}+${id}\"\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL content)
  file(WRITE "${OUT}" "${content}")
endif()
