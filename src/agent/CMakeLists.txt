# sources of module agent are added here: target_sources(vcore PRIVATE ...)
