powderflow_add_test(architecture_test LABEL unit SOURCES dependency_test.cpp)
