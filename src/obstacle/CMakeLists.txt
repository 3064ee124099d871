# sources of module obstacle are added here: target_sources(vcore PRIVATE ...)
