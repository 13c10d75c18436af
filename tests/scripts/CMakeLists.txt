# The scripts' own tests (Python unittest, no build): each script's numbers against cases whose
# answer is known.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME scripts.approach COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/approach_test.py)
set_tests_properties(scripts.approach PROPERTIES LABELS unit)
