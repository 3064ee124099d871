vcore_add_test(test_comm_validate SOURCES test_validate.cpp)
vcore_add_test(test_comm_codec SOURCES test_codec.cpp)
