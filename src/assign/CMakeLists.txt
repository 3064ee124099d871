# sources of module assign are added here: target_sources(vcore PRIVATE ...)
target_sources(vcore PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/hungarian.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/alas.cpp)
