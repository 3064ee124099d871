if(TARGET vcore::dds)
  vcore_add_test(test_dds_transport SOURCES test_dds_transport.cpp test_dds_raw.cpp LIBS vcore::dds)
  # test_dds_raw.cpp writes raw samples with the idlc-generated C types.
  target_include_directories(test_dds_transport PRIVATE ${CMAKE_BINARY_DIR}/src/dds)
endif()
