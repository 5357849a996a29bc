# The learner: one controller's masked PPO (or DQN) on transitions from any actor.
cbtrl_add_library(cbtrl_learner
  SOURCES src/ppo_controller_learner.cpp src/dqn_controller_learner.cpp src/algorithms.cpp
  PUBLIC_DEPS cbtrl::rl)
add_library(cbtrl::learner ALIAS cbtrl_learner)
