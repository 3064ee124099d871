# Tests of vcore::sim, one line each.
vcore_add_test(test_sim_scenario SOURCES test_scenario.cpp LIBS vcore::sim)
vcore_add_test(test_sim_world SOURCES test_world.cpp LIBS vcore::sim)
