# vcore::dds: comm::Transport over Eclipse Cyclone DDS (C API, idlc-generated types).
enable_language(C)

# idlc output (vcore_msgs.c/.h) compiled as C in an object library, without
# the C++ warning set.
idlc_generate(TARGET vcore_dds_msgs FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/vcore_msgs.idl)
add_library(vcore_dds_types OBJECT)
target_link_libraries(vcore_dds_types PRIVATE vcore_dds_msgs CycloneDDS::ddsc)
set_target_properties(vcore_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(vcore_dds dds_transport.cpp $<TARGET_OBJECTS:vcore_dds_types>)
add_library(vcore::dds ALIAS vcore_dds)
set_target_properties(vcore_dds PROPERTIES EXPORT_NAME dds OUTPUT_NAME vcore_dds
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_compile_features(vcore_dds PUBLIC cxx_std_17)
target_include_directories(vcore_dds PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(vcore_dds PUBLIC vcore::vcore CycloneDDS::ddsc PRIVATE $<BUILD_INTERFACE:vcore_warnings>)
