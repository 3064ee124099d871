# vcore::dds target
