# Project-wide compile options, applied through the i2a_warnings interface
# target so that third-party code (Eigen, OpenCV headers) is not affected.
add_library(i2a_warnings INTERFACE)
target_compile_options(i2a_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
# GCC 12 reports -Wrestrict false positives inside libstdc++'s std::string
# operator+ at -O2 (GCC bug 105651); they are not in our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(i2a_warnings INTERFACE -Wno-restrict)
endif()
if(I2A_WERROR)
  target_compile_options(i2a_warnings INTERFACE -Werror)
endif()

# Floating-point contract: no -ffast-math anywhere, no FMA contraction unless a
# kernel asks for it in its own file, so scalar results are reproducible.
add_compile_options(-ffp-contract=off -fno-math-errno)

set(CMAKE_C_FLAGS_SANITIZE "-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
    CACHE STRING "" FORCE)
set(CMAKE_CXX_FLAGS_SANITIZE "${CMAKE_C_FLAGS_SANITIZE}" CACHE STRING "" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)

if(I2A_TSAN)
  add_compile_options(-fsanitize=thread -g -O1)
  add_link_options(-fsanitize=thread)
endif()

# Where tests look for the shared golden data; absent on a user's fresh clone.
set(I2A_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH
    "Directory with the shared fixtures (tests skip when it is absent)")
