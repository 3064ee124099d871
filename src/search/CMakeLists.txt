# sources of module search are added here: target_sources(vcore PRIVATE ...)
