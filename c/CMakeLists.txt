# The Rumbo C99 library, its tests (shared vectors) and examples.
#   cmake -S c -B build/c -G Ninja && cmake --build build/c && build/c/RumboTests
#   -DRUMBO_SANITIZE=ON builds with AddressSanitizer and UndefinedBehaviorSanitizer.
cmake_minimum_required(VERSION 3.16)
project(Rumbo C)

option(RUMBO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

# The strict warnings: c/strict-warnings.txt, one flag a line (the scripts and tests read it too).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/strict-warnings.txt RUMBO_WARNINGS REGEX "^-")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/strict-warnings.txt)
if(RUMBO_SANITIZE)
    set(RUMBO_SANITIZERS -fsanitize=address,undefined,float-divide-by-zero,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer)
endif()

file(GLOB RUMBO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/Rumbo/*.c)
add_library(Rumbo STATIC ${RUMBO_SOURCES})
target_include_directories(Rumbo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/Rumbo)
target_compile_options(Rumbo PRIVATE ${RUMBO_WARNINGS} ${RUMBO_SANITIZERS})
target_link_options(Rumbo PUBLIC ${RUMBO_SANITIZERS})
find_library(MATH_LIBRARY m)
if(MATH_LIBRARY)
    target_link_libraries(Rumbo PUBLIC ${MATH_LIBRARY})
endif()

foreach(program IN ITEMS tests/RumboTests examples/Heading examples/OnlineCalibration)
    get_filename_component(name ${program} NAME)
    add_executable(${name} ${program}.c)
    target_link_libraries(${name} PRIVATE Rumbo)
    target_compile_options(${name} PRIVATE ${RUMBO_WARNINGS} ${RUMBO_SANITIZERS})
endforeach()

target_sources(RumboTests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests/RumboVectorChecks.c) # the checks the microcontrollers run too

enable_testing()
add_test(NAME RumboTests COMMAND RumboTests)
add_test(NAME HeadingExample COMMAND Heading)
