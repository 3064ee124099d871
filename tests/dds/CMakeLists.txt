if(TARGET vcore::dds)
  vcore_add_test(test_dds_transport SOURCES test_dds_transport.cpp LIBS vcore::dds)
endif()
