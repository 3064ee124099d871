target_sources(vcore PRIVATE agent.cpp)
