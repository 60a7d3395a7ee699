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

# ---- modules ------------------------------------------------------------------------
# One module = src/<name>/ + include/migumi/<name>.h = one CMake target (an OBJECT library
# mg_<name>), linked one way: a module is compiled against a private copy of the public
# headers of itself and of the modules it names as dependencies (transitively), and sees
# only its own private headers, so an include of a later module's header, or of another
# module's private header, fails the build.
set(MG_MODINC ${CMAKE_BINARY_DIR}/modinc)
set(MG_ALWAYS_HEADERS common.h vec.h)
function(mg_module name)
  cmake_parse_arguments(M "" "" "DEPS;HEADERS;LIBS" ${ARGN})
  set(hdrs ${name}.h ${M_HEADERS})
  foreach(d ${M_DEPS})
    get_property(dh GLOBAL PROPERTY MG_HEADERS_${d})
    list(APPEND hdrs ${dh})
  endforeach()
  list(REMOVE_DUPLICATES hdrs)
  set_property(GLOBAL PROPERTY MG_HEADERS_${name} ${hdrs})
  set(inc ${MG_MODINC}/${name})
  foreach(h ${hdrs} ${MG_ALWAYS_HEADERS})
    if(EXISTS ${CMAKE_SOURCE_DIR}/include/migumi/${h})
      configure_file(${CMAKE_SOURCE_DIR}/include/migumi/${h} ${inc}/migumi/${h} COPYONLY)
    endif()
  endforeach()
  # "<name>/private.h" resolves to this module's own folder only
  file(MAKE_DIRECTORY ${MG_MODINC}/${name}-src)
  file(CREATE_LINK ${CMAKE_SOURCE_DIR}/src/${name} ${MG_MODINC}/${name}-src/${name} SYMBOLIC)
  file(GLOB src CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.c)
  add_library(mg_${name} OBJECT ${src})
  target_include_directories(mg_${name} PRIVATE ${inc} ${MG_MODINC}/${name}-src ${CMAKE_SOURCE_DIR}/src/${name})
  target_compile_options(mg_${name} PRIVATE ${MG_WARN})
  set_target_properties(mg_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  foreach(d ${M_DEPS})
    target_link_libraries(mg_${name} PUBLIC mg_${d})
  endforeach()
  if(M_LIBS)
    target_link_libraries(mg_${name} PUBLIC ${M_LIBS})
  endif()
  set_property(GLOBAL APPEND PROPERTY MG_MODULES ${name})
endfunction()

set(MG_EXT_LIBS_EARLY PkgConfig::JANSSON PNG::PNG PkgConfig::LIBZIP OpenMP::OpenMP_C ${M_LIB})
mg_module(common LIBS ${M_LIB})
mg_module(geom2 DEPS common)
mg_module(mxg DEPS geom2 LIBS PkgConfig::JANSSON)
mg_module(eval DEPS mxg LIBS OpenMP::OpenMP_C)
mg_module(solid DEPS eval LIBS PkgConfig::LIBZIP OpenMP::OpenMP_C)
mg_module(analysis DEPS eval LIBS OpenMP::OpenMP_C)
mg_module(optimize DEPS analysis LIBS OpenMP::OpenMP_C)
mg_module(render DEPS solid analysis LIBS PNG::PNG OpenMP::OpenMP_C)
mg_module(cam DEPS render LIBS PkgConfig::JANSSON)
# gcode verifies cam: it reads G-code text and never includes cam.h
mg_module(gcode DEPS render)
mg_module(view DEPS optimize render)
# The viewer's page (web/*.html, *.js, *.css) compiled into the view module.
set(MG_WEB_ASSETS ${CMAKE_BINARY_DIR}/generated/view_assets.c)
add_custom_command(OUTPUT ${MG_WEB_ASSETS}
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${CMAKE_SOURCE_DIR}/web -DOUT=${MG_WEB_ASSETS} -P ${CMAKE_SOURCE_DIR}/web/embed.cmake
  DEPENDS ${CMAKE_SOURCE_DIR}/web/viewer.html ${CMAKE_SOURCE_DIR}/web/viewer.js ${CMAKE_SOURCE_DIR}/web/viewer.css
          ${CMAKE_SOURCE_DIR}/web/embed.cmake
  COMMENT "Embedding the viewer page (web/)" VERBATIM)
target_sources(mg_view PRIVATE ${MG_WEB_ASSETS})

# Every folder under src/ is a module; one not declared above is built after all the
# others (with a warning) until it is given its place.
get_property(MG_MODULE_LIST GLOBAL PROPERTY MG_MODULES)
file(GLOB MG_SRC_DIRS LIST_DIRECTORIES true RELATIVE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/src/*)
foreach(d ${MG_SRC_DIRS})
  if(IS_DIRECTORY ${CMAKE_SOURCE_DIR}/src/${d} AND NOT d IN_LIST MG_MODULE_LIST)
    message(WARNING "src/${d} is not declared as a module (mg_module) in CMakeLists.txt")
    mg_module(${d} DEPS ${MG_MODULE_LIST} LIBS ${MG_EXT_LIBS_EARLY})
  endif()
endforeach()
get_property(MG_MODULE_LIST GLOBAL PROPERTY MG_MODULES)
set(MG_MODULE_OBJECTS "")
set(MG_MODULE_TARGETS "")
foreach(m ${MG_MODULE_LIST})
  list(APPEND MG_MODULE_OBJECTS $<TARGET_OBJECTS:mg_${m}>)
  list(APPEND MG_MODULE_TARGETS mg_${m})
endforeach()
set(MG_EXT_LIBS PkgConfig::JANSSON PNG::PNG PkgConfig::LIBZIP OpenMP::OpenMP_C ${M_LIB})

add_library(migumi_static STATIC ${MG_MODULE_OBJECTS})
set_target_properties(migumi_static PROPERTIES OUTPUT_NAME migumi)
target_include_directories(migumi_static PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(migumi_static PUBLIC ${MG_EXT_LIBS})

# The shared library exports exactly the mg_ functions (a version script); the test
# tests/test_exports.sh checks that each one is declared in include/migumi/.
add_library(migumi_shared SHARED ${MG_MODULE_OBJECTS})
set_target_properties(migumi_shared PROPERTIES OUTPUT_NAME migumi VERSION ${PROJECT_VERSION} SOVERSION 0
                      LINK_DEPENDS ${CMAKE_SOURCE_DIR}/src/libmigumi.map)
target_include_directories(migumi_shared PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(migumi_shared PRIVATE ${MG_EXT_LIBS})
target_link_options(migumi_shared PRIVATE -Wl,--version-script=${CMAKE_SOURCE_DIR}/src/libmigumi.map)

file(GLOB MG_CLI_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cli/*.c)
add_executable(migumi ${MG_CLI_SRC})
target_compile_options(migumi PRIVATE ${MG_WARN})
target_include_directories(migumi PRIVATE ${CMAKE_SOURCE_DIR}/cli)
target_link_libraries(migumi PRIVATE migumi_static)

find_package(GEOS 3.10 CONFIG QUIET)

if(MIGUMI_FUZZ)
  # libFuzzer's comparison tracing (trace-cmp) helps it match the constants a reader
  # compares input bytes with; in the geometry modules it only compares counts and
  # indices, and it took half of fuzz_pipeline's time. Kept in the readers (common,
  # mxg, gcode).
  foreach(m ${MG_MODULE_LIST})
    if(NOT m MATCHES "^(common|mxg|gcode)$")
      target_compile_options(mg_${m} PRIVATE -fno-sanitize-coverage=trace-cmp)
    endif()
  endforeach()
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
      MG_CLI_PATH="$<TARGET_FILE:migumi>")
    target_link_libraries(${name} PRIVATE migumi_static PkgConfig::CMOCKA)
    if(GEOS_FOUND)
      target_compile_definitions(${name} PRIVATE MG_HAVE_GEOS=1)
      target_link_libraries(${name} PRIVATE GEOS::geos_c)
    endif()
    # (the CLI is built by the default target; tests that run it find it at MG_CLI_PATH)
    add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;OMP_WAIT_POLICY=passive;ASAN_OPTIONS=detect_leaks=1:abort_on_error=0;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1" TIMEOUT 900)
  endforeach()
  # The dataset sweeps optimise the 30 joints (one bit) and the seven that need a second
  # bit: under ASan + UBSan on 2 shared cores the second took 736 s of the 900 s limit
  # (clean-clone CI, 2026-12-17), so they get twice the limit; still bounded. A fresh
  # clone has no CTest timing history, so COST makes `ctest -j` start them first: the
  # short tests then fill the other core instead of the longest one starting last.
  foreach(t test_optimize_dataset test_optimize_dataset_bits)
    if(TEST ${t})
      set_tests_properties(${t} PROPERTIES TIMEOUT 1800 COST 1000)
    endif()
  endforeach()
  # Shell-driven tests (CLI behaviour, bad-input corpus): tests/*.sh, each one CTest test.
  file(GLOB MG_TEST_SH CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.sh)
  foreach(src ${MG_TEST_SH})
    get_filename_component(name ${src} NAME_WE)
    add_test(NAME sh_${name} COMMAND bash ${src} $<TARGET_FILE:migumi> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
    set_tests_properties(sh_${name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;OMP_WAIT_POLICY=passive;ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1" TIMEOUT 900
      SKIP_RETURN_CODE 77) # 77: a tool the test needs (e.g. chromium) is missing
  endforeach()
endif()

# ---- install: the library, its headers, the command and a pkg-config file -----------
include(GNUInstallDirs)
install(TARGETS migumi_shared migumi_static migumi
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/migumi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
file(RELATIVE_PATH MG_PC_UP "/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/")
configure_file(${CMAKE_SOURCE_DIR}/scripts/migumi.pc.in ${CMAKE_BINARY_DIR}/migumi.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/migumi.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
