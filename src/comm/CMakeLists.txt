target_sources(vcore PRIVATE messages.cpp)
