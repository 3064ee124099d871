# sources of module map are added here: target_sources(vcore PRIVATE ...)
