# The portable firmware core, built two ways:
#   host:       cmake -B build/host && cmake --build build/host
#   Cortex-M4:  cmake -B build/arm -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake && cmake --build build/arm
# Both use the strict warning set; the ARM build prints a per-object size report (target `size`).
# The Python extension (pip install .) compiles the same sources through cffi; the anchor image
# and the Crazyflie app have their own Makefiles (firmware/anchor, firmware/crazyflie_deck).
cmake_minimum_required(VERSION 3.20)
project(uwbloc_core C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

option(UWBLOC_SANITIZE "Build the host core with ASan and UBSan" OFF)

file(GLOB UWBLOC_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/firmware/common/src/*.c)
set(UWBLOC_WARNINGS -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow)

# An object library, so the size report can name every object.
add_library(uwbloc_core_obj OBJECT ${UWBLOC_CORE_SOURCES})
target_include_directories(uwbloc_core_obj PUBLIC ${CMAKE_SOURCE_DIR}/firmware/common/include)
target_compile_options(uwbloc_core_obj PRIVATE ${UWBLOC_WARNINGS} -Os -ffunction-sections -fdata-sections)
if(UWBLOC_SANITIZE AND NOT CMAKE_CROSSCOMPILING)
  target_compile_options(uwbloc_core_obj PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
endif()
add_library(uwbloc_core STATIC $<TARGET_OBJECTS:uwbloc_core_obj>)

if(CMAKE_CROSSCOMPILING)
  find_program(UWBLOC_SIZE NAMES ${UWBLOC_TOOLCHAIN_PREFIX}size arm-none-eabi-size REQUIRED)
  add_custom_target(size ALL
    COMMAND ${UWBLOC_SIZE} -t $<TARGET_OBJECTS:uwbloc_core_obj>
    DEPENDS uwbloc_core_obj
    COMMAND_EXPAND_LISTS
    COMMENT "Code size of the core on ${CMAKE_SYSTEM_PROCESSOR} (text/data/bss per object)")
endif()
