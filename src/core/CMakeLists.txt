target_sources(vcore PRIVATE log.cpp cpu_budget.cpp zeroed_memory.cpp)
