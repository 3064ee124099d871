if(TARGET vcore::dds)
  vcore_add_test(test_dds_transport SOURCES test_dds_transport.cpp test_dds_raw.cpp LIBS vcore::dds)
  # test_dds_raw.cpp writes raw samples with the idlc-generated C types.
  target_include_directories(test_dds_transport PRIVATE ${CMAKE_BINARY_DIR}/src/dds)
endif()
if(TARGET vcore::dds AND TARGET vcore-sim AND TARGET vcore-node)
  # Swarms of vcore-node processes launched by vcore-sim --transport dds.
  find_package(nlohmann_json REQUIRED)
  vcore_add_test(test_dds_swarm SOURCES test_dds_swarm.cpp LIBS vcore::dds nlohmann_json::nlohmann_json)
  target_compile_definitions(test_dds_swarm PRIVATE VCORE_SIM_BINARY="$<TARGET_FILE:vcore-sim>")
  add_dependencies(test_dds_swarm vcore-sim vcore-node)
endif()
if(TARGET vcore::sim)
  # The monitor's record builder (no DDS needed).
  vcore_add_test(test_state_recorder SOURCES test_state_recorder.cpp LIBS vcore::sim)
endif()
