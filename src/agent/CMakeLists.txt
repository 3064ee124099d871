target_sources(vcore PRIVATE agent.cpp conversions.cpp policy.cpp delivery.cpp fallbacks.cpp formation_keeping.cpp large_obstacles.cpp)
