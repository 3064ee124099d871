vcore_add_test(test_obstacle SOURCES test_detector.cpp)
