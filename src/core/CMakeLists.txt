target_sources(vcore PRIVATE log.cpp)
