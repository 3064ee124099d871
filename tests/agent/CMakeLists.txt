vcore_add_test(test_agent SOURCES test_agent.cpp)
vcore_add_test(test_agent_delivery SOURCES test_agent_delivery.cpp)
