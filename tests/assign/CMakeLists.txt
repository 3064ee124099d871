vcore_add_test(test_assign SOURCES test_assign.cpp)
