cmake_minimum_required(VERSION 3.16)
project(migumi VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(MIGUMI_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(MIGUMI_FUZZ "Build the libFuzzer harnesses in fuzz/ (needs clang)" OFF)
include(CTest)

find_package(PkgConfig REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson>=2.13)
find_package(PNG 1.6 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS C)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip>=1.7)
find_library(M_LIB m REQUIRED)

set(MG_WARN -Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion
    -Wstrict-prototypes -Wmissing-prototypes -Wvla)
add_compile_definitions(_DEFAULT_SOURCE MIGUMI_VERSION="${PROJECT_VERSION}")
if(MIGUMI_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(MIGUMI_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every module's sources are picked up by glob so that new files need no edit here.
file(GLOB_RECURSE MG_LIB_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.c)
add_library(migumi_obj OBJECT ${MG_LIB_SRC})
target_include_directories(migumi_obj PUBLIC ${CMAKE_SOURCE_DIR}/include PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_options(migumi_obj PRIVATE ${MG_WARN})
set_target_properties(migumi_obj PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The viewer's page (web/*.html, *.js, *.css) compiled into the library (src/view).
set(MG_WEB_ASSETS ${CMAKE_BINARY_DIR}/generated/view_assets.c)
add_custom_command(OUTPUT ${MG_WEB_ASSETS}
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${CMAKE_SOURCE_DIR}/web -DOUT=${MG_WEB_ASSETS} -P ${CMAKE_SOURCE_DIR}/web/embed.cmake
  DEPENDS ${CMAKE_SOURCE_DIR}/web/viewer.html ${CMAKE_SOURCE_DIR}/web/viewer.js ${CMAKE_SOURCE_DIR}/web/viewer.css
          ${CMAKE_SOURCE_DIR}/web/embed.cmake
  COMMENT "Embedding the viewer page (web/)" VERBATIM)
target_sources(migumi_obj PRIVATE ${MG_WEB_ASSETS})
target_link_libraries(migumi_obj PUBLIC PkgConfig::JANSSON PNG::PNG PkgConfig::LIBZIP OpenMP::OpenMP_C ${M_LIB})

add_library(migumi_static STATIC $<TARGET_OBJECTS:migumi_obj>)
set_target_properties(migumi_static PROPERTIES OUTPUT_NAME migumi)
target_include_directories(migumi_static PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(migumi_static PUBLIC PkgConfig::JANSSON PNG::PNG PkgConfig::LIBZIP OpenMP::OpenMP_C ${M_LIB})

add_library(migumi_shared SHARED $<TARGET_OBJECTS:migumi_obj>)
set_target_properties(migumi_shared PROPERTIES OUTPUT_NAME migumi VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(migumi_shared PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(migumi_shared PUBLIC PkgConfig::JANSSON PNG::PNG PkgConfig::LIBZIP OpenMP::OpenMP_C ${M_LIB})

file(GLOB MG_CLI_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cli/*.c)
add_executable(migumi ${MG_CLI_SRC})
target_compile_options(migumi PRIVATE ${MG_WARN})
target_include_directories(migumi PRIVATE ${CMAKE_SOURCE_DIR}/cli)
target_link_libraries(migumi PRIVATE migumi_static)

find_package(GEOS 3.10 CONFIG QUIET)

if(MIGUMI_FUZZ)
  file(GLOB MG_FUZZ_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/fuzz/fuzz_*.c)
  foreach(src ${MG_FUZZ_SRC})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE migumi_static)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()

# Benchmarks: every bench/*.c is one program. Those whose name contains "geos" need GEOS.
file(GLOB MG_BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.c)
foreach(src ${MG_BENCH_SRC})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${MG_WARN})
  target_link_libraries(${name} PRIVATE migumi_static)
  if(GEOS_FOUND)
    target_compile_definitions(${name} PRIVATE MG_HAVE_GEOS=1)
    target_link_libraries(${name} PRIVATE GEOS::geos_c)
  endif()
endforeach()

if(BUILD_TESTING)
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka>=1.1)
  # Every tests/test_*.c is one cmocka executable and one CTest test.
  file(GLOB MG_TEST_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.c)
  foreach(src ${MG_TEST_SRC})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src} ${CMAKE_SOURCE_DIR}/tests/support/testutil.c)
    target_compile_options(${name} PRIVATE ${MG_WARN})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/support ${CMAKE_SOURCE_DIR}/src)
    target_compile_definitions(${name} PRIVATE
      MG_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
      MG_BINARY_DIR="${CMAKE_BINARY_DIR}"
      MG_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
      MG_CLI_PATH="$<TARGET_FILE:migumi>")
    target_link_libraries(${name} PRIVATE migumi_static PkgConfig::CMOCKA)
    if(GEOS_FOUND)
      target_compile_definitions(${name} PRIVATE MG_HAVE_GEOS=1)
      target_link_libraries(${name} PRIVATE GEOS::geos_c)
    endif()
    # (the CLI is built by the default target; tests that run it find it at MG_CLI_PATH)
    add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;ASAN_OPTIONS=detect_leaks=1:abort_on_error=0;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1" TIMEOUT 900)
  endforeach()
  # Shell-driven tests (CLI behaviour, bad-input corpus): tests/*.sh, each one CTest test.
  file(GLOB MG_TEST_SH CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.sh)
  foreach(src ${MG_TEST_SH})
    get_filename_component(name ${src} NAME_WE)
    add_test(NAME sh_${name} COMMAND bash ${src} $<TARGET_FILE:migumi> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
    set_tests_properties(sh_${name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1" TIMEOUT 900
      SKIP_RETURN_CODE 77) # 77: a tool the test needs (e.g. chromium) is missing
  endforeach()
endif()
