# sources of module obstacle are added here: target_sources(vcore PRIVATE ...)
target_sources(vcore PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/detector.cpp)
