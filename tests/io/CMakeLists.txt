powderflow_add_test(scene_test LABEL unit SOURCES scene_test.cpp LIBS powderflow::io)
powderflow_add_test(liggghts_deck_test LABEL verification SOURCES liggghts_deck_test.cpp LIBS powderflow::io)
