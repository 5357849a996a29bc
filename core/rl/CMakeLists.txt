find_package(Threads REQUIRED)  # an ensemble's members train on a thread each
cbtrl_add_library(cbtrl_rl
  SOURCES src/action_masks.cpp src/masked_categorical.cpp src/gae.cpp src/actor_critic.cpp src/ppo.cpp src/ppo_losses.cpp
          src/replay_buffer.cpp src/dqn.cpp src/feasibility.cpp src/feasibility_mask.cpp src/schedule.cpp src/transition_batch.cpp src/policy.cpp src/policy_head.cpp src/factored_head.cpp
  PUBLIC_DEPS cbtrl::nn
  PRIVATE_DEPS Threads::Threads)
add_library(cbtrl::rl ALIAS cbtrl_rl)
