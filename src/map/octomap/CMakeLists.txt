# vcore::octomap target defined here (add_library(vcore_octomap ...), ALIAS vcore::octomap)
