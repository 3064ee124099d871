# sources of module opt are added here: target_sources(vcore PRIVATE ...)
