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
  set_property(GLOBAL APPEND PROPERTY powderflow_tests_${T_LABEL} ${name})
endfunction()

add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(analysis)
add_subdirectory(viz)
add_subdirectory(architecture)
add_subdirectory(reliability)
add_subdirectory(apps)
add_subdirectory(scripts)

# The sanitizer stage of scripts/test.sh runs only the unit and verification
# tests: it builds just their programs (and powderflow, which they run).
get_property(unit_tests GLOBAL PROPERTY powderflow_tests_unit)
get_property(verification_tests GLOBAL PROPERTY powderflow_tests_verification)
add_custom_target(unit_and_verification_tests DEPENDS ${unit_tests} ${verification_tests})
