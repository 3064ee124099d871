# The replay page (vcore-sim run ... --out DIR writes DIR/replay.html) in
# headless Chromium: no console output, no page error, scrubbed to a time
# it draws the drones where series.json puts them (check_replay.py). A
# missing chromium fails the test (scripts/install-deps.sh installs it).
find_package(Python3 COMPONENTS Interpreter)
if(TARGET vcore-sim AND Python3_FOUND)
  add_test(NAME replay_page_chromium
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_replay.py
                   --vcore-sim $<TARGET_FILE:vcore-sim>
                   --scenario ${CMAKE_CURRENT_SOURCE_DIR}/replay.yaml
                   --template ${PROJECT_SOURCE_DIR}/scripts/replay.html
                   --work ${CMAKE_CURRENT_BINARY_DIR}/replay-test)
  set_tests_properties(replay_page_chromium PROPERTIES TIMEOUT 300 LABELS "replay")
endif()

# The search events the page's timeline shows (sim::append_search_events).
if(TARGET vcore::sim)
  vcore_add_test(test_search_events SOURCES test_search_events.cpp LIBS vcore::sim)
endif()
