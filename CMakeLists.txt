# softlab: soft-robot material calibration and sim-to-real validation.
cmake_minimum_required(VERSION 3.18)
project(softlab VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra)
# AddressSanitizer and UndefinedBehaviorSanitizer (with leak checks) for the
# whole build: scripts/test runs the suite in build-sanitize with it on.
option(SOFTLAB_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(SOFTLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # Bullet's header code is left out, as its libraries are (see the file).
    add_compile_options(-fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/tests/sanitizers/ignorelist.txt)
  endif()
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(SOFTLAB_SANITIZE=1)
endif()
# softlab_sanitizer_options(<executable>): in a SOFTLAB_SANITIZE build, the
# sanitizer settings and leak suppressions of tests/sanitizers/options.cc.
function(softlab_sanitizer_options target)
  if(SOFTLAB_SANITIZE)
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests/sanitizers/options.cc)
  endif()
endfunction()

# libFuzzer targets of every reader (tests/fuzz); needs clang. Every
# library gets coverage instrumentation, so it goes with SOFTLAB_SANITIZE in
# one build folder (scripts/test: build-sanitize).
option(SOFTLAB_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(SOFTLAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SOFTLAB_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

option(SOFTLAB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SOFTLAB_BUILD_BENCH "Build the benchmarks in bench/" ON)
# MPI evaluation for `softlab evolve --mpi`: on when Debian's Open MPI is found.
find_package(MPI COMPONENTS CXX QUIET)
option(SOFTLAB_WITH_MPI "Evaluate genomes across MPI ranks (softlab evolve --mpi)" ${MPI_CXX_FOUND})
if(SOFTLAB_WITH_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "SOFTLAB_WITH_MPI is on but MPI was not found (apt-get install libopenmpi-dev openmpi-bin)")
endif()
message(STATUS "softlab: MPI ${SOFTLAB_WITH_MPI}")

# Dependencies: Debian packages only, found with find_package.
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
# CHOLMOD (SuiteSparse): the FEM body's factor, updated row by row.
find_path(SOFTLAB_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(SOFTLAB_CHOLMOD_LIB NAMES cholmod REQUIRED)
add_library(softlab_cholmod INTERFACE)
target_include_directories(softlab_cholmod SYSTEM INTERFACE ${SOFTLAB_CHOLMOD_INCLUDE_DIR})
target_link_libraries(softlab_cholmod INTERFACE ${SOFTLAB_CHOLMOD_LIB})

# Bullet in double precision: Debian ships the float64 build beside the float one.
find_package(Bullet REQUIRED CONFIG CONFIGS BulletConfig-float64.cmake)
add_library(softlab_bullet INTERFACE)
foreach(lib LinearMath-float64 BulletCollision-float64 BulletDynamics-float64 BulletSoftBody-float64)
  find_library(SOFTLAB_${lib}_LIB NAMES ${lib} PATHS ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS} REQUIRED)
  list(PREPEND SOFTLAB_BULLET_LIBS ${SOFTLAB_${lib}_LIB})
endforeach()
target_link_libraries(softlab_bullet INTERFACE ${SOFTLAB_BULLET_LIBS})
target_include_directories(softlab_bullet SYSTEM INTERFACE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
target_compile_definitions(softlab_bullet INTERFACE BT_USE_DOUBLE_PRECISION)
# Bullet's headers trip -Wmaybe-uninitialized wherever their templates are instantiated.
target_compile_options(softlab_bullet INTERFACE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

# softlab_add_module(<name> <sources...>): library softlab_<name>, alias
# softlab::<name>, public headers in <name>/include.
function(softlab_add_module name)
  add_library(softlab_${name} ${ARGN})
  add_library(softlab::${name} ALIAS softlab_${name})
  target_include_directories(softlab_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
endfunction()

# softlab_add_plugin(<name> <sources...>): the plug-in libsoftlab_<name>.so
# (target softlab_plugin_<name>), opened at run time by core/plugin.h, with
# only its entry point exported.
function(softlab_add_plugin name)
  add_library(softlab_plugin_${name} MODULE ${ARGN})
  set_target_properties(softlab_plugin_${name} PROPERTIES OUTPUT_NAME softlab_${name}
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/softlab CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
endfunction()

add_subdirectory(core)
add_subdirectory(meshing)
add_subdirectory(sim)
add_subdirectory(validate)
add_subdirectory(evolve)
add_subdirectory(calib)
add_subdirectory(reports)
add_subdirectory(cli)

if(SOFTLAB_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SOFTLAB_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
