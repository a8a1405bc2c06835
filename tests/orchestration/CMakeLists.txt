cairn_test(radio_model_test SOURCES radio_model_test.cpp DEPS cairn::radio_model LABELS orchestration)
cairn_test(mission_schema_test SOURCES mission_schema_test.cpp DEPS cairn::orchestration LABELS orchestration)
cairn_test(svg_plot_test SOURCES svg_plot_test.cpp DEPS cairn::report LABELS orchestration)
cairn_test(recall_test SOURCES recall_test.cpp DEPS cairn::evaluation LABELS orchestration TIMEOUT 300)
