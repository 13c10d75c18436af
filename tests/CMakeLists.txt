find_package(GTest REQUIRED)
include(GoogleTest)

# powderflow_add_test(NAME LABEL unit|verification|regression SOURCES ... LIBS ...)
function(powderflow_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    POWDERFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    POWDERFLOW_BINARY="$<TARGET_FILE:powderflow>")
  add_dependencies(${name} powderflow)
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(analysis)
add_subdirectory(viz)
add_subdirectory(architecture)
add_subdirectory(reliability)
add_subdirectory(apps)
