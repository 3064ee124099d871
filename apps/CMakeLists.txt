# Programs: vcore-sim (installed).
find_package(CLI11 REQUIRED)
find_package(Git QUIET)
set(VCORE_VERSION_STRING "${PROJECT_VERSION}")
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE _vcore_describe OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_vcore_describe)
    set(VCORE_VERSION_STRING "${PROJECT_VERSION}-${_vcore_describe}")
  endif()
endif()

add_executable(vcore-sim vcore_sim.cpp)
target_link_libraries(vcore-sim PRIVATE vcore::sim CLI11::CLI11 vcore_warnings)
target_compile_definitions(vcore-sim PRIVATE
  VCORE_VERSION_STRING="${VCORE_VERSION_STRING}"
  VCORE_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot_results.py")
install(TARGETS vcore-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/scripts/plot_results.py DESTINATION ${CMAKE_INSTALL_DATADIR}/vcore)
