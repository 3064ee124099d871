# sources of module assign are added here: target_sources(vcore PRIVATE ...)
