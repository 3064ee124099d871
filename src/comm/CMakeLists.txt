target_sources(vcore PRIVATE messages.cpp validate.cpp codec.cpp)
