target_sources(vcore PRIVATE uniform_bspline.cpp fit.cpp)
