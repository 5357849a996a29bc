# Reading files from users and disks with limits: regular files only, a size bound.
cbtrl_add_library(cbtrl_io SOURCES src/bounded_file.cpp)
add_library(cbtrl::io ALIAS cbtrl_io)
