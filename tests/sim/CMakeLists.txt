# Tests of vcore::sim, one line each.
vcore_add_test(test_sim_scenario SOURCES test_scenario.cpp LIBS vcore::sim)
vcore_add_test(test_sim_world SOURCES test_world.cpp LIBS vcore::sim)
vcore_add_test(test_metrics SOURCES test_metrics.cpp LIBS vcore::sim nlohmann_json::nlohmann_json)
vcore_add_test(test_sim_solution SOURCES test_solution.cpp LIBS vcore::sim)
vcore_add_test(test_sim_runner_faults SOURCES test_runner_faults.cpp LIBS vcore::sim)
vcore_add_test(test_sim_simulation SOURCES test_simulation.cpp LIBS vcore::sim)
vcore_add_test(test_sim_paper_values SOURCES test_paper_values.cpp LIBS vcore::sim)
