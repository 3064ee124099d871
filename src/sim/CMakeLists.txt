# vcore::sim: the simulator library (worlds, sensing, truth, scenario loading,
# runner). Add sources with one target_sources line each (or extend a list).
add_library(vcore_sim)
add_library(vcore::sim ALIAS vcore_sim)
set_target_properties(vcore_sim PROPERTIES EXPORT_NAME sim OUTPUT_NAME vcore_sim
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_compile_features(vcore_sim PUBLIC cxx_std_17)
target_link_libraries(vcore_sim
  PUBLIC vcore::vcore
  PRIVATE fcl yaml-cpp nlohmann_json::nlohmann_json $<BUILD_INTERFACE:vcore_warnings>)

target_sources(vcore_sim PRIVATE scenario_yaml.cpp scenario.cpp)
target_sources(vcore_sim PRIVATE world.cpp)
target_sources(vcore_sim PRIVATE bus.cpp)
target_sources(vcore_sim PRIVATE sensing.cpp)
target_sources(vcore_sim PRIVATE truth.cpp)
target_sources(vcore_sim PRIVATE runner.cpp simulation.cpp)
target_sources(vcore_sim PRIVATE metrics.cpp results.cpp)
target_sources(vcore_sim PRIVATE state_recorder.cpp)
target_sources(vcore_sim PRIVATE solution.cpp)
target_sources(vcore_sim PRIVATE search_events.cpp)
