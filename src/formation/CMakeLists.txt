# sources of module formation are added here: target_sources(vcore PRIVATE ...)
