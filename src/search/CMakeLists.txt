# sources of module search are added here: target_sources(vcore PRIVATE ...)
target_sources(vcore PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/boundary_search.cpp)
