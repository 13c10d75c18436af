powderflow_add_test(scene_test LABEL unit SOURCES scene_test.cpp LIBS powderflow::io)
