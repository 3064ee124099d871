vcore_add_test(test_spline SOURCES test_spline.cpp)
