# The scripts' own tests (Python unittest, no build): each script's numbers against cases whose
# answer is known.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME scripts.approach COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/approach_test.py)
set_tests_properties(scripts.approach PROPERTIES LABELS unit)
add_test(NAME scripts.copy_back COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/copy_back_test.py)
set_tests_properties(scripts.copy_back PROPERTIES LABELS unit)
add_test(NAME scripts.wall_from_log COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/wall_from_log_test.py)
set_tests_properties(scripts.wall_from_log PROPERTIES LABELS unit)
add_test(NAME scripts.windows COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/windows_test.py)
set_tests_properties(scripts.windows PROPERTIES LABELS unit)
