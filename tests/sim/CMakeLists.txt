# tests for sim/
powderflow_add_test(contact_law_test LABEL unit SOURCES contact_law_test.cpp LIBS powderflow::sim)
powderflow_add_test(timestep_test LABEL unit SOURCES timestep_test.cpp LIBS powderflow::sim)
powderflow_add_test(collision_test LABEL verification SOURCES collision_test.cpp LIBS powderflow::sim)
powderflow_add_test(neighbor_list_test LABEL unit SOURCES neighbor_list_test.cpp LIBS powderflow::sim)
powderflow_add_test(scene_builder_test LABEL unit SOURCES scene_builder_test.cpp LIBS powderflow::sim)
powderflow_add_test(sim_steady_state_test LABEL unit SOURCES steady_state_test.cpp LIBS powderflow::sim)
powderflow_add_test(engine_test LABEL verification SOURCES engine_test.cpp LIBS powderflow::sim)
powderflow_add_test(chute_run_test LABEL verification SOURCES chute_run_test.cpp LIBS powderflow::sim)
