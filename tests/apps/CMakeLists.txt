# tests for apps/ (end to end through the powderflow program)
powderflow_add_test(apps_cmd_sweep_test LABEL regression SOURCES cmd_sweep_test.cpp LIBS powderflow::io)
powderflow_add_test(apps_cmd_merge_test LABEL regression SOURCES cmd_merge_test.cpp LIBS powderflow::io)
powderflow_add_test(apps_cmd_export_liggghts_test LABEL regression SOURCES cmd_export_liggghts_test.cpp LIBS powderflow::io)
