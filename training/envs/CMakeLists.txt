# What training does with each concrete environment (its figures, its own
# diagnostics), a library each, and the list that a program registers
# (cbtrl::environments). cbtrl::training itself links no concrete environment.
add_subdirectory(goal_reach_2d)
add_subdirectory(warehouse)
add_subdirectory(registered)
