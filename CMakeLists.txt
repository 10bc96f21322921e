cmake_minimum_required(VERSION 3.25)
project(actiond VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(ACTIOND_WERROR "Treat warnings as errors" OFF)
option(ACTIOND_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(ACTIOND_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(ACTIOND_TESTS "Build the tests" ON)
option(ACTIOND_BENCH_PEERS "Build the PCL / Open3D peers into actiond-bench" OFF)

add_compile_options(-Wall -Wextra)
# Nothing here enables floating-point exceptions, so comparisons may be speculated: that lets GCC
# turn the branchless float tests of inner loops (the voxel filter's box test) into vector code.
# Results are unchanged (IEEE semantics stay; only traps are assumed off).
add_compile_options(-fno-trapping-math)
if(ACTIOND_WERROR)
  add_compile_options(-Werror)
endif()
if(ACTIOND_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer targets (tests/fuzz/*.cpp, built by the target `fuzz`). Every library is compiled with
# coverage instrumentation (fuzzer-no-link: the fuzzer sees the branches of the code under test, not
# only of the target's file) and AddressSanitizer; FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION turns off
# checks that no mutated input passes (the .rgbd reader's block CRC), so coverage reaches past them.
if(ACTIOND_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ACTIOND_FUZZ needs clang's libFuzzer: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
  add_compile_definitions(FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
  add_link_options(-fsanitize=address)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED) # its CMake file says 1.4.2 for the 1.4.3 package: ask for no version
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)  # the tools' command lines (tools/common/cli.hpp)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LIBEVENT REQUIRED IMPORTED_TARGET libevent_core libevent_extra libevent_openssl libevent_pthreads)
pkg_check_modules(OPENNI2 REQUIRED IMPORTED_TARGET libopenni2)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(OPENSSL REQUIRED IMPORTED_TARGET openssl)
find_package(ZLIB REQUIRED)  # inflate of MAT-file elements, CRC-32 of .rgbd blocks and PNG chunks
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)

# A unity build (CMAKE_UNITY_BUILD=ON, what tools/check uses to stay within CI's time) compiles
# a target's files in batches, which parses Eigen, json and doctest once a batch and instantiates
# their templates once. These files are compiled on their own: a second stb_image user; Impl
# classes whose members use a type of the file's anonymous namespace (fine in one file, a
# subobject-linkage warning once the file is included into another); small helpers of the same
# name in the anonymous namespaces of sim's files (sq, rgb, kPi; actions.cpp and falls.cpp share
# the motion helpers of src/sim/motion_parts.hpp through a using-directive); the tests that replace operator
# new (tests/alloc_count.hpp), whose inlined new would meet other files' deletes
# (-Wmismatched-new-delete).
set_source_files_properties(src/app/pipeline.cpp src/io/mat_file.cpp src/io/rgbd_file.cpp src/service/server.cpp
                            src/service/server_listen.cpp
                            src/service/frame_picture.cpp tests/service/test_frame_picture.cpp
                            src/sim/actions.cpp src/sim/falls.cpp src/sim/renderer.cpp src/sim/scene.cpp
                            src/sim/scene_builder.cpp
                            tests/app/test_pipeline_alloc.cpp tests/flow/test_flow_parts.cpp
                            tests/recognition/test_recognizer_alloc.cpp
                            PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

configure_file(cmake/version.hpp.in ${CMAKE_BINARY_DIR}/generated/actiond/version.hpp @ONLY)

# One static library per module, so that the layering of DESIGN.md is enforced by the linker:
# a module links only the modules below it.
function(actiond_module name)
  cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  set(target actiond_${name})
  if(srcs)
    add_library(${target} STATIC ${srcs})
    set(scope PUBLIC)
  else()
    add_library(${target} INTERFACE) # a module with headers only so far
    set(scope INTERFACE)
  endif()
  target_include_directories(${target} ${scope} ${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/generated
                             ${STB_INCLUDE_DIR})
  target_link_libraries(${target} ${scope} ${M_DEPS})
endfunction()

actiond_module(core DEPS Eigen3::Eigen spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads)
actiond_module(io DEPS actiond_core PkgConfig::LZ4 PkgConfig::ZSTD PkgConfig::OPENNI2 ZLIB::ZLIB)
actiond_module(sim DEPS actiond_io)
actiond_module(perception DEPS actiond_core nanoflann::nanoflann)
actiond_module(tracking DEPS actiond_perception)
actiond_module(flow DEPS actiond_tracking)
actiond_module(recognition DEPS actiond_flow)
actiond_module(service DEPS actiond_core PkgConfig::LIBEVENT PkgConfig::SQLITE3 PkgConfig::OPENSSL PkgConfig::MOSQUITTO)
# The web view and the OpenAPI document, compiled into the service (cmake/embed_files.cmake).
set(web_entries "/=${CMAKE_SOURCE_DIR}/web/index.html=text/html"
                "/app.js=${CMAKE_SOURCE_DIR}/web/app.js=text/javascript"
                "/style.css=${CMAKE_SOURCE_DIR}/web/style.css=text/css"
                "/api/v1/openapi.json=${CMAKE_SOURCE_DIR}/docs/openapi.json=application/json")
set(web_files)
foreach(e ${web_entries})
  string(REPLACE "=" ";" parts "${e}")
  list(GET parts 1 f)
  list(APPEND web_files ${f})
endforeach()
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/generated/web_assets_data.cpp
                   COMMAND ${CMAKE_COMMAND} "-DOUT=${CMAKE_BINARY_DIR}/generated/web_assets_data.cpp"
                           "-DENTRIES=${web_entries}" -P ${CMAKE_SOURCE_DIR}/cmake/embed_files.cmake
                   DEPENDS ${web_files} ${CMAKE_SOURCE_DIR}/cmake/embed_files.cmake VERBATIM
                   COMMENT "embedding web/ and docs/openapi.json")
target_sources(actiond_service PRIVATE ${CMAKE_BINARY_DIR}/generated/web_assets_data.cpp)
actiond_module(app DEPS actiond_io actiond_sim actiond_recognition actiond_service tomlplusplus::tomlplusplus)

# Everything, for the daemon and the tools.
add_library(actiond_all INTERFACE)
target_link_libraries(actiond_all INTERFACE actiond_app)

add_executable(actiond src/main.cpp)
target_link_libraries(actiond PRIVATE actiond_all)

# tools/<name>.cpp becomes actiond-<name>.
file(GLOB tool_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/*.cpp)
foreach(src ${tool_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(actiond-${name} ${src})
  target_link_libraries(actiond-${name} PRIVATE actiond_all CLI11::CLI11)
  # tools/<name>/*.cpp are parts of actiond-<name> (e.g. the bench subcommands).
  file(GLOB parts CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/${name}/*.cpp)
  target_sources(actiond-${name} PRIVATE ${parts})
  target_include_directories(actiond-${name} PRIVATE ${CMAKE_SOURCE_DIR}/tools)
endforeach()

# The shipped models beside the binaries (build/models, the first place the daemon looks), as the
# package has them in /usr/share/actiond/models: a build folder anywhere finds them.
file(GLOB model_files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/models/*.model)
set(model_copies)
foreach(m ${model_files})
  get_filename_component(n ${m} NAME)
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/models/${n} DEPENDS ${m}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${m} ${CMAKE_BINARY_DIR}/models/${n}
                     COMMENT "models/${n} beside the binaries")
  list(APPEND model_copies ${CMAKE_BINARY_DIR}/models/${n})
endforeach()
add_custom_target(actiond_models ALL DEPENDS ${model_copies})
add_dependencies(actiond actiond_models)
foreach(src ${tool_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_dependencies(actiond-${name} actiond_models)
endforeach()

# The subcommands of the bench and the eval tool (tools/bench/*.cpp, tools/eval/*.cpp) each register
# themselves through the same names in their anonymous namespaces: compiled one by one, also in a
# unity build.
set_target_properties(actiond-bench actiond-eval PROPERTIES UNITY_BUILD OFF)

# The PCL / Open3D peers of `actiond-bench peers` (tools/bench/peers.cpp compiles to nothing
# without them). Only the bench links them; the daemon never does.
if(ACTIOND_BENCH_PEERS)
  # pkg-config, not PCLConfig.cmake: Debian's PCL config drags in VTK, whose targets need MPI.
  pkg_check_modules(PCL_PEERS REQUIRED IMPORTED_TARGET pcl_common pcl_filters pcl_search pcl_kdtree
                    pcl_segmentation pcl_sample_consensus pcl_registration)
  find_package(Open3D REQUIRED)
  target_compile_definitions(actiond-bench PRIVATE ACTIOND_BENCH_PEERS=1)
  target_link_libraries(actiond-bench PRIVATE PkgConfig::PCL_PEERS Open3D::Open3D)
endif()

if(ACTIOND_TESTS)
  find_package(doctest REQUIRED)
  enable_testing()
  add_library(actiond_test_main OBJECT tests/main.cpp)
  target_link_libraries(actiond_test_main PUBLIC doctest::doctest)
  # tests/<module>/*.cpp becomes test_<module>, linked against that module only.
  # tests/integration links everything: real-data and end-to-end tests across modules.
  foreach(module core io sim perception tracking flow recognition service app integration)
    file(GLOB test_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${module}/*.cpp)
    if(test_srcs)
      add_executable(test_${module} ${test_srcs})
      if(module STREQUAL integration)
        target_link_libraries(test_${module} PRIVATE actiond_test_main actiond_all doctest::doctest)
      else()
        target_link_libraries(test_${module} PRIVATE actiond_test_main actiond_${module} doctest::doctest)
      endif()
      target_include_directories(test_${module} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
      target_compile_definitions(test_${module} PRIVATE
        ACTIOND_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
        ACTIOND_BINARY_DIR="${CMAKE_BINARY_DIR}"
        ACTIOND_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared")
      add_dependencies(test_${module} actiond_models)
      add_test(NAME ${module} COMMAND test_${module})
      set_tests_properties(${module} PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1")
    endif()
  endforeach()
  # Tests that run the built programs end to end (scripts in tests/e2e/*.sh).
  file(GLOB e2e_scripts CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/e2e/*.sh)
  foreach(script ${e2e_scripts})
    get_filename_component(name ${script} NAME_WE)
    add_test(NAME e2e_${name} COMMAND bash ${script} ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
    set_tests_properties(e2e_${name} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()

  # Test-only OpenNI2 driver: a virtual RGB-D camera that reports the stream properties OpenNI2's
  # Recorder and .oni player need (tests/io/oni_virtual_driver/virtual_camera.cpp says why). Never
  # installed; named as OpenNI2 looks for drivers (OpenNI2/Drivers/lib*.so.0), built next to the
  # tests, and tests/io/test_openni.cpp and tests/e2e/openni_record.sh copy it into a scratch layout.
  add_library(actiond_oni_virtual_camera MODULE tests/io/oni_virtual_driver/virtual_camera.cpp)
  target_include_directories(actiond_oni_virtual_camera PRIVATE ${OPENNI2_INCLUDE_DIRS})
  target_link_libraries(actiond_oni_virtual_camera PRIVATE Threads::Threads)
  set_target_properties(actiond_oni_virtual_camera PROPERTIES PREFIX "lib" OUTPUT_NAME "actiond-virtual-camera"
                        SUFFIX ".so.0" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/oni-virtual-camera)
  add_dependencies(test_io actiond_oni_virtual_camera)
  target_compile_definitions(test_io PRIVATE
    ACTIOND_ONI_VIRTUAL_CAMERA="$<TARGET_FILE:actiond_oni_virtual_camera>")
endif()

include(cmake/packaging.cmake)

if(ACTIOND_FUZZ)
  # tests/fuzz/<name>.cpp becomes fuzz_<name> (libFuzzer's main). The targets exercise the readers of
  # the io module and the service's request guard and WebSocket frame parser, so they link those
  # two modules, not the whole daemon. tools/check runs each on tests/fuzz/corpus/<name>/ briefly,
  # tools/fuzz for a minute each.
  file(GLOB fuzz_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/fuzz/*.cpp)
  add_custom_target(fuzz)
  foreach(src ${fuzz_srcs})
    get_filename_component(name ${src} NAME_WE)
    add_executable(fuzz_${name} ${src})
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${name} PRIVATE actiond_io actiond_service)
    add_dependencies(fuzz fuzz_${name})
  endforeach()
endif()
