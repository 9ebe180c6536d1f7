cmake_minimum_required(VERSION 3.18...3.31)
project(alexcore LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(ALEXCORE_PYTHON "Build the nanobind module alexcore._core" ON)
option(ALEXCORE_TESTS "Build the C++ unit tests (GoogleTest, ctest)" OFF)
option(ALEXCORE_BENCH "Build the C++ benchmarks (Google Benchmark)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# SUNDIALS 6.x: version 7 removed IDASetErrHandlerFn and changed SUNContext_Create
# (it takes a SUNComm), both used by cpp/src/simulate.cpp. Ceres >= 2.1: SubsetManifold.
# Checked by hand because CMake's version ranges depend on how each config file was made.
find_package(SUNDIALS CONFIG)
if(NOT SUNDIALS_FOUND OR SUNDIALS_VERSION VERSION_LESS 6.0 OR NOT SUNDIALS_VERSION VERSION_LESS 7.0)
  message(FATAL_ERROR "alexcore needs SUNDIALS 6.x (found: '${SUNDIALS_VERSION}'): SUNDIALS 7 removed "
    "IDASetErrHandlerFn and changed SUNContext_Create, which the DAE solver uses. On Debian 12: libsundials-dev.")
endif()
find_package(Ceres CONFIG)
if(NOT Ceres_FOUND OR Ceres_VERSION VERSION_LESS 2.1)
  message(FATAL_ERROR "alexcore needs Ceres >= 2.1 (found: '${Ceres_VERSION}') for SubsetManifold. "
    "On Debian 12: libceres-dev.")
endif()

# The core: every algorithm is one file under cpp/src.
file(GLOB_RECURSE ALEXCORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
add_library(alexcore_core STATIC ${ALEXCORE_SOURCES})
target_include_directories(alexcore_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(alexcore_core PUBLIC Eigen3::Eigen
  SUNDIALS::idas_shared SUNDIALS::nvecserial_shared
  SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
  Ceres::ceres)
target_compile_options(alexcore_core PRIVATE -Wall -Wextra)

if(ALEXCORE_PYTHON)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
  find_package(nanobind CONFIG REQUIRED)
  file(GLOB ALEXCORE_BINDINGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bindings/*.cpp)
  nanobind_add_module(_core NB_STATIC ${ALEXCORE_BINDINGS})
  target_link_libraries(_core PRIVATE alexcore_core)
  if(SKBUILD)
    install(TARGETS _core LIBRARY DESTINATION alexcore)
  else()
    # Developer build: put the module beside the package sources, so that
    # PYTHONPATH=python finds it without an install (scripts/sanitize.sh puts its own elsewhere).
    set(ALEXCORE_MODULE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/python/alexcore CACHE PATH "where a developer build puts _core")
    set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ALEXCORE_MODULE_DIR})
  endif()
endif()

if(ALEXCORE_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB ALEXCORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp/*.cpp)
  add_executable(alexcore_tests ${ALEXCORE_TEST_SOURCES})
  target_link_libraries(alexcore_tests PRIVATE alexcore_core GTest::gtest_main)
  target_compile_definitions(alexcore_tests PRIVATE ALEXCORE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python/alexcore/data")
  include(GoogleTest)
  gtest_discover_tests(alexcore_tests)
endif()

if(ALEXCORE_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB ALEXCORE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${ALEXCORE_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE alexcore_core benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE ALEXCORE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/python/alexcore/data")
  endforeach()
  # Pinocchio's C++ as the baseline (bench/pinocchio), when the pip package
  # `pin` is installed: it ships headers and libraries under cmeel.prefix but
  # no usable CMake config (urdfdom_headers is missing), so set it up by hand.
  find_package(Python 3.9 COMPONENTS Interpreter QUIET)
  if(Python_Interpreter_FOUND)
    execute_process(COMMAND "${Python_EXECUTABLE}" -c "import cmeel; print(cmeel.__path__[0] + '.prefix')"
                    OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE CMEEL_PREFIX ERROR_QUIET)
  endif()
  find_library(PINOCCHIO_DEFAULT_LIB pinocchio_default HINTS ${CMEEL_PREFIX}/lib NO_DEFAULT_PATH)
  find_library(PINOCCHIO_BOOST_SERIALIZATION boost_serialization HINTS ${CMEEL_PREFIX}/lib NO_DEFAULT_PATH)
  if(PINOCCHIO_DEFAULT_LIB AND PINOCCHIO_BOOST_SERIALIZATION AND EXISTS ${CMEEL_PREFIX}/include/pinocchio/algorithm/rnea.hpp)
    add_executable(bench_pinocchio ${CMAKE_CURRENT_SOURCE_DIR}/bench/pinocchio/bench_pinocchio.cpp)
    target_include_directories(bench_pinocchio SYSTEM PRIVATE ${CMEEL_PREFIX}/include)
    # As Pinocchio's exported targets define them.
    target_compile_definitions(bench_pinocchio PRIVATE BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
      BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12 PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)
    target_link_libraries(bench_pinocchio PRIVATE Eigen3::Eigen ${PINOCCHIO_DEFAULT_LIB}
      ${PINOCCHIO_BOOST_SERIALIZATION} benchmark::benchmark)
    set_target_properties(bench_pinocchio PROPERTIES BUILD_RPATH "${CMEEL_PREFIX}/lib")
  else()
    message(STATUS "Pinocchio's C++ (pip package pin) not found: bench_pinocchio is not built")
  endif()
endif()
