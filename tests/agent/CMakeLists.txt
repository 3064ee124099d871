vcore_add_test(test_agent SOURCES test_agent.cpp)
