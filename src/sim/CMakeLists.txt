# vcore::sim target defined here
